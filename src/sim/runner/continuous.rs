//! Continuous mode: the controller states integrated together with the plant,
//! by fixed-step RK4 or by an adaptive method ([`Adaptive`]: Dormand–Prince
//! 5(4), DOP853, RODAS4).
//!
//! The loop is compiled once per channel count, with the state on an array of
//! its exact length `N = 2 C + LAW_STATE_LEN · C` for `C` channels (6 for the
//! second-order channel, 12 for the arm), constant signals resolved once, and
//! the divergence check reduced to one comparison per state on the hot path.
//!
//! Every integrator ends a step on every known jump of the signals
//! ([`Signal::discontinuities`] of the references and disturbances): the stages
//! at the jump time itself are evaluated from the left (at the largest `f64`
//! below it), and the steps after it start from the right-hand value. A jump
//! that falls inside a fixed RK4 step splits that step in two. All sample at
//! the same times, those of the RK4 grid, `t_k = (k · m) · dt` with `m` steps
//! per output sample: RK4 lands on them, the adaptive methods interpolate them
//! with their dense output.
//!
//! Every integrator's work is bounded. RK4 takes `duration_s / step_s` steps
//! (at most [`crate::scenario::MAX_STEPS`]) plus one per jump; an adaptive
//! method stops with [`Cause::StepTooSmall`] when it needs a step shorter than
//! [`MIN_STEP_FRACTION`] × `step_s` (but for the step that lands on a jump or
//! the end), and with [`Cause::StepBudget`] after [`STEP_BUDGET_PER_STEP`] ×
//! `duration_s / step_s` steps, accepted and rejected (at least
//! [`MIN_STEP_BUDGET`]): a loop too stiff for an explicit method ends in
//! seconds with a message, not in hours.

use super::{Cause, ChannelSample, Divergence, Loop, RunStats, Sink, MAX_STATE};
use crate::model::controller::{ChannelLaw, RecordedTerms, SliceLaw as Law, LAW_STATE_LEN};
use crate::model::plant::{is_exact, Layout, PlantKind, PlantVisitor};
use crate::model::signal::Signal;
use crate::scenario::Scenario;
use crate::solve::{Adaptive, FixedStep, Integration, Rhs, StepError, Stepper, Tolerances};
use esosmc_core::{Reference, SlidingModeConfig};

/// A signal with its constant case resolved once.
#[derive(Clone, Copy)]
enum Source<'a> {
    Constant([f64; 3]),
    General(&'a Signal),
}

impl<'a> Source<'a> {
    fn new(s: &'a Signal) -> Self {
        match s {
            Signal::Constant { value } => Source::Constant([*value, 0.0, 0.0]),
            _ => Source::General(s),
        }
    }

    /// `(v, v', v'')` at `t`, as [`Signal::eval`].
    #[inline(always)]
    fn eval(&self, t: f64) -> [f64; 3] {
        match self {
            Source::Constant(v) => *v,
            Source::General(s) => eval_general(s, t),
        }
    }

    /// `v` at `t` alone, as [`Signal::value`].
    #[inline(always)]
    fn value(&self, t: f64) -> f64 {
        match self {
            Source::Constant(v) => v[0],
            Source::General(s) => value_general(s, t),
        }
    }
}

/// The laws as sliding-mode configurations, when every channel has one.
fn sliding_modes<const C: usize>(laws: &[ChannelLaw]) -> Option<[SlidingModeConfig<f64>; C]> {
    let ChannelLaw::SlidingMode(first) = laws[0] else {
        return None;
    };
    let mut out = [first; C];
    for (o, law) in out.iter_mut().zip(laws) {
        match law {
            ChannelLaw::SlidingMode(c) => *o = *c,
            _ => return None,
        }
    }
    Some(out)
}

#[inline(never)]
fn eval_general(s: &Signal, t: f64) -> [f64; 3] {
    s.eval(t)
}

#[inline(never)]
fn value_general(s: &Signal, t: f64) -> f64 {
    s.value(t)
}

/// Most output samples handed to a tracking-only sink in one call.
const TRACKING_BATCH: usize = 64;

