//! Where this run and the paper disagree: the list of [`differences`] and
//! the report's section that explains each from the same run's evidence
//! (the linear replay, case 1's surfaces, the error split, the fits).

use super::*;

/// Where this run's results differ from the paper's, from the same numbers as
/// the report's tables: for each of Tables 2-4, the ratio PIDSMC/SMC when its
/// verdict (smaller, similar, larger) or its value (by more than
/// [`DIFFERENCE`]) differs from the paper's, else the errors when they differ
/// by more than [`DIFFERENCE`]; case 4 and the arm against the paper's words
/// ("similar"; "much smaller", taken as a ratio below 1 − [`DIFFERENCE`]).
pub fn differences(runs: &[ScenarioRun]) -> Vec<Difference> {
    PAPER_TABLES
        .iter()
        .filter_map(|&(name, table, ps, pp)| table_difference(runs, name, table, (ps, pp)))
        .chain(case4_difference(runs))
        .chain(arm_difference(runs))
        .collect()
}

/// The difference of one of Tables 2-4 (`ps`, `pp`: the paper's SMC and
/// PIDSMC errors), if any: the ratio first, else the errors.
fn table_difference(
    runs: &[ScenarioRun],
    name: &str,
    table: &str,
    (ps, pp): (f64, f64),
) -> Option<Difference> {
    let r = runs.iter().find(|r| r.scenario.name == name)?;
    let (smc, pid) = pair(r);
    let (ours, paper) = (mean(pid, 0) / mean(smc, 0), pp / ps);
    let errors = format!(
        "SMC {}° and PIDSMC {}° against the paper's {}° and {}°",
        f6(mean(smc, 0)),
        f6(mean(pid, 0)),
        f6(ps),
        f6(pp)
    );
    let what = format!("{name} ({table})");
    let far = |ours: f64, paper: f64| (ours / paper - 1.0).abs() > DIFFERENCE;
    if verdict(ours) != verdict(paper) || far(ours, paper) {
        let how = if verdict(ours) == verdict(paper) {
            format!(
                "the PIDSMC's error is {} in both, by {} here",
                verdict(ours),
                if (ours - 1.0).abs() < (paper - 1.0).abs() {
                    "less"
                } else {
                    "more"
                }
            )
        } else {
            format!(
                "the PIDSMC's error is {} here, {} in the paper",
                verdict(ours),
                verdict(paper)
            )
        };
        Some(Difference {
            short: format!("{what} PIDSMC/SMC {}, paper {}", f3(ours), f3(paper)),
            long: format!(
                "**{what}**: PIDSMC/SMC = {} against the paper's {}: {how}; {errors}.",
                f3(ours),
                f3(paper)
            ),
        })
    } else if far(mean(smc, 0), ps) || far(mean(pid, 0), pp) {
        Some(Difference {
            short: format!(
                "{what} errors {}× and {}× the paper's",
                f3(mean(smc, 0) / ps),
                f3(mean(pid, 0) / pp)
            ),
            long: format!(
                "**{what}**: the ratio PIDSMC/SMC agrees ({} against {}), the errors do \
                 not: {errors}.",
                f3(ours),
                f3(paper)
            ),
        })
    } else {
        None
    }
}

/// Case 4 against the paper's "similar".
fn case4_difference(runs: &[ScenarioRun]) -> Option<Difference> {
    let r = runs.iter().find(|r| r.scenario.name == "case4")?;
    let (smc, pid) = pair(r);
    let ours = mean(pid, 0) / mean(smc, 0);
    (verdict(ours) != "similar").then(|| Difference {
        short: format!("case4 PIDSMC/SMC {}, paper \"similar\"", f3(ours)),
        long: format!(
            "**case4**: PIDSMC/SMC = {}, the PIDSMC's error {}; the paper calls the \
                 two similar.",
            f3(ours),
            verdict(ours)
        ),
    })
}

