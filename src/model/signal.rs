//! Time signals for references and disturbances, each with analytic first and
//! second derivatives.
//!
//! A signal evaluates to `(v, v', v'')` at time `t` (seconds). The derivatives
//! are exact (no finite differences); at a jump (a [`Signal::Step`], the switch
//! of a [`Signal::Piecewise`]) the right-hand value is taken and the impulse in
//! the derivative is ignored, as a simulator sees it.

use esosmc_core::Reference;

/// A signal of time. Angles in rad, angular frequencies in rad/s, times in s.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// `v(t) = value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `v(t) = before` for `t < time`, `after` from `time` on.
    Step {
        /// Switch time (s).
        time: f64,
        /// Value before the switch.
        before: f64,
        /// Value from the switch on.
        after: f64,
    },
    /// `v(t) = offset` for `t < start`, `offset + slope (t - start)` after.
    Ramp {
        /// Slope (units per second).
        slope: f64,
        /// Start time (s).
        start: f64,
        /// Value before the start.
        offset: f64,
    },
    /// `v(t) = offset + amplitude sin(omega t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency (rad/s).
        omega: f64,
        /// Phase (rad).
        phase: f64,
        /// Constant offset.
        offset: f64,
    },
    /// The sum of the terms.
    Sum(Vec<Signal>),
    /// `pieces[i]` on `[breaks[i-1], breaks[i])`, with `breaks` increasing;
    /// `pieces.len() == breaks.len() + 1`. Each piece is evaluated at the
    /// absolute time `t`.
    Piecewise {
        /// Switch times (s), strictly increasing.
        breaks: Vec<f64>,
        /// One more piece than breaks.
        pieces: Vec<Signal>,
    },
    /// Quintic point-to-point move from `from` to `to` over `[start, start +
    /// duration]` with zero velocity and acceleration at both ends, held before
    /// and after: `v = from + (to - from)(10 τ³ - 15 τ⁴ + 6 τ⁵)`,
    /// `τ = (t - start)/duration`.
    Quintic {
        /// Start time (s).
        start: f64,
        /// Duration of the move (s), positive.
        duration: f64,
        /// Initial value.
        from: f64,
        /// Final value.
        to: f64,
    },
}

/// The index of the piece of a [`Signal::Piecewise`] that holds at `t`: the
/// number of breaks at or before `t` (by binary search over the increasing
/// breaks: `O(log n)`; 0 for a NaN `t`).
#[inline]
fn piece_at(breaks: &[f64], t: f64) -> usize {
    breaks.partition_point(|&b| t >= b)
}

/// The largest `|v''|` of the quintic profile per unit move, `10/√3` (at
/// `τ = (3 ± √3)/6`), rounded up.
const QUINTIC_MAX_ACCELERATION: f64 = 5.774;
/// The largest `|v'|` of the quintic profile per unit move (at `τ = 1/2`).
const QUINTIC_MAX_VELOCITY: f64 = 1.875;

/// The quintic's position profile `p(s) = s³ (10 - 15 s + 6 s²)` on
/// `0 ≤ s ≤ 1`, one expression for [`Signal::eval`] and [`Signal::value`] so
/// that both round alike.
#[inline]
fn quintic_profile(s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    s3 * (10.0 - 15.0 * s + 6.0 * s2)
}

impl Signal {
    /// The zero signal.
    pub fn zero() -> Self {
        Signal::Constant { value: 0.0 }
    }