/// Sample times and per-channel errors of one batch (kept for the whole run,
/// not zeroed per step).
type TrackingBatch<const C: usize> = ([f64; TRACKING_BATCH], [[f64; TRACKING_BATCH]; C]);

/// What one evaluation of the loop produced, per channel.
struct Evaluation<const C: usize> {
    terms: [RecordedTerms; C],
    u: [f64; C],
    acc: [f64; C],
}

/// The closed loop of one controller, for `C` channels and state length `N`.
struct Kernel<'a, P, L, const C: usize, const N: usize> {
    plant: P,
    laws: [L; C],
    references: [Source<'a>; C],
    disturbances: [Source<'a>; C],
    input_limit: Option<[f64; C]>,
    /// The divergence bound of each state.
    bounds: [f64; N],
    /// The plant's channels and internal states (`C` and none for a fixed
    /// kind's exact layout, [`is_exact`]).
    layout: Layout,
}

impl<'a, P: PlantKind, L: Law, const C: usize, const N: usize> Kernel<'a, P, L, C, N> {
    /// True for a fixed kind's exact layout: `n = C`, `k = 0`, known at
    /// compile time.
    const EXACT: bool = is_exact(C, N);

    fn new(scenario: &'a Scenario, plant: P, laws: [L; C], bounds: [f64; N]) -> Self {
        let layout = plant.layout();
        // Channels past the plant's (a runtime kind's padding) are never read.
        let source = |signals: &'a [Signal], ch: usize| match signals.get(ch) {
            Some(s) => Source::new(s),
            None => Source::Constant([0.0; 3]),
        };
        Kernel {
            plant,
            laws,
            references: std::array::from_fn(|ch| source(&scenario.references, ch)),
            disturbances: std::array::from_fn(|ch| source(&scenario.disturbances, ch)),
            input_limit: scenario
                .effects
                .input_limit
                .as_ref()
                .map(|l| std::array::from_fn(|ch| l.get(ch).copied().unwrap_or(f64::INFINITY))),
            bounds,
            layout,
        }
    }

    /// The tolerances for a method's RMS error norm over all `N` entries,
    /// `sqrt(Σ (e_i / sc_i)² / N)`: on a runtime kind's bucket the padding
    /// entries have no error, so both tolerances scale by `sqrt(len / N)`
    /// (`len` = [`Layout::loop_len`]) to give the norm over the loop's own
    /// states, as on an exact layout.
    fn padded(&self, tol: Tolerances) -> Tolerances {
        if Self::EXACT {
            return tol;
        }
        let f = (self.layout.loop_len() as f64 / N as f64).sqrt();
        Tolerances {
            rtol: tol.rtol * f,
            atol: tol.atol * f,
        }
    }

    /// The plant's channels `n`.
    #[inline(always)]
    fn n(&self) -> usize {
        if Self::EXACT {
            C
        } else {
            self.layout.channels
        }
    }

    /// Length of the plant's state `2 n + k`: where the laws' states start.
    #[inline(always)]
    fn plant_len(&self) -> usize {
        if Self::EXACT {
            2 * C
        } else {
            self.layout.state_len()
        }
    }

    /// The terms from the combined state at `t`, and its derivative into `dx`.
    #[inline(always)]
    fn evaluate(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) -> Evaluation<C> {
        let mut terms = [RecordedTerms::default(); C];
        let mut u = [0.0; C];
        let mut d = [0.0; C];
        let (n, plant_len) = (self.n(), self.plant_len());
        for ch in 0..n {
            let [r, dr, ddr] = self.references[ch].eval(t);
            let s = plant_len + LAW_STATE_LEN * ch;
            let limit = |u: f64| match &self.input_limit {
                Some(l) => u.clamp(-l[ch], l[ch]),
                None => u,
            };
            let ev = self.laws[ch].evaluate(
                &x[s..s + LAW_STATE_LEN],
                x[ch],
                &Reference { r, dr, ddr },
                limit,
                &mut dx[s..s + LAW_STATE_LEN],
            );
            (terms[ch], u[ch]) = (ev.terms, ev.u);
            d[ch] = self.disturbances[ch].value(t);
        }
        dx[..n].copy_from_slice(&x[n..2 * n]);
        self.plant
            .derivative(t, &x[..plant_len], &u[..n], &d[..n], &mut dx[n..plant_len]);
        let mut acc = [0.0; C];
        acc[..n].copy_from_slice(&dx[n..2 * n]);
        Evaluation { terms, u, acc }
    }

    /// Whether the loop's derivative depends on time: a reference or a
    /// disturbance that is not constant.
    fn time_dependent(&self) -> bool {
        self.references
            .iter()
            .chain(&self.disturbances)
            .any(|s| !matches!(s, Source::Constant(_)))
    }

    /// The output sample at `(t, x)`.
    #[inline]
    fn sample(&self, t: f64, x: &[f64; N]) -> [ChannelSample; C] {
        let mut scratch = [0.0; N];
        let ev = self.evaluate(t, x, &mut scratch);
        let n = self.n();
        std::array::from_fn(|ch| {
            if ch >= n {
                return ChannelSample::NAN;
            }
            let r = self.references[ch].eval(t)[0];
            ChannelSample {
                r,
                y: x[ch],
                velocity: x[n + ch],
                e: x[ch] - r,
                terms: ev.terms[ch],
                u: ev.u[ch],
                x3: ev.acc[ch] - self.laws[ch].b0() * ev.u[ch],
            }
        })
    }

    /// The output sample for a sink that reads only the tracking error
    /// ([`Sink::TRACKING_ONLY`]), from the plant's states `[q, q̇]` alone: no
    /// law or plant evaluation; `terms`, `u` and `x3` are NaN.
    #[inline]
    fn tracking_sample(&self, t: f64, plant_state: &[f64]) -> [ChannelSample; C] {
        let n = self.n();
        std::array::from_fn(|ch| {
            if ch >= n {
                return ChannelSample::NAN;
            }
            let r = self.references[ch].value(t);
            ChannelSample {
                r,
                y: plant_state[ch],
                velocity: plant_state[n + ch],
                e: plant_state[ch] - r,
                ..ChannelSample::NAN
            }
        })
    }

    /// Hands the output samples `t_next, t_next + ..., ≤ solver.t()` inside the
    /// solver's last step to a [`Sink::TRACKING_ONLY`] sink, in batches: the
    /// errors `q_ch - r_ch` from the dense output of the positions alone, the
    /// same values as [`Self::tracking_sample`] on [`Adaptive::dense`]. Returns
    /// the index of the first sample after the step.
    #[inline]
    fn track_step<S: Sink, A: Adaptive<N>>(
        &self,
        solver: &A,
        mut next: usize,
        samples: usize,
        time: impl Fn(usize) -> f64,
        (ts, es): &mut TrackingBatch<C>,
        sink: &mut S,
    ) -> usize {
        let end = solver.t();
        let mut t_next = time(next);
        while next < samples && t_next <= end {
            let mut m = 0;
            while m < TRACKING_BATCH && next < samples && t_next <= end {
                ts[m] = t_next;
                m += 1;
                next += 1;
                t_next = time(next);
            }
            for (ch, e) in es.iter_mut().enumerate().take(self.n()) {
                let e = &mut e[..m];
                solver.dense_batch(&ts[..m], ch, e);
                match self.references[ch] {
                    Source::Constant([r, ..]) => e.iter_mut().for_each(|e| *e -= r),
                    Source::General(s) => {
                        for (e, &t) in e.iter_mut().zip(&ts[..m]) {
                            *e -= value_general(s, t);
                        }
                    }
                }
            }
            let series: [&[f64]; C] = std::array::from_fn(|ch| &es[ch][..m]);
            sink.tracking_errors(&ts[..m], &series[..self.n()]);
        }
        next
    }

    /// The sample `sink` needs at `(t, x)`.
    #[inline]
    fn sample_for<S: Sink>(&self, t: f64, x: &[f64; N]) -> [ChannelSample; C] {
        if S::TRACKING_ONLY {
            self.tracking_sample(t, x)
        } else {
            self.sample(t, x)
        }
    }

    /// The divergence check: every state finite and within its bound.
    #[inline(always)]
    fn check(&self, lp: &Loop, t: f64, x: &[f64; N], name: &str) -> Result<(), Divergence> {
        // `!(|v| <= bound)` also catches NaN; one branch for the whole state.
        if x.iter()
            .zip(&self.bounds)
            .fold(true, |ok, (v, b)| ok & (v.abs() <= *b))
        {
            Ok(())
        } else {
            Self::divergence(lp, t, x, name)
        }
    }

    /// Names the offending state (off the hot path).
    #[cold]
    #[inline(never)]
    fn divergence(lp: &Loop, t: f64, x: &[f64; N], name: &str) -> Result<(), Divergence> {
        let mut full = [0.0; MAX_STATE];
        full[..N].copy_from_slice(x);
        lp.check(t, &full, name)
    }
}