/// The arm against the paper's "much smaller" (by more than [`DIFFERENCE`]).
fn arm_difference(runs: &[ScenarioRun]) -> Option<Difference> {
    let arm = runs.iter().find(|r| r.scenario.name == "manipulator")?;
    let (smc, pid) = pair(arm);
    let joints: Vec<(String, f64)> = (0..smc.metrics.len())
        .map(|ch| {
            (
                smc.metrics[ch].channel.clone(),
                mean(pid, ch) / mean(smc, ch),
            )
        })
        // "Much smaller": by more than DIFFERENCE.
        .filter(|(_, ratio)| *ratio > 1.0 - DIFFERENCE)
        .collect();
    (!joints.is_empty()).then(|| {
        let names: Vec<&str> = joints.iter().map(|(n, _)| n.as_str()).collect();
        let ratios: Vec<String> = joints.iter().map(|(_, r)| f3(*r)).collect();
        Difference {
            short: format!(
                "manipulator {} PIDSMC/SMC {}, paper \"much smaller\"",
                names.join(", "),
                ratios.join(", ")
            ),
            long: format!(
                "**manipulator** ({}): PIDSMC/SMC = {}; the paper says the PIDSMC's error \
                 is much smaller.",
                names.join(", "),
                ratios.join(", ")
            ),
        }
    })
}

/// A replay of one channel of a run: (run, channel, SMC, PIDSMC).
pub(super) type ReplayRow<'a> = (&'a ScenarioRun, usize, Replay, Replay);

/// What the report's discussion draws on: the runs, the replays, case 1's
/// step evidence and Table 1's loop parameters (SMC, PIDSMC).
#[derive(Clone, Copy)]
pub(super) struct Evidence<'a> {
    pub(super) runs: &'a [ScenarioRun],
    pub(super) replays: &'a [ReplayRow<'a>],
    pub(super) case1: &'a Case1,
    pub(super) smc_p: &'a LoopParams,
    pub(super) pid_p: &'a LoopParams,
}

/// The PID surface's c2 and the roots (slow, fast) of
/// z'' + c1 z' + c2 z = 0.
fn pid_roots(p: &LoopParams) -> (f64, f64, f64) {
    let c2v = p.c2.unwrap_or(0.0);
    let disc = (p.c1 * p.c1 - 4.0 * c2v).max(0.0).sqrt();
    (c2v, -(p.c1 - disc) / 2.0, -(p.c1 + disc) / 2.0)
}

/// The section on the differences from the paper: the list, then the
/// evidence run by run.
pub(super) fn disagreements(d: &mut Document, e: &Evidence) {
    differences_list(d, e.runs);
    linear_replay(d, e.replays);
    case1_dynamics(d, e);
    case1_ideal_surfaces(d, e);
    cases_2_and_3(d, e);
    case2_magnitudes(d, e.runs);
    case4(d, e);
    manipulator_differences(d, e);
}

/// The heading and the list of [`differences`].
fn differences_list(d: &mut Document, runs: &[ScenarioRun]) {
    d.heading(1, DIFFERENCES_HEADING);
    let found = differences(runs);
    if found.is_empty() {
        d.para(format!(
            "Every ratio and error of Tables 2-4 is within {} % of the paper's, and case 4 and \
             the arm agree with its words.",
            f0(100.0 * DIFFERENCE)
        ));
    } else {
        d.para(format!(
            "In short (a ratio PIDSMC/SMC differs when its verdict does, or when it is more than \
             {} % from the paper's; an error, when it is more than {} % from the paper's; a \
             ratio within ±{} % counts as similar):",
            f0(100.0 * DIFFERENCE),
            f0(100.0 * DIFFERENCE),
            f0(100.0 * SIMILAR)
        ));
        d.bullets(found.into_iter().map(|x| x.long).collect());
    }
}

/// The replay of the recorded x₃ through the exact linearisation, the
/// evidence for everything after case 1.
fn linear_replay(d: &mut Document, replays: &[ReplayRow]) {
    d.heading(2, "The loop follows its exact linearisation");
    d.para(
        "With b = b0 the plant is x₂' = b0 u + x₃ by the definition of x₃, and in error \
         coordinates the linearised loop does not depend on the reference (the law's ṙ and \
         r̈ terms cancel it). So the recorded x₃(t) through the exact linearisation, started \
         from the recorded initial error state, must give back the simulated e(t) wherever \
         both saturations stay linear. The paper's eq 60/61 can be driven the same way when \
         the run starts at rest in error coordinates (it has no state to hold an initial \
         error).",
    );
    let mut rows = Vec::new();
    for (r, ch, a, b) in replays {
        let (smc, pid) = pair(r);
        for (res, rep) in [(smc, a), (pid, b)] {
            rows.push(vec![
                format!("{} {}", r.scenario.name, res.metrics[*ch].channel),
                res.name.clone(),
                f6(Replay::mean_abs_deg(&rep.simulated)),
                f6(Replay::mean_abs_deg(&rep.exact)),
                pct(rep.relative_exact_mismatch()),
                rep.paper
                    .as_ref()
                    .map_or("— (not at rest)".into(), |p| f6(Replay::mean_abs_deg(p))),
                f1(100.0 * rep.linear_fraction),
            ]);
        }
    }
    d.table(
        &[
            "run",
            "controller",
            "simulated mean |e| (°)",
            "exact linearisation (°)",
            "RMS mismatch (%)",
            "eqs 60/61 driven by x₃ (°)",
            "samples in the linear region (%)",
        ],
        rows,
    );
    EXTRA_LINEAR_REPLAY.show(d);
}

