//! The stated tuning rule of a hardware scenario, read from its leading
//! comment block, and the small text helpers the report sets it with.

/// The stated tuning rule of an embedded scenario, from its leading comment
/// block: the paragraph that starts with "Tuning rule", then one item per
/// controller kind (an indented line `kind  text`, continued by the more
/// indented lines under it), then any closing paragraph.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct TuningRule {
    /// The rule, as one paragraph.
    pub(super) rule: String,
    /// (controller kinds, how the rule sets them), in file order.
    pub(super) items: Vec<(String, String)>,
    /// Paragraphs after the items.
    pub(super) after: Vec<String>,
}

pub(super) fn tuning_rule(text: &str) -> TuningRule {
    let mut out = TuningRule::default();
    let mut started = false;
    for line in text.lines().take_while(|l| l.starts_with('#')) {
        let body = line.trim_start_matches('#');
        let trimmed = body.trim();
        if !started {
            started = trimmed.starts_with("Tuning rule");
            if !started {
                continue;
            }
        }
        let indent = body.len() - body.trim_start().len();
        let join = |to: &mut String, more: &str| {
            if !to.is_empty() && !more.is_empty() {
                to.push(' ');
            }
            to.push_str(more);
        };
        if trimmed.is_empty() {
            if !out.items.is_empty() || !out.after.is_empty() {
                out.after.push(String::new());
            }
        } else if indent <= 1 {
            // A paragraph line: the rule, or text after the items.
            if out.items.is_empty() && out.after.is_empty() {
                join(&mut out.rule, trimmed);
            } else {
                if out.after.is_empty() {
                    out.after.push(String::new());
                }
                let last = out.after.last_mut().expect("pushed");
                join(last, trimmed);
            }
        } else if let (Some((kinds, rest)), true) = (trimmed.split_once("  "), indent <= 3) {
            // `kind  text`: a new item.
            out.items
                .push((kinds.trim().to_string(), rest.trim().to_string()));
        } else if let Some(last) = out.items.last_mut() {
            join(&mut last.1, trimmed);
        } else {
            join(&mut out.rule, trimmed);
        }
    }
    out.after.retain(|p| !p.is_empty());
    out
}

/// `text` as a sentence: a capital first letter and a closing full stop.
pub(super) fn sentence(text: &str) -> String {
    let text = text.trim();
    let mut c = text.chars();
    let mut s: String = match c.next() {
        Some(first) => first.to_uppercase().chain(c).collect(),
        None => return String::new(),
    };
    if !s.ends_with(['.', '!', '?', ':']) {
        s.push('.');
    }
    s
}

/// `text` ending with a full stop (as it is, otherwise).
pub(super) fn full_stop(text: &str) -> String {
    let text = text.trim();
    if text.ends_with(['.', '!', '?']) {
        text.to_string()
    } else {
        format!("{text}.")
    }
}

/// Per-channel values with their unit, as `30` or `25 N·m (q1), 8 N·m (q2)`.
pub(super) fn per_channel(values: &[f64], names: &[String], unit: &str) -> String {
    if values.len() == 1 {
        return format!("{}{unit}", values[0]);
    }
    values
        .iter()
        .zip(names)
        .map(|(v, n)| format!("{v}{unit} ({n})"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suites::hardware::HARDWARE_SCENARIOS;

    #[test]
    fn the_tuning_rule_is_read_as_a_paragraph_and_one_item_per_kind() {
        let rule = tuning_rule(HARDWARE_SCENARIOS[0].1);
        assert!(rule.rule.starts_with("Tuning rule, the same for all four"));
        assert!(rule.rule.ends_with("(c1 = 5, a = 15)."), "{}", rule.rule);
        let kinds: Vec<&str> = rule.items.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(kinds, ["eso-smc / eso-pidsmc", "adrc", "pid"]);
        assert!(rule.items[2].1.ends_with("output limit = actuator limit"));
        assert!(rule.after.is_empty());
        let arm = tuning_rule(HARDWARE_SCENARIOS[1].1);
        assert_eq!(arm.items.len(), 3);
        assert_eq!(arm.after.len(), 1);
        assert!(arm.after[0].starts_with("The true input gain of joint 2"));
    }

    #[test]
    fn sentences_and_channel_lists() {
        assert_eq!(sentence("table 1 as published"), "Table 1 as published.");
        assert_eq!(sentence("Done."), "Done.");
        assert_eq!(full_stop("ωc = 5"), "ωc = 5.");
        assert_eq!(sentence("the rule, per joint:"), "The rule, per joint:");
        assert_eq!(per_channel(&[30.0], &["x".into()], ""), "30");
        assert_eq!(
            per_channel(&[25.0, 8.0], &["q1".into(), "q2".into()], " N·m"),
            "25 N·m (q1), 8 N·m (q2)"
        );
    }
}