/// The loop's derivative for the integrators, with every stage time capped at
/// `cap` (the left of a jump; infinity for none). Inlined into every stage.
struct Derivative<'k, K> {
    kernel: &'k K,
    cap: f64,
}

impl<P: PlantKind, L: Law, const C: usize, const N: usize> Rhs<N>
    for Derivative<'_, Kernel<'_, P, L, C, N>>
{
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self.kernel.evaluate(t.min(self.cap), x, dx);
    }
}

/// The largest `f64` below `t > 0`: where a signal is evaluated from the left
/// of a jump at `t`.
fn left_of(t: f64) -> f64 {
    f64::from_bits(t.to_bits() - 1)
}

/// The jumps of the scenario's signals strictly inside `(0, t_end)`, sorted.
fn jumps(scenario: &Scenario, t_end: f64) -> Vec<f64> {
    let mut out: Vec<f64> = scenario
        .references
        .iter()
        .chain(&scenario.disturbances)
        .flat_map(Signal::discontinuities)
        .filter(|&t| t > 0.0 && t < t_end)
        .collect();
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// Runs the continuous-mode loop of `laws` on `scenario`.
pub(super) fn run<S: Sink>(
    scenario: &Scenario,
    laws: &[ChannelLaw],
    lp: &Loop,
    name: &str,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    scenario.plant.with(RunWith {
        scenario,
        laws,
        lp,
        name,
        sink,
    })
}

/// [`run_with`] for the scenario's plant kind.
struct RunWith<'a, S> {
    scenario: &'a Scenario,
    laws: &'a [ChannelLaw],
    lp: &'a Loop<'a>,
    name: &'a str,
    sink: &'a mut S,
}

