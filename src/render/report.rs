//! A small document model for reports, rendered to Markdown and to a
//! self-contained HTML page (figures inline as base64 PNG; nothing is fetched).
//!
//! Inline markup in text is limited to `**bold**` and `` `code` ``; everything
//! else is literal (escaped in HTML).

use base64::Engine as _;
use std::fmt::Write as _;

/// One block of a document.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A heading of level 1-4.
    Heading(u8, String),
    /// A paragraph.
    Paragraph(String),
    /// A bulleted list.
    Bullets(Vec<String>),
    /// A table with a header row.
    Table {
        /// Column headers.
        header: Vec<String>,
        /// Rows, each as long as the header.
        rows: Vec<Vec<String>>,
    },
    /// A figure written beside the report as `NAME.png` and `NAME.svg`.
    Figure {
        /// File stem.
        name: String,
        /// Caption.
        caption: String,
    },
}

/// A report: a title and blocks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Document {
    /// Title (the level-1 heading).
    pub title: String,
    /// The content.
    pub blocks: Vec<Block>,
}

impl Document {
    /// An empty document.
    pub fn new(title: impl Into<String>) -> Self {
        Document {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a heading.
    pub fn heading(&mut self, level: u8, text: impl Into<String>) {
        self.blocks
            .push(Block::Heading(level.clamp(1, 4), text.into()));
    }

    /// Appends a paragraph.
    pub fn para(&mut self, text: impl Into<String>) {
        self.blocks.push(Block::Paragraph(text.into()));
    }

    /// Appends a bulleted list.
    pub fn bullets(&mut self, items: Vec<String>) {
        self.blocks.push(Block::Bullets(items));
    }

    /// Appends a table.
    pub fn table(&mut self, header: &[&str], rows: Vec<Vec<String>>) {
        self.blocks.push(Block::Table {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows,
        });
    }

    /// Appends a figure.
    pub fn figure(&mut self, name: impl Into<String>, caption: impl Into<String>) {
        self.blocks.push(Block::Figure {
            name: name.into(),
            caption: caption.into(),
        });
    }

    /// The names of the figures, in order.
    pub fn figure_names(&self) -> Vec<&str> {
        self.blocks
            .iter()
            .filter_map(|b| match b {
                Block::Figure { name, .. } => Some(name.as_str()),
                _ => None,
            })
            .collect()
    }

    /// The document as Markdown; figures link `NAME.png` (and the SVG).
    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let _ = writeln!(s, "{} {text}\n", "#".repeat(*level as usize + 1));
                }
                Block::Paragraph(text) => {
                    let _ = writeln!(s, "{text}\n");
                }
                Block::Bullets(items) => {
                    for item in items {
                        let _ = writeln!(s, "- {item}");
                    }
                    s.push('\n');
                }
                Block::Table { header, rows } => {
                    let cell = |c: &str| c.replace('|', "\\|");
                    let _ = writeln!(
                        s,
                        "| {} |",
                        header
                            .iter()
                            .map(|h| cell(h))
                            .collect::<Vec<_>>()
                            .join(" | ")
                    );
                    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
                    for row in rows {
                        let _ = writeln!(
                            s,
                            "| {} |",
                            row.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
                        );
                    }
                    s.push('\n');
                }
                Block::Figure { name, caption } => {
                    let _ = writeln!(
                        s,
                        "![{}]({name}.png)\n\n*{caption}* ([SVG]({name}.svg))\n",
                        alt_text(caption)
                    );
                }
            }
        }
        s
    }

    /// The document as one HTML page. `png(name)` gives the bytes of
    /// `NAME.png`, embedded as a data URI; a figure without bytes links the
    /// file instead.
    pub fn to_html(&self, png: impl Fn(&str) -> Option<Vec<u8>>) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n<main>\n<h1>{}</h1>\n",
            escape(&self.title),
            inline(&self.title)
        );
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    let l = level + 1;
                    let _ = writeln!(s, "<h{l} id=\"{}\">{}</h{l}>", anchor(text), inline(text));
                }
                Block::Paragraph(text) => {
                    let _ = writeln!(s, "<p>{}</p>", inline(text));
                }
                Block::Bullets(items) => {
                    s.push_str("<ul>\n");
                    for item in items {
                        let _ = writeln!(s, "<li>{}</li>", inline(item));
                    }
                    s.push_str("</ul>\n");
                }
                Block::Table { header, rows } => {
                    s.push_str("<div class=\"table\"><table>\n<thead><tr>");
                    for h in header {
                        let _ = write!(s, "<th>{}</th>", inline(h));
                    }
                    s.push_str("</tr></thead>\n<tbody>\n");
                    for row in rows {
                        s.push_str("<tr>");
                        for c in row {
                            let _ = write!(s, "<td>{}</td>", inline(c));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</tbody></table></div>\n");
                }
                Block::Figure { name, caption } => {
                    let src = match png(name) {
                        Some(bytes) => format!(
                            "data:image/png;base64,{}",
                            base64::engine::general_purpose::STANDARD.encode(bytes)
                        ),
                        None => format!("{}.png", escape(name)),
                    };
                    let _ = writeln!(
                        s,
                        "<figure id=\"{}\"><img src=\"{src}\" alt=\"{}\">\
                         <figcaption>{} (<code>{}.png</code>, <code>{}.svg</code>)</figcaption></figure>",
                        escape(name),
                        escape(&alt_text(caption)),
                        inline(caption),
                        escape(name),
                        escape(name)
                    );
                }
            }
        }
        s.push_str("</main>\n</body>\n</html>\n");
        s
    }
}

