//! What a run yields: tracking metrics ([`metrics`]) and step-response
//! metrics ([`step`]).

pub mod metrics;
pub mod step;

/// Running metrics of a channel's tracking error `e = y - r`, fed its
/// samples `(t_k, e_k)` in time order, one at a time or in batches.
pub trait ErrorAccumulator {
    /// Adds the errors `e[j]` sampled at `t[j]` (in time order; the shorter
    /// slice sets the count): the same arithmetic as [`Self::push`] on each
    /// in turn, bit for bit.
    fn push_all(&mut self, t: &[f64], e: &[f64]);

    /// Adds the error `e` sampled at `t` (after every sample pushed so far).
    #[inline]
    fn push(&mut self, t: f64, e: f64) {
        self.push_all(&[t], &[e]);
    }
}