impl<S: Sink> PlantVisitor for RunWith<'_, S> {
    type Output = Result<RunStats, Divergence>;
    fn visit<const C: usize, const N: usize, P: PlantKind>(self, p: &P) -> Self::Output {
        run_with::<S, P, C, N>(
            self.scenario,
            p.clone(),
            self.laws,
            self.lp,
            self.name,
            self.sink,
        )
    }
}

fn run_with<S: Sink, P: PlantKind, const C: usize, const N: usize>(
    scenario: &Scenario,
    plant: P,
    laws: &[ChannelLaw],
    lp: &Loop,
    name: &str,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    let layout = plant.layout();
    let n = layout.channels;
    let mut x = [0.0; N];
    x[..n].copy_from_slice(&scenario.initial_position);
    x[n..2 * n].copy_from_slice(&scenario.initial_velocity);
    plant.initial_internal(&mut x[2 * n..layout.state_len()]);
    let y0: [f64; N] = x;
    lp.start_laws(0.0, &y0[..n], &mut x);
    let bounds: [f64; N] = std::array::from_fn(|i| lp.bounds[i]);
    match sliding_modes::<C>(laws) {
        Some(sm) => {
            let k = Kernel::<_, _, C, N>::new(scenario, plant, sm, bounds);
            integrate(&k, scenario, lp, name, x, sink)
        }
        None => {
            // A runtime kind's padding channels repeat the last law (never run).
            let any: [ChannelLaw; C] =
                std::array::from_fn(|ch| laws[ch.min(laws.len().saturating_sub(1))]);
            let k = Kernel::<_, _, C, N>::new(scenario, plant, any, bounds);
            integrate(&k, scenario, lp, name, x, sink)
        }
    }
}