const CSS: &str = "body { font-family: 'DejaVu Sans', Verdana, sans-serif; color: #222; \
margin: 0; background: #fafafa; line-height: 1.5; }\n\
main { max-width: 1100px; margin: 0 auto; padding: 1.5em 2em 4em; background: #fff; }\n\
h1 { font-size: 1.7em; } h2 { margin-top: 2em; border-bottom: 1px solid #ddd; } \
h3 { margin-top: 1.5em; }\n\
.table { overflow-x: auto; margin: 1em 0; }\n\
table { border-collapse: collapse; font-size: 0.92em; }\n\
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }\n\
th { background: #f0f0f0; }\n\
tbody tr:nth-child(even) { background: #f8f8f8; }\n\
figure { margin: 1.5em 0; } figure img { max-width: 100%; height: auto; \
border: 1px solid #e4e4e4; }\n\
figcaption { font-size: 0.9em; color: #444; }\n\
code { background: #f2f2f2; padding: 0 0.2em; }\n";

/// HTML-escapes text.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            _ => s.push(c),
        }
    }
    s
}

/// Escaped text with `**bold**` and `` `code` `` turned into HTML.
pub fn inline(text: &str) -> String {
    let mut out = String::new();
    let mut bold = false;
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = r;
        } else if let Some(r) = rest.strip_prefix('`') {
            match r.find('`') {
                Some(end) => {
                    let _ = write!(out, "<code>{}</code>", escape(&r[..end]));
                    rest = &r[end + 1..];
                }
                None => {
                    out.push('`');
                    rest = r;
                }
            }
        } else {
            let next = rest
                .find(['*', '`'])
                .map(|i| if i == 0 { 1 } else { i })
                .unwrap_or(rest.len());
            let next = (1..=next)
                .rev()
                .find(|&i| rest.is_char_boundary(i))
                .unwrap_or(rest.len());
            out.push_str(&escape(&rest[..next]));
            rest = &rest[next..];
        }
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// A caption without inline markup, for `alt` text.
fn alt_text(caption: &str) -> String {
    caption.replace("**", "").replace('`', "")
}

/// A heading's anchor: lower case, other characters as `-`.
fn anchor(text: &str) -> String {
    crate::render::output::slug(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_markup_and_escaping() {
        assert_eq!(
            inline("a **b** <c> `x<y` *"),
            "a <strong>b</strong> &lt;c&gt; <code>x&lt;y</code> *"
        );
        assert_eq!(inline("é **ü"), "é <strong>ü</strong>");
    }

    #[test]
    fn markdown_and_html_render_every_block() {
        let mut d = Document::new("T");
        d.heading(1, "Section");
        d.para("Text with a|pipe.");
        d.bullets(vec!["one".into()]);
        d.table(&["a", "b"], vec![vec!["1|2".into(), "3".into()]]);
        d.figure("fig01_x", "Caption");
        let md = d.to_markdown();
        assert!(md.contains("## Section"));
        assert!(md.contains("| 1\\|2 | 3 |"));
        assert!(md.contains("![Caption](fig01_x.png)"));
        let html = d.to_html(|n| (n == "fig01_x").then(|| vec![1, 2, 3]));
        assert!(html.contains("data:image/png;base64,AQID"));
        assert!(html.contains("<td>1|2</td>"));
        assert!(!html.contains("http"), "nothing fetched from the network");
        assert_eq!(d.figure_names(), vec!["fig01_x"]);
    }
}
