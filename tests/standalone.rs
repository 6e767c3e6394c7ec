//! The repository stands alone: no text file refers to a document that is not
//! in it, and every reference to `docs/` (a file of docs/ and its `§N` in a comment or
//! a message, a Markdown link, an anchor) lands on a file and a section that
//! exist.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every text file of the repository (UTF-8, outside `target/` and `.git`),
/// relative to the root.
fn text_files() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![root()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("readable folder") {
            let path = entry.expect("entry").path();
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            if path.is_dir() {
                if name != "target" && name != ".git" {
                    stack.push(path);
                }
            } else if let Ok(text) = std::fs::read_to_string(&path) {
                let rel = path.strip_prefix(root()).unwrap().to_path_buf();
                out.push((rel, text));
            }
        }
    }
    out.sort();
    out
}

/// The anchor GitHub gives a heading: lower case, spaces as `-`, punctuation
/// other than `-` and `_` dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The headings of a Markdown text (outside code blocks): (level, text).
fn headings(md: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for line in md.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let level = line.chars().take_while(|&c| c == '#').count();
        if (1..=6).contains(&level) && line[level..].starts_with(' ') {
            out.push((level, line[level..].trim().to_string()));
        }
    }
    out
}

/// `(line, text)` of every occurrence of `needle` in `text`, 1-based lines.
fn occurrences<'t>(text: &'t str, needle: &str) -> Vec<(usize, usize, &'t str)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find(needle) {
        let at = from + i;
        let line = text[..at].matches('\n').count() + 1;
        out.push((line, at, text));
        from = at + needle.len();
    }
    out
}

/// Names of documents that are not in the repository. Spelled in pieces so
/// that this file does not name them itself.
fn outside_names() -> Vec<String> {
    vec![
        ["spec", " §"].concat(),
        ["controller", ".md"].concat(),
        ["..", "/shared"].concat(),
        ["/work", "/shared"].concat(),
        ["seed", "/abbasi"].concat(),
    ]
}

#[test]
fn no_text_refers_to_a_document_outside_the_repository() {
    let mut found = Vec::new();
    let scenarios = ["scenarios", ".md"].concat();
    for (path, text) in text_files() {
        for name in outside_names() {
            for (line, ..) in occurrences(&text, &name) {
                found.push(format!("{}:{line}: `{name}`", path.display()));
            }
        }
        // Outside docs/ the scenarios page is named with its folder.
        let in_docs = path.starts_with("docs");
        for (line, at, _) in occurrences(&text, &scenarios) {
            let before = &text[..at];
            if !in_docs && !before.ends_with("docs/") {
                found.push(format!(
                    "{}:{line}: `{scenarios}` without `docs/`",
                    path.display()
                ));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

/// The sections `§N` (and `§N, §M`, `§N-M`) named right after `at` in `text`.
fn sections_after(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text.trim_start();
    while let Some(r) = rest.strip_prefix('§') {
        let n: String = r.chars().take_while(char::is_ascii_digit).collect();
        if n.is_empty() {
            break;
        }
        out.push(n.clone());
        rest = &r[n.len()..];
        if let Some(r) = rest
            .strip_prefix(", ")
            .or_else(|| rest.strip_prefix(" and "))
        {
            rest = r;
        } else if let Some(r) = rest.strip_prefix('-') {
            rest = r;
            if !rest.starts_with('§') {
                let m: String = rest.chars().take_while(char::is_ascii_digit).collect();
                out.push(m);
                break;
            }
        } else {
            break;
        }
    }
    out
}

#[test]
fn every_docs_reference_names_a_file_and_section_that_exist() {
    let docs = root().join("docs");
    let mut found = Vec::new();
    let mut used = BTreeSet::new();
    for (path, text) in text_files() {
        for (line, at, _) in occurrences(&text, "docs/") {
            // A page of docs/, then optionally ` §N`.
            let tail = &text[at + 5..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || "_-.".contains(*c))
                .collect();
            let name = name.trim_end_matches('.');
            if !name.ends_with(".md") {
                continue;
            }
            let file = docs.join(name);
            let Ok(md) = std::fs::read_to_string(&file) else {
                found.push(format!(
                    "{}:{line}: docs/{name} does not exist",
                    path.display()
                ));
                continue;
            };
            used.insert(name.to_string());
            let numbers: Vec<String> = headings(&md)
                .iter()
                .filter(|(level, _)| *level == 2)
                .filter_map(|(_, h)| h.split_once(". ").map(|(n, _)| n.to_string()))
                .collect();
            for n in sections_after(&tail[name.len()..]) {
                if !numbers.contains(&n) {
                    found.push(format!(
                        "{}:{line}: docs/{name} has no section {n} (it has {numbers:?})",
                        path.display()
                    ));
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
    for name in ["model", "scenarios", "choices"] {
        let page = format!("{name}.md");
        assert!(used.contains(&page), "nothing refers to docs/{page}");
    }
}

/// The targets of the inline links `[text](target)` of a Markdown text,
/// outside code blocks and code spans, with their lines.
fn links(md: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in md.lines().enumerate() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Drop code spans.
        let mut plain = String::new();
        for (i, part) in line.split('`').enumerate() {
            if i % 2 == 0 {
                plain.push_str(part);
            }
        }
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let tail = &rest[i + 2..];
            if let Some(end) = tail.find(')') {
                out.push((n + 1, tail[..end].to_string()));
            }
            rest = tail;
        }
    }
    out
}

#[test]
fn every_markdown_link_and_anchor_exists() {
    let mut found = Vec::new();
    let mut checked = 0;
    for (path, text) in text_files() {
        if path.extension().is_none_or(|e| e != "md") {
            continue;
        }
        let dir = root().join(&path).parent().unwrap().to_path_buf();
        for (line, target) in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (file, fragment) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let file_path = if file.is_empty() {
                root().join(&path)
            } else {
                dir.join(file)
            };
            if !file_path.exists() {
                found.push(format!("{}:{line}: {target}: no such file", path.display()));
                continue;
            }
            if let Some(fragment) = fragment {
                let md = std::fs::read_to_string(&file_path).unwrap_or_default();
                let anchors: Vec<String> = headings(&md).iter().map(|(_, h)| anchor(h)).collect();
                if !anchors.iter().any(|a| a == fragment) {
                    found.push(format!(
                        "{}:{line}: {target}: no heading with anchor #{fragment}",
                        path.display()
                    ));
                }
            }
        }
    }
    assert!(checked > 10, "only {checked} links checked");
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_checks_catch_what_they_look_for() {
    assert_eq!(
        anchor("4. Sliding surfaces and the control laws (eqs 22-37, 44)"),
        "4-sliding-surfaces-and-the-control-laws-eqs-22-37-44"
    );
    assert_eq!(sections_after(" §4, §5 of"), ["4", "5"]);
    assert_eq!(sections_after(" §2-3"), ["2", "3"]);
    assert!(sections_after(" (see)").is_empty());
    assert_eq!(
        links("see [a](docs/model.md#x) and `[b](c)`\n```\n[d](e)\n```\n"),
        [(1, "docs/model.md#x".to_string())]
    );
    assert!(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs").is_dir());
}
