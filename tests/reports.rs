//! The reports `esosmc reproduce` writes (the paper suite and the hardware
//! suite, `report.md` and `report.html`) read as prose: no Rust debug
//! formatting (`Some(…)`, `None`, `[1.0, 2.0]`, `{:?}`), no `NaN` or `inf`, no
//! empty bullet and no sentence broken across bullets; and their figures are
//! whole: every image a report shows is in the output folder, and every
//! figure in the folder is shown.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_esosmc");

/// Runs `esosmc reproduce ARGS --out DIR` into a fresh folder and returns it
/// and what the command printed.
fn reproduce(name: &str, args: &[&str]) -> (PathBuf, String) {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("reports-{name}"));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(BIN)
        .arg("reproduce")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("the binary runs");
    assert!(
        status.status.success(),
        "reproduce {args:?}: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    // Redirected, stderr carries errors only (no progress, no banner).
    assert!(
        status.stderr.is_empty(),
        "reproduce {args:?} wrote to a redirected stderr: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    (out, String::from_utf8_lossy(&status.stdout).into_owned())
}

/// The words of `text` (runs of letters, digits and `_`), with their byte
/// offsets.
fn words(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        let part = c.is_alphanumeric() || c == '_';
        match (part, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, &text[s..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, &text[s..]));
    }
    out.into_iter()
}

/// A bracketed list of numbers or strings, `[0.5, 0.4]` or `["a", "b"]`:
/// what `{:?}` prints for a slice.
fn debug_list(text: &str) -> Option<&str> {
    let mut rest = text;
    while let Some(open) = rest.find('[') {
        let tail = &rest[open + 1..];
        if let Some(close) = tail.find(']') {
            let inner = &tail[..close];
            let items: Vec<&str> = inner.split(", ").collect();
            let number = |s: &str| {
                !s.is_empty()
                    && s.parse::<f64>().is_ok()
                    && s.chars().all(|c| c.is_ascii_digit() || "+-.e".contains(c))
            };
            let string = |s: &str| s.len() >= 2 && s.starts_with('"') && s.ends_with('"');
            if !inner.is_empty()
                && (items.iter().all(|s| number(s)) || items.iter().all(|s| string(s)))
            {
                return Some(&rest[open..open + close + 2]);
            }
        }
        rest = &rest[open + 1..];
    }
    None
}

/// What in one piece of report text looks like a program's output rather
/// than prose.
fn artefacts(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (at, w) in words(text) {
        let after = &text[at + w.len()..];
        let flagged = match w {
            "None" | "NaN" | "nan" | "inf" | "Inf" | "infinity" | "Infinity" => true,
            "Some" | "Ok" | "Err" => after.starts_with('('),
            _ => false,
        };
        if flagged {
            let end = (at + w.len() + 12).min(text.len());
            let end = (end..=text.len())
                .find(|&i| text.is_char_boundary(i))
                .unwrap_or(text.len());
            found.push(format!("`{w}` in “…{}…”", &text[at..end]));
        }
    }
    if let Some(list) = debug_list(text) {
        found.push(format!("a debug-formatted list {list}"));
    }
    for pat in ["{:", "{}", ":?}", "\\n"] {
        if text.contains(pat) {
            found.push(format!("a format placeholder `{pat}`"));
        }
    }
    // `Name { field: … }`, a debug-formatted struct.
    for (at, w) in words(text) {
        if w.starts_with(char::is_uppercase) && text[at + w.len()..].starts_with(" { ") {
            let tail = &text[at + w.len() + 3..];
            if tail.split_once(": ").is_some_and(|(k, _)| {
                !k.is_empty() && k.chars().all(|c| c.is_ascii_lowercase() || c == '_')
            }) {
                found.push(format!("a debug-formatted struct `{w} {{ …`"));
            }
        }
    }
    found
}

/// Words that cannot end a sentence or a list item.
const DANGLING: [&str; 22] = [
    "the", "a", "an", "and", "or", "of", "to", "at", "with", "for", "in", "by", "on", "from", "as",
    "is", "are", "than", "that", "per", "its", "their",
];