fn integrate<S: Sink, P: PlantKind, L: Law, const C: usize, const N: usize>(
    k: &Kernel<P, L, C, N>,
    scenario: &Scenario,
    lp: &Loop,
    name: &str,
    x: [f64; N],
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    scenario.integrator.integrate(Run {
        kernel: k,
        scenario,
        lp,
        name,
        x,
        sink,
    })
}

/// A run of the loop from `x`, waiting for its method ([`Integration`]).
struct Run<'a, 'k, S, P, L, const C: usize, const N: usize> {
    kernel: &'a Kernel<'k, P, L, C, N>,
    scenario: &'a Scenario,
    lp: &'a Loop<'a>,
    name: &'a str,
    x: [f64; N],
    sink: &'a mut S,
}

impl<S: Sink, P: PlantKind, L: Law, const C: usize, const N: usize> Integration<N>
    for Run<'_, '_, S, P, L, C, N>
{
    type Output = Result<RunStats, Divergence>;

    fn fixed<M: FixedStep>(self) -> Self::Output {
        fixed::<M, S, P, L, C, N>(
            self.kernel,
            self.scenario,
            self.lp,
            self.name,
            self.x,
            self.sink,
        )
    }

    fn adaptive<A: Adaptive<N>>(self, tol: Tolerances) -> Self::Output {
        let k = self.kernel;
        let mut f = Derivative {
            kernel: k,
            cap: f64::INFINITY,
        };
        let mut stepper = Stepper::new(0.0, self.x, k.padded(tol), self.scenario.step);
        stepper.min_step = min_step(self.scenario);
        let solver = A::start(&mut f, stepper, k.time_dependent());
        adaptive(k, self.scenario, self.lp, self.name, solver, self.sink)
    }
}

/// A fixed-step method `M` (RK4): step `n` starts at `n · dt` (computed, not
/// accumulated).
fn fixed<M: FixedStep, S: Sink, P: PlantKind, L: Law, const C: usize, const N: usize>(
    k: &Kernel<P, L, C, N>,
    scenario: &Scenario,
    lp: &Loop,
    name: &str,
    mut x: [f64; N],
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    let dt = scenario.step;
    let per_output = scenario.steps_per_output();
    let samples = scenario.output_samples();
    let jumps = jumps(scenario, scenario.duration);
    // `jumps[cursor..]` are the jumps after the current step's start.
    let mut cursor = 0usize;
    let mut next_jump = jumps.first().copied().unwrap_or(f64::INFINITY);
    let mut stats = RunStats::default();
    let mut f = Derivative {
        kernel: k,
        cap: f64::INFINITY,
    };
    sink.sample(0.0, &k.sample_for::<S>(0.0, &x)[..k.n()]);
    let mut n = 0usize;
    for _ in 1..samples {
        for _ in 0..per_output {
            let t0 = n as f64 * dt;
            let t1 = (n + 1) as f64 * dt;
            if next_jump <= t1 {
                next_jump = fixed_across_jumps::<M, _, _, C, N>(
                    k,
                    &jumps,
                    &mut cursor,
                    t0,
                    t1,
                    &mut x,
                    &mut stats,
                );
            } else {
                M::step(&mut f, t0, dt, &mut x);
            }
            n += 1;
            k.check(lp, t1, &x, name)?;
        }
        let t = n as f64 * dt;
        sink.sample(t, &k.sample_for::<S>(t, &x)[..k.n()]);
    }
    stats.steps += n as u64;
    stats.evaluations += M::EVALUATIONS * n as u64;
    stats.samples = samples as u64;
    Ok(stats)
}

