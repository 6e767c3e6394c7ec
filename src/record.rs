//! Recorded time series of a run, and the metrics of a run, as sinks of the
//! runner.

use crate::metrics::{
    ChannelAccumulator, ChannelMetrics, MetricSample, TrackingAccumulator, TrackingMetrics,
};
use crate::runner::{ChannelSample, Sink};
use crate::scenario::ControllerSpec;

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

/// Streaming metrics of one run (no time series kept).
#[derive(Clone, Debug)]
pub struct MetricsSink {
    channels: Vec<ChannelAccumulator>,
}

impl MetricsSink {
    /// Accumulators for each channel of `spec`.
    pub fn new(spec: &ControllerSpec) -> Self {
        MetricsSink {
            channels: spec
                .channels
                .iter()
                .map(|law| ChannelAccumulator::new(law.margin_terms()))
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
    /// Accumulators for `channels` channels.
    pub fn new(channels: usize) -> Self {
        TrackingSink {
            channels: vec![TrackingAccumulator::new(); channels],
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