/// The problems of one bulleted list: empty items, and items that end in the
/// middle of a sentence (a dangling word or comma, or no closing punctuation
/// before an item that goes on in lower case).
fn list_problems(items: &[String]) -> Vec<String> {
    let mut found = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let item = item.trim();
        if item.is_empty() {
            found.push(format!("item {} of a list is empty", i + 1));
            continue;
        }
        let last = item.rsplit(' ').next().unwrap_or_default();
        let dangling = item.ends_with([',', ';', '(', '-', '–', '—'])
            || DANGLING.contains(&last.to_lowercase().as_str());
        let next_lower = items
            .get(i + 1)
            .and_then(|n| n.trim().chars().next())
            .is_some_and(char::is_lowercase);
        let closed = item.ends_with(['.', '!', '?', ':', ')', '`', '°']);
        if dangling || (next_lower && !closed) {
            found.push(format!(
                "a sentence broken across list items: “{}” / “{}”",
                item,
                items.get(i + 1).map_or("", |s| s.as_str())
            ));
        }
    }
    found
}

/// The bulleted lists of a Markdown text, each as its items.
fn markdown_lists(md: &str) -> Vec<Vec<String>> {
    let mut lists = Vec::new();
    let mut current: Vec<String> = Vec::new();
    for line in md.lines() {
        if let Some(item) = line
            .strip_prefix("- ")
            .or((line.trim() == "-").then_some(""))
        {
            current.push(item.to_string());
        } else if !current.is_empty() {
            lists.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        lists.push(current);
    }
    lists
}

/// `html` without its tags (and without the `<style>` sheet), entities kept.
fn html_text(html: &str) -> String {
    let body = match (html.find("<style>"), html.find("</style>")) {
        (Some(a), Some(b)) => format!("{}{}", &html[..a], &html[b + 8..]),
        _ => html.to_string(),
    };
    // Tags as spaces, `<code>` as the backticks of Markdown.
    let mut out = String::new();
    let mut tag: Option<String> = None;
    for c in body.chars() {
        match (c, tag.as_mut()) {
            ('<', None) => tag = Some(String::new()),
            ('>', Some(t)) => {
                out.push(if t == "code" || t == "/code" {
                    '`'
                } else {
                    ' '
                });
                tag = None;
            }
            (_, Some(t)) => t.push(c),
            (_, None) => out.push(c),
        }
    }
    out
}

/// The `<ul>` lists of an HTML page, each as the text of its items.
fn html_lists(html: &str) -> Vec<Vec<String>> {
    let mut lists = Vec::new();
    for ul in html.split("<ul>").skip(1) {
        let ul = ul.split("</ul>").next().unwrap_or_default();
        let items = ul
            .split("<li>")
            .skip(1)
            .map(|li| html_text(li.split("</li>").next().unwrap_or_default()))
            .map(|t| t.split_whitespace().collect::<Vec<_>>().join(" "))
            .collect();
        lists.push(items);
    }
    lists
}

/// The targets of `![…](TARGET)` and `[…](TARGET)` links in Markdown.
fn markdown_links(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = md;
    while let Some(i) = rest.find("](") {
        let tail = &rest[i + 2..];
        if let Some(end) = tail.find(')') {
            out.push(tail[..end].to_string());
        }
        rest = &rest[i + 2..];
    }
    out
}

/// The names in a folder with extension `ext`.
fn files_with(dir: &Path, ext: &str) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .expect("output folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(&format!(".{ext}")))
        .collect()
}

/// Every problem of the report in `dir`.
fn lint(dir: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    let text = html_text(&html);

    for (n, line) in md.lines().enumerate() {
        for a in artefacts(line) {
            problems.push(format!("report.md:{}: {a}", n + 1));
        }
    }
    for a in artefacts(&text) {
        problems.push(format!("report.html: {a}"));
    }
    for list in markdown_lists(&md) {
        problems.extend(
            list_problems(&list)
                .into_iter()
                .map(|p| format!("report.md: {p}")),
        );
    }
    for list in html_lists(&html) {
        problems.extend(
            list_problems(&list)
                .into_iter()
                .map(|p| format!("report.html: {p}")),
        );
    }

    // Figures: what the Markdown links is in the folder, and the reverse.
    let links: BTreeSet<String> = markdown_links(&md).into_iter().collect();
    for link in &links {
        if !link.contains("://") && !dir.join(link).is_file() {
            problems.push(format!(
                "report.md links {link}, which is not in the folder"
            ));
        }
    }
    for ext in ["png", "svg"] {
        for f in files_with(dir, ext) {
            if !links.contains(&f) {
                problems.push(format!("{f} is written but report.md does not show it"));
            }
            let stem = f.trim_end_matches(&format!(".{ext}"));
            if !html.contains(&format!("<figure id=\"{stem}\">")) {
                problems.push(format!("{f} is written but report.html does not show it"));
            }
        }
    }
    // The HTML embeds every figure it shows, and shows nothing missing.
    for fig in html.split("<figure id=\"").skip(1) {
        let stem = fig.split('"').next().unwrap_or_default();
        if !dir.join(format!("{stem}.png")).is_file() {
            problems.push(format!(
                "report.html shows {stem}, which is not in the folder"
            ));
        }
        let img = fig.split("<img src=\"").nth(1).unwrap_or_default();
        if !img.starts_with("data:image/png;base64,") {
            problems.push(format!("report.html does not embed {stem}.png"));
        }
    }
    if files_with(dir, "png").is_empty() {
        problems.push("no figure written".into());
    }
    problems
}

#[test]
fn the_lint_finds_what_it_looks_for() {
    // Text of earlier reports, each a problem this test must keep out.
    for bad in [
        "- actuator limit per channel: Some([30.0])",
        "- masses [2.0, 1.5] kg",
        "- value NaN here",
        "- max |u| = inf",
        "- limit: None",
        "- a placeholder {:?} left",
        "- Effects { noise_std: 0.1 }",
    ] {
        assert!(!artefacts(bad).is_empty(), "not flagged: {bad}");
    }
    for good in [
        "No value was tuned towards the paper's tables.",
        "![Figure 7](fig07_case1_error.png) ([SVG](fig07_case1_error.svg))",
        "| 1.437098 | 2.404196 | informative | infinite |",
        "I = (0.041667, 0.020000) kg·m²",
    ] {
        assert!(
            artefacts(good).is_empty(),
            "flagged: {good}: {:?}",
            artefacts(good)
        );
    }
    let broken: Vec<String> = [
        "Tuning rule, the same for all four controllers (Gao's bandwidth rule): the",
        "same nominal model b0 = 1, the same tracking bandwidth ωc = 5 rad/s and the",
        "pid                   closed-loop poles of the nominal plant (x'' = u) at",
        "(s + ωc)³: kp = 3ωc² = 75, ki = ωc³ = 125, kd = 3ωc = 15;",
        "derivative filter 1/ωo; anti-windup gain ωc; output",
        "limit = actuator limit",
    ]
    .map(String::from)
    .to_vec();
    assert_eq!(
        list_problems(&broken).len(),
        5,
        "{:?}",
        list_problems(&broken)
    );
    let whole: Vec<String> = [
        "Channel x, by mean |e|, best first: PIDSMC (0.1313°), SMC (0.1397°).",
        "`eso-smc` and `eso-pidsmc`: Table 1 as published (c1 = ωc, a = ωo).",
        "`fig03.png`, `fig03.svg`: Figure 3: s/x₃ (eq 53), a = 30, K = 20",
        "`report.md`, `report.html`: this report",
    ]
    .map(String::from)
    .to_vec();
    assert!(
        list_problems(&whole).is_empty(),
        "{:?}",
        list_problems(&whole)
    );
    assert_eq!(list_problems(&[String::new()]).len(), 1);
}

#[test]
fn the_paper_report_reads_as_prose_and_shows_every_figure() {
    let (dir, stdout) = reproduce("paper", &[]);
    let problems = lint(&dir);
    assert!(problems.is_empty(), "{}", problems.join("\n"));

    // The terminal summary says in one line where the run differs from the
    // paper, item by item as the report's section lists them, and where the
    // report explains it.
    let section = "Where this run and the paper disagree, and why";
    let line = stdout
        .lines()
        .find(|l| l.starts_with("Differs from the paper: "))
        .unwrap_or_else(|| panic!("no differences line in\n{stdout}"));
    let report = dir.join("report.md");
    assert!(
        line.ends_with(&format!("; see {} §{section}", report.display())),
        "{line}"
    );
    let md = std::fs::read_to_string(&report).unwrap();
    let body = md
        .split(&format!("## {section}\n"))
        .nth(1)
        .expect("the report has the section");
    let listed: Vec<&str> = body
        .lines()
        .skip_while(|l| !l.starts_with("- "))
        .take_while(|l| l.starts_with("- "))
        .collect();
    let items: Vec<&str> = line
        .trim_start_matches("Differs from the paper: ")
        .split("; ")
        .filter(|i| !i.starts_with("see "))
        .collect();
    assert_eq!(items.len(), listed.len(), "{line}\n{}", listed.join("\n"));
    for (item, bullet) in items.iter().zip(&listed) {
        // `case1 (Table 2) PIDSMC/SMC 1.655, paper 0.644` and
        // `- **case1 (Table 2)**: PIDSMC/SMC = 1.655 against the paper's 0.644 …`
        let what = item.split(" PIDSMC/SMC").next().unwrap();
        let head = what.split(' ').next().unwrap();
        assert!(bullet.contains(&format!("**{head}")), "{item} / {bullet}");
        for number in item.split([' ', ',']).filter(|w| w.parse::<f64>().is_ok()) {
            assert!(
                bullet.contains(number),
                "{number} of {item} not in {bullet}"
            );
        }
    }
    // Case 1 (the reversal of Table 2) is always among them.
    assert!(
        items[0].starts_with("case1 (Table 2) PIDSMC/SMC "),
        "{line}"
    );
}

#[test]
fn the_hardware_report_reads_as_prose_and_shows_every_figure_with_a_quiet_stderr() {
    let (dir, _) = reproduce("hardware", &["--suite", "hardware"]);
    let problems = lint(&dir);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_robots_report_reads_as_prose_and_shows_every_figure_and_status() {
    let (dir, printed) = reproduce("robots", &["--suite", "robots"]);
    let problems = lint(&dir);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    // Every controller of both robots has its status line.
    for robot in ["UR5", "Franka Panda"] {
        assert!(md.contains(robot), "{robot}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("metrics.json")).unwrap()).unwrap();
    let status = json["status"].as_array().unwrap();
    assert_eq!(status.len(), 8);
    for s in status {
        let (state, message) = (
            s["status"].as_str().unwrap(),
            s["message"].as_str().unwrap(),
        );
        assert!(
            ["completed", "lost tracking"].contains(&state),
            "{s}: a diverged run fails the suite"
        );
        assert_eq!(state == "completed", message.is_empty(), "{s}");
        assert!(md.contains(&format!("| {state} |")), "{state}");
    }
    assert!(printed.contains("wrote"), "{printed}");
}

#[test]
fn a_diverging_robot_controller_is_reported_and_fails_the_suite() {
    use esosmc::suites::robots::{robots, RobotScenario, ROBOT_SCENARIOS};
    // The UR5 with its first controller's observer started at zero: it
    // diverges (tests/robots.rs), the other three complete.
    let text: &'static str = Box::leak(
        ROBOT_SCENARIOS[0]
            .text
            .replacen(
                "\nobserver_start = \"measured\"",
                "\nobserver_start = \"zero\"",
                1,
            )
            .into_boxed_str(),
    );
    let ur5 = RobotScenario {
        text,
        ..ROBOT_SCENARIOS[0]
    };
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reports-robots-diverged");
    let _ = std::fs::remove_dir_all(&out);
    let err = robots(&out, &[ur5]).expect_err("a diverged controller fails the suite");
    let msg = err.to_string();
    assert!(
        msg.contains("1 controller(s) diverged") && msg.contains("ESO-based SMC"),
        "{msg}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).expect("the report is written");
    assert!(md.contains("| ESO-based SMC | diverged |"), "{md}");
    assert_eq!(
        md.matches("| completed |").count() + md.matches("| lost tracking |").count(),
        3
    );
    let _ = std::fs::remove_dir_all(&out);
}
