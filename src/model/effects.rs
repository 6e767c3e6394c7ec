//! Real-world effects between the controller and the plant, applied identically
//! to every controller of a scenario: measurement noise and quantisation,
//! actuator saturation and rate limit, and an input delay of whole samples.
//!
//! In sampled-data mode, at each control sample `k` of channel `i`:
//!
//! ```text
//! y_meas = Q(y + n_k),          n_k ~ N(0, σ²) (seeded), Q(v) = q·round(v/q)
//! u_cmd  = law(y_meas)
//! u_lim  = clamp(u_cmd, ±u_max)                        saturation
//! u_k    = clamp(u_lim, u_{k-1} ± rate·Ts)             rate limit
//! law.advance(…, u_k)                                  the controller is told u_k
//! plant input = u_{k-D}  (zero before the first D samples)   delay
//! ```
//!
//! In continuous mode only the saturation applies (the others need samples).

/// The effects of a scenario. All optional; `Effects::default()` is none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Effects {
    /// Standard deviation of the Gaussian measurement noise (position units).
    pub noise_std: f64,
    /// Seed of the noise generator.
    pub noise_seed: u64,
    /// Measurement quantisation step (position units), e.g. `2π/4096` for a
    /// 12-bit encoder; zero for none.
    pub quantisation_step: f64,
    /// Per channel, the actuator limit `|u| ≤ u_max` (`None`: unlimited).
    pub input_limit: Option<Vec<f64>>,
    /// Per channel, the actuator rate limit `|du/dt| ≤ rate` (`None`: none).
    pub rate_limit: Option<Vec<f64>>,
    /// Input delay in whole control samples.
    pub delay_samples: usize,
}

/// The longest input delay accepted, in samples.
pub const MAX_DELAY_SAMPLES: usize = 64;

impl Effects {
    /// True when an effect that needs sampled-data mode is set.
    pub fn needs_samples(&self) -> bool {
        self.noise_std > 0.0
            || self.quantisation_step > 0.0
            || self.rate_limit.is_some()
            || self.delay_samples > 0
    }

    /// The measured value of `y` with noise `n` and quantisation.
    #[inline]
    pub fn measure(&self, y: f64, noise: f64) -> f64 {
        let v = y + self.noise_std * noise;
        if self.quantisation_step > 0.0 {
            self.quantisation_step * (v / self.quantisation_step).round()
        } else {
            v
        }
    }

    /// The input after saturation (channel `ch`).
    #[inline]
    pub fn saturate(&self, ch: usize, u: f64) -> f64 {
        match &self.input_limit {
            Some(l) => u.clamp(-l[ch], l[ch]),
            None => u,
        }
    }

    /// The input after saturation and rate limit, given the previous applied
    /// input and the sample period.
    #[inline]
    pub fn limit(&self, ch: usize, u: f64, previous: f64, ts: f64) -> f64 {
        let u = self.saturate(ch, u);
        match &self.rate_limit {
            Some(r) => u.clamp(previous - r[ch] * ts, previous + r[ch] * ts),
            None => u,
        }
    }
}

/// A reproducible standard-normal generator: SplitMix64 for the bits and the
/// Box–Muller transform for the distribution. Written here (a dozen lines) so
/// that the sequence for a seed is fixed by this code alone, on every platform
/// and every version of every dependency.
#[derive(Clone, Debug)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Gaussian {
            state: seed,
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// The next standard-normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// A fixed-size delay line of whole samples (no allocation).
#[derive(Clone, Copy, Debug)]
pub struct DelayLine {
    buf: [f64; MAX_DELAY_SAMPLES],
    delay: usize,
    head: usize,
}

impl DelayLine {
    /// A delay of `delay ≤ MAX_DELAY_SAMPLES` samples, initially all zero.
    pub fn new(delay: usize) -> Self {
        DelayLine {
            buf: [0.0; MAX_DELAY_SAMPLES],
            delay: delay.min(MAX_DELAY_SAMPLES),
            head: 0,
        }
    }

    /// Pushes `u` and returns the value pushed `delay` samples ago.
    #[inline]
    pub fn push(&mut self, u: f64) -> f64 {
        if self.delay == 0 {
            return u;
        }
        let out = self.buf[self.head];
        self.buf[self.head] = u;
        self.head = (self.head + 1) % self.delay;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_has_unit_variance_and_is_reproducible() {
        let mut g = Gaussian::new(7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| g.sample()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        let mut h = Gaussian::new(7);
        assert_eq!(h.sample(), xs[0]);
        assert_ne!(Gaussian::new(8).sample(), xs[0]);
    }

    #[test]
    fn delay_line_delays_by_whole_samples() {
        let mut d = DelayLine::new(3);
        let out: Vec<f64> = (1..=6).map(|k| d.push(k as f64)).collect();
        assert_eq!(out, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        let mut z = DelayLine::new(0);
        assert_eq!(z.push(5.0), 5.0);
    }

    #[test]
    fn limits_and_quantisation() {
        let e = Effects {
            quantisation_step: 0.5,
            input_limit: Some(vec![2.0]),
            rate_limit: Some(vec![10.0]),
            ..Effects::default()
        };
        assert_eq!(e.measure(0.74, 0.0), 0.5);
        assert_eq!(e.measure(0.76, 0.0), 1.0);
        assert_eq!(e.limit(0, 5.0, 0.0, 0.1), 1.0); // rate: 10 · 0.1
        assert_eq!(e.limit(0, 5.0, 1.9, 0.1), 2.0); // saturation
        assert_eq!(e.limit(0, -5.0, 0.0, 1.0), -2.0);
    }
}
