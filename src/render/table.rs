//! Rows of the report tables that show one line per channel of each
//! controller.

use crate::analysis::metrics::ChannelMetrics;
use crate::sim::simulate::ControllerResult;

/// One row per channel of each result, in order: the controller's name, the
/// channel's name, then `cells` of that channel's metrics.
pub fn channel_rows(
    results: &[ControllerResult],
    cells: impl Fn(&ChannelMetrics) -> Vec<String>,
) -> Vec<Vec<String>> {
    results
        .iter()
        .flat_map(|r| {
            r.metrics.iter().map(|m| {
                let mut row = vec![r.name.clone(), m.channel.clone()];
                row.extend(cells(m));
                row
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_row_per_channel_of_each_controller() {
        // The arm: two controllers of two channels each, run for 10 ms.
        let mut arm = crate::suites::paper::paper_scenarios().unwrap().remove(4);
        arm.duration = 0.01;
        let results =
            crate::sim::simulate::run_all(&arm, crate::sim::simulate::Keep::MetricsOnly).unwrap();
        let rows = channel_rows(&results, |m| vec![format!("{:.3}", m.mean_abs_error_deg)]);
        let first: Vec<[&str; 2]> = rows
            .iter()
            .map(|r| [r[0].as_str(), r[1].as_str()])
            .collect();
        assert_eq!(
            first,
            [
                ["ESO-based SMC", "q1"],
                ["ESO-based SMC", "q2"],
                ["ESO-based PIDSMC", "q1"],
                ["ESO-based PIDSMC", "q2"],
            ]
        );
        assert_eq!(
            rows[3][2],
            format!("{:.3}", results[1].metrics[1].mean_abs_error_deg)
        );
        assert!(rows.iter().all(|r| r.len() == 3));
    }
}