    /// `(v, v', v'')` at time `t`.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        match self {
            Signal::Constant { value } => [*value, 0.0, 0.0],
            Signal::Step {
                time,
                before,
                after,
            } => [if t < *time { *before } else { *after }, 0.0, 0.0],
            Signal::Ramp {
                slope,
                start,
                offset,
            } => {
                if t < *start {
                    [*offset, 0.0, 0.0]
                } else {
                    [offset + slope * (t - start), *slope, 0.0]
                }
            }
            Signal::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let (s, c) = (omega * t + phase).sin_cos();
                [
                    offset + amplitude * s,
                    amplitude * omega * c,
                    -amplitude * omega * omega * s,
                ]
            }
            Signal::Sum(terms) => terms.iter().fold([0.0; 3], |acc, s| {
                let v = s.eval(t);
                [acc[0] + v[0], acc[1] + v[1], acc[2] + v[2]]
            }),
            Signal::Piecewise { breaks, pieces } => pieces
                .get(piece_at(breaks, t))
                .map_or([0.0; 3], |p| p.eval(t)),
            Signal::Quintic {
                start,
                duration,
                from,
                to,
            } => {
                let d = to - from;
                if t <= *start {
                    [*from, 0.0, 0.0]
                } else if t >= start + duration {
                    [*to, 0.0, 0.0]
                } else {
                    let s = (t - start) / duration;
                    let (s2, p) = (s * s, quintic_profile(s));
                    let dp = 30.0 * s2 * (1.0 - 2.0 * s + s2);
                    let ddp = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2);
                    [
                        from + d * p,
                        d * dp / duration,
                        d * ddp / (duration * duration),
                    ]
                }
            }
        }
    }

    /// The value alone: [`Self::eval`]'s first component, bit for bit,
    /// without the derivatives.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Constant { value } => *value,
            Signal::Sum(terms) => terms.iter().fold(0.0, |acc, s| acc + s.value(t)),
            Signal::Piecewise { breaks, pieces } => {
                pieces.get(piece_at(breaks, t)).map_or(0.0, |p| p.value(t))
            }
            // The same arithmetic as `eval`'s first component.
            Signal::Quintic { .. } => self.eval(t)[0],
            // `sin` alone: `sin_cos` is `(sin, cos)` (std), the same bits.
            Signal::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * (omega * t + phase).sin(),
            _ => self.eval(t)[0],
        }
    }

    /// Upper bounds on `|v|`, `|v'|` and `|v''|` over `0 ≤ t ≤ t_end`: exact
    /// for the simple kinds, by the triangle inequality for a sum, the largest
    /// over all pieces for a piecewise signal. (Infinite when the signal's
    /// own numbers overflow.) The scale of a scenario is built from them
    /// ([`crate::sim::scale`]).
    pub fn magnitude(&self, t_end: f64) -> [f64; 3] {
        match self {
            Signal::Constant { value } => [value.abs(), 0.0, 0.0],
            Signal::Step { before, after, .. } => [before.abs().max(after.abs()), 0.0, 0.0],
            Signal::Ramp { slope, start, .. } => {
                // Linear between its corners: the extremes are at the ends
                // of the run and at the start of the ramp.
                let v = [0.0, start.clamp(0.0, t_end.max(0.0)), t_end]
                    .iter()
                    .fold(0.0_f64, |m, &t| m.max(self.value(t).abs()));
                let d = if *start <= t_end { slope.abs() } else { 0.0 };
                [v, d, 0.0]
            }
            Signal::Sine {
                amplitude,
                omega,
                offset,
                ..
            } => {
                let a = amplitude.abs();
                [offset.abs() + a, a * omega, a * omega * omega]
            }
            Signal::Sum(terms) => terms.iter().fold([0.0; 3], |acc, s| {
                let m = s.magnitude(t_end);
                [acc[0] + m[0], acc[1] + m[1], acc[2] + m[2]]
            }),
            Signal::Piecewise { pieces, .. } => pieces.iter().fold([0.0; 3], |acc, s| {
                let m = s.magnitude(t_end);
                [acc[0].max(m[0]), acc[1].max(m[1]), acc[2].max(m[2])]
            }),
            Signal::Quintic {
                duration, from, to, ..
            } => {
                let d = (to - from).abs();
                [
                    from.abs().max(to.abs()),
                    QUINTIC_MAX_VELOCITY * d / duration,
                    QUINTIC_MAX_ACCELERATION * d / (duration * duration),
                ]
            }
        }
    }

    /// The signal at `t` as a controller [`Reference`].
    pub fn reference(&self, t: f64) -> Reference<f64> {
        let [r, dr, ddr] = self.eval(t);
        Reference { r, dr, ddr }
    }

    /// Times at which the signal or one of its first two derivatives jumps,
    /// sorted, without duplicates. An integrator should land on them.
    pub fn discontinuities(&self) -> Vec<f64> {
        let mut out = Vec::new();
        self.collect_discontinuities(&mut out);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    fn collect_discontinuities(&self, out: &mut Vec<f64>) {
        match self {
            Signal::Constant { .. } | Signal::Sine { .. } => {}
            Signal::Step { time, .. } => out.push(*time),
            Signal::Ramp { start, slope, .. } => {
                if *slope != 0.0 {
                    out.push(*start)
                }
            }
            Signal::Sum(terms) => terms.iter().for_each(|s| s.collect_discontinuities(out)),
            Signal::Piecewise { breaks, pieces } => {
                out.extend_from_slice(breaks);
                pieces.iter().for_each(|s| s.collect_discontinuities(out));
            }
            // A quintic is C² at both ends (v'' = 0 there): the third derivative
            // jumps, which RK4 tolerates with a local error of a step.
            Signal::Quintic { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the value must match the analytic derivatives.
    fn check_derivatives(s: &Signal, ts: &[f64]) {
        let h = 1e-5;
        for &t in ts {
            let [_, d, dd] = s.eval(t);
            let fd = (s.value(t + h) - s.value(t - h)) / (2.0 * h);
            let fdd = (s.eval(t + h)[1] - s.eval(t - h)[1]) / (2.0 * h);
            assert!(
                (fd - d).abs() < 1e-6 * (1.0 + d.abs()),
                "{s:?} t={t}: {fd} vs {d}"
            );
            assert!(
                (fdd - dd).abs() < 1e-5 * (1.0 + dd.abs()),
                "{s:?} t={t}: {fdd} vs {dd}"
            );
        }
    }

    /// A ramp of slope 0.5 from 0 plus a unit sine of frequency `omega`.
    fn ramp_plus_sine(omega: f64) -> Signal {
        Signal::Sum(vec![
            Signal::Ramp {
                slope: 0.5,
                start: 0.0,
                offset: 0.0,
            },
            Signal::Sine {
                amplitude: 1.0,
                omega,
                phase: 0.0,
                offset: 0.0,
            },
        ])
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        let ts = [0.3, 1.1, 2.0, 3.7, 6.0];
        check_derivatives(
            &Signal::Sine {
                amplitude: 10.0,
                omega: 0.9,
                phase: 0.2,
                offset: 1.0,
            },
            &ts,
        );
        check_derivatives(
            &Signal::Quintic {
                start: 0.0,
                duration: 4.0,
                from: 0.0,
                to: 1.5,
            },
            &ts,
        );
        check_derivatives(&ramp_plus_sine(1.0), &ts);
    }

    #[test]
    fn quintic_meets_its_boundary_conditions() {
        let q = Signal::Quintic {
            start: 1.0,
            duration: 4.0,
            from: 0.5,
            to: 2.0,
        };
        assert_eq!(q.eval(0.0), [0.5, 0.0, 0.0]);
        assert_eq!(q.eval(5.0), [2.0, 0.0, 0.0]);
        let mid = q.eval(3.0);
        assert!((mid[0] - 1.25).abs() < 1e-15);
        // Peak velocity of the quintic: 15/8 of the mean velocity.
        assert!((mid[1] - 1.875 * 1.5 / 4.0).abs() < 1e-14);
        for t in [1.0 + 1e-9, 5.0 - 1e-9] {
            let v = q.eval(t);
            assert!(v[1].abs() < 1e-7 && v[2].abs() < 1e-7);
        }
    }

    #[test]
    fn magnitudes_bound_the_signals_and_their_derivatives() {
        let signals = [
            Signal::Constant { value: -2.0 },
            Signal::Step {
                time: 1.0,
                before: 0.5,
                after: -3.0,
            },
            Signal::Ramp {
                slope: -0.5,
                start: 2.0,
                offset: 1.0,
            },
            Signal::Ramp {
                slope: 2.0,
                start: -1.0,
                offset: 0.0,
            },
            Signal::Sine {
                amplitude: -10.0,
                omega: 0.9,
                phase: 0.3,
                offset: 1.0,
            },
            Signal::Quintic {
                start: 1.0,
                duration: 4.0,
                from: 0.5,
                to: -2.0,
            },
            ramp_plus_sine(3.0),
            Signal::Piecewise {
                breaks: vec![2.0, 5.0],
                pieces: vec![
                    Signal::Constant { value: 1.0 },
                    Signal::Sine {
                        amplitude: 4.0,
                        omega: 2.0,
                        phase: 0.0,
                        offset: 0.0,
                    },
                    Signal::Constant { value: -7.0 },
                ],
            },
        ];
        let t_end = 10.0;
        for s in &signals {
            let m = s.magnitude(t_end);
            let mut seen = [0.0_f64; 3];
            for k in 0..=10_000 {
                let v = s.eval(k as f64 * t_end / 10_000.0);
                for i in 0..3 {
                    seen[i] = seen[i].max(v[i].abs());
                }
            }
            for i in 0..3 {
                assert!(seen[i] <= m[i] * (1.0 + 1e-12), "{s:?}: {seen:?} vs {m:?}");
            }
            // Tight for the simple kinds: the largest value is reached.
            if !matches!(s, Signal::Sum(_) | Signal::Sine { .. }) {
                assert!(seen[0] >= 0.999 * m[0], "{s:?}: {seen:?} vs {m:?}");
            }
        }
    }

    #[test]
    fn piecewise_finds_its_piece_by_binary_search() {
        let breaks: Vec<f64> = (1..1000).map(|i| i as f64 * 0.01).collect();
        let p = Signal::Piecewise {
            breaks: breaks.clone(),
            pieces: (0..1000)
                .map(|i| Signal::Constant { value: i as f64 })
                .collect(),
        };
        for k in 0..2100 {
            let t = k as f64 * 0.005 - 0.5;
            let linear = breaks.iter().take_while(|&&b| t >= b).count() as f64;
            assert_eq!(p.value(t), linear, "t = {t}");
            assert_eq!(p.eval(t)[0], linear, "t = {t}");
        }
        for b in &breaks {
            assert_eq!(p.value(*b), p.value(b + 1e-9), "at the break {b}");
        }
        assert_eq!(p.value(f64::NAN), 0.0);
    }

    #[test]
    fn piecewise_and_step_switch_at_their_breaks() {
        let p = Signal::Piecewise {
            breaks: vec![5.0],
            pieces: vec![
                Signal::Constant { value: 1.0 },
                Signal::Constant { value: 2.0 },
            ],
        };
        assert_eq!(p.value(4.999), 1.0);
        assert_eq!(p.value(5.0), 2.0);
        let s = Signal::Step {
            time: 2.0,
            before: -1.0,
            after: 3.0,
        };
        assert_eq!((s.value(1.9), s.value(2.0)), (-1.0, 3.0));
        let sum = Signal::Sum(vec![p, s]);
        assert_eq!(sum.discontinuities(), vec![2.0, 5.0]);
    }
}