/// Case 1 in the simulation: the reaching phase, then the motion on each surface.
fn case1_dynamics(d: &mut Document, e: &Evidence) {
    let (runs, c1e, pid_p) = (e.runs, e.case1, e.pid_p);
    let (s, p) = (&c1e.smc, &c1e.pid);
    let (smc1, pid1) = pair(run(runs, "case1"));
    let (c2v, root_slow, root_fast) = pid_roots(pid_p);
    let opt = |v: Option<f64>| v.map_or("—".into(), f3);
    d.heading(2, "Case 1: the PIDSMC's error is larger, not smaller");
    d.para(format!(
        "The paper reports PIDSMC/SMC = {} and says the integral term speeds up convergence. \
         Here the ratio is {}. The reference steps by {} rad at t = 0, so ŝ starts at \
         c1·ê = {} and the reaching law saturates until t = {} s (SMC) and t = {} s (PIDSMC), \
         a short phase that contributes {}° and {}° of the mean |e|. After it the error \
         follows the surface. On the PD surface ė = −c1 e: the SMC does not overshoot \
         ({}°) and is within 2 % of the step from t = {} s on. On the PID surface ê = z' and \
         z'' + c1 z' + c2 z = 0, roots {} and {} 1/s: the integral state grows while the \
         error is negative (z = {} rad·s when e first reaches 0 at t = {} s; {} rad·s of it \
         during the reaching phase), and at e = 0 the surface still asks for ė = −c2 z = {} \
         rad/s (simulated: {} rad/s). The error overshoots by {}° at t = {} s and returns \
         with the slow root (time constant {} s); it is within 2 % of the step from t = {} s \
         on. Of the mean |e|, {}° (SMC) and {}° (PIDSMC) accrue after the reaching phase: \
         the difference is the overshoot and its slow tail (Figure 7, and the reaching-phase \
         figure).",
        f3(PAPER_TABLES[0].3 / PAPER_TABLES[0].2),
        f3(mean(pid1, 0) / mean(smc1, 0)),
        fmt_num(c1e.step),
        fmt_num(-pid_p.c1 * c1e.step),
        opt(s.reach_time),
        opt(p.reach_time),
        f4(s.mean_before_reach_deg),
        f4(p.mean_before_reach_deg),
        f3(s.overshoot_deg),
        f3(s.settling_2pct),
        f3(root_slow),
        f3(root_fast),
        f3(p.z_at_zero),
        opt(p.first_zero),
        f3(p.z_at_reach),
        f3(-c2v * p.z_at_zero),
        f3(p.slope_at_zero),
        f3(p.overshoot_deg),
        f3(p.overshoot_time),
        f3(-1.0 / root_slow),
        f3(p.settling_2pct),
        f4(s.mean_after_reach_deg),
        f4(p.mean_after_reach_deg),
    ));
}