/// The fixed step `[t0, t1]` that contains the jumps `t0 < t_j ≤ t1`: split at
/// each jump, the part before it evaluated from the left. `jumps[*cursor..]`
/// are the jumps after `t0` (sorted); the cursor is moved past those the step
/// takes, so that a run visits each jump once. Returns the next jump after
/// `t1`. Off the hot path.
#[cold]
#[inline(never)]
fn fixed_across_jumps<M: FixedStep, P: PlantKind, L: Law, const C: usize, const N: usize>(
    k: &Kernel<P, L, C, N>,
    jumps: &[f64],
    cursor: &mut usize,
    t0: f64,
    t1: f64,
    x: &mut [f64; N],
    stats: &mut RunStats,
) -> f64 {
    let mut a = t0;
    let mut parts = 0u64;
    let start = *cursor;
    while jumps.get(*cursor).is_some_and(|&tj| tj <= t1) {
        *cursor += 1;
    }
    for &tj in jumps[start..*cursor].iter().filter(|&&tj| tj > t0) {
        let mut f = Derivative {
            kernel: k,
            cap: left_of(tj),
        };
        M::step(&mut f, a, tj - a, x);
        a = tj;
        parts += 1;
    }
    if a < t1 {
        let mut f = Derivative {
            kernel: k,
            cap: f64::INFINITY,
        };
        M::step(&mut f, a, t1 - a, x);
        parts += 1;
    }
    // The caller counts the step once; count its extra parts here.
    stats.steps += parts - 1;
    stats.evaluations += M::EVALUATIONS * (parts - 1);
    jumps.get(*cursor).copied().unwrap_or(f64::INFINITY)
}

/// An adaptive integration (Dormand–Prince 5(4), DOP853, RODAS4 or auto, started from the
/// first trial step `step_s`), in segments between the jumps; samples by dense
/// output.
fn adaptive<S: Sink, P: PlantKind, L: Law, A: Adaptive<N>, const C: usize, const N: usize>(
    k: &Kernel<P, L, C, N>,
    scenario: &Scenario,
    lp: &Loop,
    name: &str,
    mut solver: A,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    // The sample times of the RK4 grid, `t_k = (k · steps_per_output) · dt`.
    let (dt, per_output) = (scenario.step, scenario.steps_per_output());
    // (Through i64: one conversion instruction, the same value below 2^53.)
    let time = |k: usize| (k * per_output) as i64 as f64 * dt;
    let samples = scenario.output_samples();
    let t_end = time(samples - 1);
    let jumps = jumps(scenario, t_end);
    let mut f = Derivative {
        kernel: k,
        cap: f64::INFINITY,
    };
    sink.sample(0.0, &k.sample_for::<S>(0.0, solver.x())[..k.n()]);
    let mut next = 1usize;
    let mut t_next = time(1);
    let mut batch: TrackingBatch<C> = ([0.0; TRACKING_BATCH], [[0.0; TRACKING_BATCH]; C]);
    let budget = step_budget(scenario);
    for (i, &b) in jumps.iter().chain(std::iter::once(&t_end)).enumerate() {
        let is_jump = i < jumps.len();
        let mut fl = Derivative {
            kernel: k,
            cap: if is_jump { left_of(b) } else { f64::INFINITY },
        };
        while solver.t() < b {
            if let Err(e) = solver.step(&mut fl, b) {
                return Err(step_failure(k, lp, &solver, e, name));
            }
            k.check(lp, solver.t(), solver.x(), name)?;
            let work = solver.stats();
            if work.accepted + work.rejected >= budget {
                return Err(over_budget::<N, A>(lp, &solver, budget, name));
            }
            // (A sample at the step's end needs no interpolant.)
            if next < samples && t_next < solver.t() {
                solver.prepare_dense(&mut fl);
            }
            if S::TRACKING_ONLY {
                next = k.track_step(&solver, next, samples, time, &mut batch, sink);
                t_next = time(next);
            }
            while next < samples && t_next <= solver.t() {
                sink.sample(t_next, &k.sample(t_next, &solver.dense(t_next))[..k.n()]);
                next += 1;
                t_next = time(next);
            }
        }
        if is_jump {
            solver.restart(&mut f);
        }
    }
    let s = solver.stats();
    Ok(RunStats {
        steps: s.accepted,
        rejected: s.rejected,
        evaluations: s.evaluations,
        samples: next as u64,
    })
}

/// The shortest step an adaptive integrator may take, as a fraction of
/// `simulation.step_s` (except the step that lands on a jump or the end,
/// which is as long as what is left).
pub const MIN_STEP_FRACTION: f64 = 1e-9;

