//! Recorded time series of a run, and the metrics of a run, as sinks of the
//! runner.

use crate::analysis::metrics::{
    ChannelAccumulator, ChannelMetrics, MetricSample, TrackingAccumulator, TrackingMetrics,
};
use crate::analysis::step::ReferenceShape;
use crate::analysis::ErrorAccumulator;
use crate::scenario::Scenario;
use crate::sim::runner::{ChannelSample, Sink};

/// Every output sample of one run: `times[k]` and `channels[ch][k]`.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Per channel, the samples in time order.
    pub channels: Vec<Vec<ChannelSample>>,
}

impl Recording {
    /// The most samples [`Self::with_capacity`] reserves.
    pub const MAX_RESERVED: usize = 1 << 17;

    /// An empty recording for `channels` channels, with room for `samples`
    /// (at most [`Self::MAX_RESERVED`] reserved up front; more grow as they
    /// come).
    pub fn with_capacity(channels: usize, samples: usize) -> Self {
        let samples = samples.min(Self::MAX_RESERVED);
        Recording {
            times: Vec::with_capacity(samples),
            channels: (0..channels).map(|_| Vec::with_capacity(samples)).collect(),
        }
    }
}

impl Sink for Recording {
    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        self.times.push(t);
        for (series, s) in self.channels.iter_mut().zip(channels) {
            series.push(*s);
        }
    }
}

/// The shape of each channel's reference over the run, `[0, duration]`, for
/// the step metrics ([`ReferenceShape::of`]).
pub fn reference_shapes(scenario: &Scenario) -> Vec<ReferenceShape> {
    scenario
        .references
        .iter()
        .map(|r| ReferenceShape::of(r, 0.0, scenario.duration))
        .collect()
}

/// The unit of each channel (rad when the scenario lists none).
fn units(scenario: &Scenario) -> impl Iterator<Item = crate::analysis::metrics::Unit> + '_ {
    (0..scenario.plant.channels()).map(|c| scenario.units.get(c).copied().unwrap_or_default())
}

/// Streaming metrics of one run (no time series kept).
#[derive(Clone, Debug)]
pub struct MetricsSink {
    channels: Vec<ChannelAccumulator>,
}

impl MetricsSink {
    /// Accumulators for each channel of controller `index` of `scenario`
    /// (its laws, the channels' units and references). An index beyond the
    /// controllers gives no margin terms.
    pub fn new(scenario: &Scenario, index: usize) -> Self {
        let laws = scenario.controllers.get(index).map(|c| &c.channels[..]);
        MetricsSink {
            channels: units(scenario)
                .zip(reference_shapes(scenario))
                .enumerate()
                .map(|(c, (unit, shape))| {
                    let margin = laws.and_then(|l| l.get(c)).and_then(|l| l.margin_terms());
                    ChannelAccumulator::for_channel(margin, unit, shape)
                })
                .collect(),
        }
    }

    /// The metrics, with the given channel names.
    pub fn finish(&self, names: &[String]) -> Vec<ChannelMetrics> {
        self.channels
            .iter()
            .zip(names)
            .map(|(a, n)| a.finish(n))
            .collect()
    }
}

impl Sink for MetricsSink {
    #[inline]
    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        for (acc, s) in self.channels.iter_mut().zip(channels) {
            acc.push(&MetricSample {
                t,
                e: s.e,
                u: s.u,
                x3_error: s.x3 - s.terms.xhat.x3,
                x2_error: s.velocity - s.terms.xhat.x2,
            });
        }
    }
}

/// Streaming tracking-error metrics of one run ([`TrackingMetrics`]): no time
/// series, and no evaluation of the law or the plant at the output samples in
/// continuous mode ([`Sink::TRACKING_ONLY`]). For gain sweeps that rank on the
/// tracking error.
#[derive(Clone, Debug)]
pub struct TrackingSink {
    channels: Vec<TrackingAccumulator>,
}

impl TrackingSink {
    /// Accumulators for each channel of `scenario` (their units and
    /// references).
    pub fn new(scenario: &Scenario) -> Self {
        TrackingSink {
            channels: units(scenario)
                .zip(reference_shapes(scenario))
                .map(|(unit, shape)| TrackingAccumulator::for_channel(unit, shape))
                .collect(),
        }
    }

    /// The metrics, with the given channel names.
    pub fn finish(&self, names: &[String]) -> Vec<TrackingMetrics> {
        self.channels
            .iter()
            .zip(names)
            .map(|(a, n)| a.finish(n))
            .collect()
    }
}

impl Sink for TrackingSink {
    const TRACKING_ONLY: bool = true;

    #[inline]
    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        for (acc, s) in self.channels.iter_mut().zip(channels) {
            acc.push(t, s.e);
        }
    }

    #[inline]
    fn tracking_errors(&mut self, t: &[f64], e: &[&[f64]]) {
        for (acc, e) in self.channels.iter_mut().zip(e) {
            acc.push_all(t, e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_reserves_a_bounded_recording() {
        // 1e8 samples used to reserve 12 GB up front and abort.
        let r = Recording::with_capacity(2, 100_000_000);
        assert!(r.times.capacity() <= Recording::MAX_RESERVED);
        assert!(r
            .channels
            .iter()
            .all(|c| c.capacity() <= Recording::MAX_RESERVED));
        assert_eq!(r.channels.len(), 2);
        let small = Recording::with_capacity(1, 11);
        assert!(small.times.capacity() >= 11);
    }
}