/// Case 1 on the ideal surfaces, against the paper's value.
fn case1_ideal_surfaces(d: &mut Document, e: &Evidence) {
    let (runs, replays, c1e, pid_p) = (e.runs, e.replays, e.case1, e.pid_p);
    let (s, smc1) = (&c1e.smc, pair(run(runs, "case1")).0);
    let (c2v, root_slow, _) = pid_roots(pid_p);
    let opt = |v: Option<f64>| v.map_or("—".into(), f3);
    d.para(format!(
        "The ideal surfaces alone, started on s = 0 from e(0) = −{} rad with true states and \
         sampled like the simulation, give mean |e| = {}° (PD) and {}° (PID) over {} s, a \
         ratio of {}, the PID surface crossing zero at t = {} s and overshooting by {}° at \
         t = {} s. The reversal of Table 2 is therefore a property of Table 1's surfaces \
         (c1 = {}, c2 = {}), not of the observer or of any value we chose: the PID surface's \
         slow root is {}× slower than the PD surface's −c1, so the PIDSMC cannot converge \
         faster with these gains. (The paper notes that a larger c2 creates overshoot.) The \
         linear replay gives the same ratio ({}), and misses about {} % of each error because \
         the first {} s saturate. The paper's SMC value ({}°) is {}× the ideal PD surface's \
         {}°, while this run's SMC ({}°) adds only the short reaching phase and the observer \
         lag: the paper's loop converged more slowly than its PD surface allows, for a reason \
         it does not report (initial observer or integral states, the shape of the step, the \
         Simulink solver). Nothing in case 1 was chosen by us except the initial state (at \
         rest, observer and integral states zero) and the integration.",
        fmt_num(c1e.step),
        f3(c1e.ideal_pd.mean_abs_deg),
        f3(c1e.ideal_pid.mean_abs_deg),
        fmt_num(run(runs, "case1").scenario.duration),
        f3(c1e.ideal_pid.mean_abs_deg / c1e.ideal_pd.mean_abs_deg),
        opt(c1e.ideal_pid.first_zero),
        f3(c1e.ideal_pid.overshoot_deg),
        f3(c1e.ideal_pid.overshoot_time),
        fmt_num(pid_p.c1),
        fmt_num(c2v),
        f1(pid_p.c1 / root_slow.abs()),
        replays
            .iter()
            .find(|(r, ..)| r.scenario.name == "case1")
            .map_or("—".into(), |(_, _, a, b)| {
                f3(Replay::mean_abs_deg(&b.exact) / Replay::mean_abs_deg(&a.exact))
            }),
        replays
            .iter()
            .find(|(r, ..)| r.scenario.name == "case1")
            .map_or("—".into(), |(_, _, a, _)| f0(
                100.0 * a.relative_exact_mismatch()
            )),
        opt(s.reach_time),
        f6(PAPER_TABLES[0].2),
        f3(PAPER_TABLES[0].2 / c1e.ideal_pd.mean_abs_deg),
        f3(c1e.ideal_pd.mean_abs_deg),
        f6(mean(smc1, 0)),
    ));
}

/// Cases 2 and 3: the error split at 0.9 rad/s, and each case's ratio.
fn cases_2_and_3(d: &mut Document, e: &Evidence) {
    let (runs, replays, smc_p, pid_p) = (e.runs, e.replays, e.smc_p, e.pid_p);
    d.heading(
        2,
        "Cases 2 and 3: a smaller PIDSMC advantage, and smaller errors",
    );
    let (es, obs, ests) = error_split(smc_p, 0.9);
    let (ep, _, estp) = error_split(pid_p, 0.9);
    let gs = gains(smc_p, 0.9);
    let gp = gains(pid_p, 0.9);
    let mut txt = format!(
        "At the disturbance frequency 0.9 rad/s the exact linearisation gives \
         |e/d|_PIDSMC / |e/d|_SMC = {}; the paper's eqs 60/61 give {} with the same \
         parameters. Split e = ê + x̃₁: |x̃₁/d| = {:.3e} for both controllers, while the part \
         the surface shapes is |ê/d| = {:.3e} (SMC) and {:.3e} (PIDSMC), against \
         |e/d| = {:.3e} and {:.3e}. The observer's error, which no sliding surface acts on, \
         sets the floor, so the PID surface's extra zero at p = 0 removes little of the error \
         (eq 60 attributes the zero to the whole e because it assumes the true s is known).",
        f3(ep.norm() / es.norm()),
        f3(gp.paper / gs.paper),
        obs.norm(),
        ests.norm(),
        estp.norm(),
        es.norm(),
        ep.norm(),
    );
    for name in ["case2", "case3"] {
        let (smc, pid) = pair(run(runs, name));
        let t = PAPER_TABLES
            .iter()
            .find(|t| t.0 == name)
            .expect("cases 2 and 3 are tabulated");
        let rep = replays
            .iter()
            .find(|(r, ..)| r.scenario.name == name)
            .expect("replayed");
        let paper_model = match (&rep.2.paper, &rep.3.paper) {
            (Some(a), Some(b)) => format!(
                "; eqs 60/61 driven by the same x₃ give {}",
                f3(Replay::mean_abs_deg(b) / Replay::mean_abs_deg(a))
            ),
            _ => String::new(),
        };
        let why = if name == "case2" {
            format!(
                "The small difference from the steady-state {} is the start-up transient, \
                 which the {} s window includes.",
                f3(ep.norm() / es.norm()),
                fmt_num(run(runs, name).scenario.duration)
            )
        } else {
            format!(
                "Here x₃ = f + d also carries the reference through {}, so the perturbation \
                 is spread over several frequencies rather than one 0.9 rad/s sine.",
                dynamics(&run(runs, name).scenario)
            )
        };
        txt += &format!(
            " In {name} the simulated ratio is {} (exact linearisation driven by the recorded \
             x₃: {}{paper_model}); the paper's is {}. {why}",
            f3(mean(pid, 0) / mean(smc, 0)),
            f3(Replay::mean_abs_deg(&rep.3.exact) / Replay::mean_abs_deg(&rep.2.exact)),
            f3(t.3 / t.2),
        );
    }
    d.para(txt);
}