/// The budget of an adaptive integration, in steps (accepted and rejected)
/// per step of the scenario's RK4 grid (`duration_s / step_s`)...
pub const STEP_BUDGET_PER_STEP: u64 = 100;
/// ... and at least this many.
pub const MIN_STEP_BUDGET: u64 = 1_000_000;

/// The shortest step of an adaptive integration of `scenario` (s).
pub(crate) fn min_step(scenario: &Scenario) -> f64 {
    MIN_STEP_FRACTION * scenario.step
}

/// The most steps (accepted and rejected) of an adaptive integration of
/// `scenario`.
pub(crate) fn step_budget(scenario: &Scenario) -> u64 {
    (scenario.steps() as u64)
        .saturating_mul(STEP_BUDGET_PER_STEP)
        .max(MIN_STEP_BUDGET)
}

/// The failure of an adaptive integration that used up its budget.
#[cold]
#[inline(never)]
fn over_budget<const N: usize, A: Adaptive<N>>(
    lp: &Loop,
    solver: &A,
    budget: u64,
    name: &str,
) -> Divergence {
    let work = solver.stats();
    budget_used(
        lp,
        A::NAME,
        solver.t(),
        work.accepted + work.rejected,
        budget,
        name,
    )
}

/// The failure of adaptive method `method` at `t` after `steps` steps
/// (accepted and rejected), its `budget` used up.
#[cold]
pub(crate) fn budget_used(
    lp: &Loop,
    method: &str,
    t: f64,
    steps: u64,
    budget: u64,
    name: &str,
) -> Divergence {
    Divergence {
        cause: Cause::StepBudget,
        time: t,
        controller: name.to_string(),
        channel: String::new(),
        state: format!("{method} steps"),
        value: steps as f64,
        bound: budget as f64,
        basis: format!(
            "{STEP_BUDGET_PER_STEP} × duration_s / step_s = {STEP_BUDGET_PER_STEP} × {}, \
             at least {MIN_STEP_BUDGET}",
            lp.scenario.steps()
        )
        .into(),
    }
}

/// The divergence for a failed adaptive step.
#[cold]
fn step_failure<P: PlantKind, L: Law, A: Adaptive<N>, const C: usize, const N: usize>(
    k: &Kernel<P, L, C, N>,
    lp: &Loop,
    solver: &A,
    e: StepError<N>,
    name: &str,
) -> Divergence {
    let (t, x) = match e {
        StepError::NonFinite { t, x } => (t, x),
        StepError::StepSizeUnderflow { t, .. } => (t, *solver.x()),
    };
    if let Err(d) = k.check(lp, t, &x, name) {
        return d;
    }
    let underflow = match e {
        StepError::StepSizeUnderflow { h, min, .. } => Some((h, min)),
        StepError::NonFinite { .. } => None,
    };
    failed_step(lp, A::NAME, t, underflow, name)
}

/// The divergence for a step of adaptive method `method` that failed at `t`
/// with every state within its bounds: a step `h` below its minimum `min`
/// (`underflow`), else a finite state with a non-finite derivative.
#[cold]
pub(crate) fn failed_step(
    lp: &Loop,
    method: &str,
    t: f64,
    underflow: Option<(f64, f64)>,
    name: &str,
) -> Divergence {
    match underflow {
        // A step too small for the integrator's minimum or for the time
        // resolution.
        Some((h, min)) => Divergence {
            cause: Cause::StepTooSmall,
            time: t,
            controller: name.to_string(),
            channel: String::new(),
            state: format!("{method} step size"),
            value: h,
            bound: min,
            basis: if min == min_step(lp.scenario) {
                format!("{MIN_STEP_FRACTION:e} × step_s")
            } else {
                "the resolution of time at t".to_string()
            }
            .into(),
        },
        // A finite state with a non-finite derivative.
        None => Divergence {
            cause: Cause::NonFinite,
            time: t,
            controller: name.to_string(),
            channel: String::new(),
            state: "the derivative".to_string(),
            value: f64::NAN,
            bound: f64::NAN,
            basis: Box::default(),
        },
    }
}