/// Case 2's magnitudes: what the disturbance amplitude (ours) would have to be.
fn case2_magnitudes(d: &mut Document, runs: &[ScenarioRun]) {
    let c2 = run(runs, "case2");
    let (smc2, pid2) = pair(c2);
    let amp = match &c2.scenario.disturbances[0] {
        Signal::Sine { amplitude, .. } => Some(*amplitude),
        _ => None,
    };
    if let Some(a) = amp {
        let t = PAPER_TABLES[1];
        d.para(format!(
            "Magnitudes: the disturbance amplitude ({} rad/s² in case 2) is ours; the paper \
             does not give it. Inside the linear region e scales with x₃, so a different \
             amplitude multiplies both controllers' errors by the same factor and leaves the \
             ratio unchanged. Matching the paper's case-2 values would need an amplitude of \
             {} for the SMC but {} for the PIDSMC: no single amplitude explains both, so the \
             paper's simulation must differ from these equations in some other respect it \
             does not report. Case 3 adds a reference whose slope and sine amplitude are also ours; \
             through x₃ = f + d with {} the reference enters the perturbation \
             (RMS x₃ = {} rad/s² in case 3 against {} in case 2).",
            fmt_num(a),
            f3(a * t.2 / mean(smc2, 0)),
            f3(a * t.3 / mean(pid2, 0)),
            dynamics(&run(runs, "case3").scenario),
            f3(x3_rms(pair(run(runs, "case3")).0, 0).0),
            f3(x3_rms(smc2, 0).0),
        ));
    }
}

/// Case 4: the ratio, the fitted amplitudes and the saturations.
fn case4(d: &mut Document, e: &Evidence) {
    let (runs, replays, smc_p, pid_p) = (e.runs, e.replays, e.smc_p, e.pid_p);
    d.heading(2, "Case 4: agreement");
    let c4 = run(runs, "case4");
    let (smc4, pid4) = pair(c4);
    let rep4 = replays
        .iter()
        .find(|(r, ..)| r.scenario.name == "case4")
        .expect("replayed");
    let mut fits = Vec::new();
    if let Signal::Piecewise { breaks, pieces } = &c4.scenario.disturbances[0] {
        let t_end = c4.scenario.duration;
        let mut t0 = 0.0;
        for (i, piece) in pieces.iter().enumerate() {
            let t1 = breaks.get(i).copied().unwrap_or(t_end);
            if let Signal::Sine {
                amplitude, omega, ..
            } = piece
            {
                // Skip the first 40 % of each stretch (the switching transient).
                let from = t0 + 0.4 * (t1 - t0);
                let fit = |r: &ControllerResult| {
                    let rec = recording(r);
                    let e: Vec<f64> = rec.channels[0].iter().map(|s| s.e).collect();
                    sine_amplitude(&rec.times, &e, *omega, from, t1).to_degrees()
                };
                let predicted = |p: &LoopParams| (amplitude * gains(p, *omega).exact).to_degrees();
                fits.push(format!(
                    "at {} rad/s the error amplitude is {}° (SMC) and {}° (PIDSMC), against {}° \
                     and {}° predicted by the exact linearisation for d = {} sin({} t)",
                    fmt_num(*omega),
                    f3(fit(smc4)),
                    f3(fit(pid4)),
                    f3(predicted(smc_p)),
                    f3(predicted(pid_p)),
                    fmt_num(*amplitude),
                    fmt_num(*omega)
                ));
            }
            t0 = t1;
        }
    }
    d.para(format!(
        "The paper calls the two controllers similar at 9 and 24 rad/s (its MF and HF \
         regions). Here PIDSMC/SMC = {}; the exact linearisation gives ratios {} at 9 rad/s \
         and {} at 24 rad/s (eqs 60/61: {} and {}). Fitted over the second part of each \
         stretch, {}. The ESO passes x₃ through a³/(p + a)³ (A31): |x̂₃/x₃| = {} at 9 rad/s and \
         {} at 24 rad/s, so x̂₃ lags and misses most of the 24 rad/s disturbance, as the paper \
         says (Figure 21). With a disturbance of this size the loop leaves its linear \
         region: the reaching law is saturated in {} % of the samples and the observer in {} % \
         (SMC; PIDSMC {} % and {} %), which is why the linear predictions above are only \
         approximate (the error at 24 rad/s is larger than predicted, for both controllers \
         alike). The eq 44 margin is negative ({} and {}): the velocity-estimation error \
         exceeds what K covers, so the reaching condition is not guaranteed, yet the loop \
         stays bounded and the two controllers stay within {} % of each other.",
        f3(mean(pid4, 0) / mean(smc4, 0)),
        f3(gains(pid_p, 9.0).exact / gains(smc_p, 9.0).exact),
        f3(gains(pid_p, 24.0).exact / gains(smc_p, 24.0).exact),
        f3(gains(pid_p, 9.0).paper / gains(smc_p, 9.0).paper),
        f3(gains(pid_p, 24.0).paper / gains(smc_p, 24.0).paper),
        fits.join("; "),
        f3(PaperModel::new(*smc_p).x3hat_over_x3(9.0).norm()),
        f3(PaperModel::new(*smc_p).x3hat_over_x3(24.0).norm()),
        f1(100.0 * rep4.2.reaching_saturated),
        f1(100.0 * rep4.2.observer_saturated),
        f1(100.0 * rep4.3.reaching_saturated),
        f1(100.0 * rep4.3.observer_saturated),
        smc4.metrics[0].stability_margin.map_or("—".into(), f3),
        pid4.metrics[0].stability_margin.map_or("—".into(), f3),
        f1(100.0 * (mean(pid4, 0) / mean(smc4, 0) - 1.0).abs().max(0.001)),
    ));
}

/// The manipulator: each joint's ratio, simulated and linearised.
fn manipulator_differences(d: &mut Document, e: &Evidence) {
    let (runs, replays) = (e.runs, e.replays);
    d.heading(2, "Manipulator: the PIDSMC is only marginally better");
    let arm = run(runs, "manipulator");
    let (asmc, apid) = pair(arm);
    let mut parts = Vec::new();
    for ch in 0..asmc.metrics.len() {
        let ps = loop_params(asmc, ch);
        let pp = loop_params(apid, ch);
        let rep = replays
            .iter()
            .find(|(r, c, ..)| r.scenario.name == "manipulator" && *c == ch)
            .expect("replayed");
        parts.push(format!(
            "joint {}: PIDSMC/SMC = {} simulated, {} from the exact linearisation driven by the \
             recorded x₃, and |e/d| ratios {} at 0.5 rad/s and {} at 2 rad/s (eqs 60/61: {} and \
             {})",
            ch + 1,
            f4(mean(apid, ch) / mean(asmc, ch)),
            f4(Replay::mean_abs_deg(&rep.3.exact) / Replay::mean_abs_deg(&rep.2.exact)),
            f3(gains(&pp, 0.5).exact / gains(&ps, 0.5).exact),
            f3(gains(&pp, 2.0).exact / gains(&ps, 2.0).exact),
            f3(gains(&pp, 0.5).paper / gains(&ps, 0.5).paper),
            f3(gains(&pp, 2.0).paper / gains(&ps, 2.0).paper),
        ));
    }
    d.para(format!(
        "The paper says the PIDSMC's average error is much smaller on the arm; it gives no \
         numbers, trajectory, link lengths or inertias (ours are listed below). Here: {}. \
         The joint errors come from the part of x₃ (coupling, gravity, the true inverse \
         inertia) that the observer has not yet estimated during the 4 s move, a band of low \
         to middle frequencies where, in the implemented loop, the two surfaces differ by a \
         few per cent at most.",
        parts.join("; ")
    ));
}
