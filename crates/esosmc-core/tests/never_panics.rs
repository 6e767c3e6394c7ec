//! Property tests: the core never panics, its constructors either refuse or
//! produce a valid configuration, and its discrete updates either succeed with
//! finite results or report a fault and leave the state exactly as it was.
//!
//! Inputs range over ordinary values, zero, subnormals, huge values, ±∞ and NaN,
//! for both `f32` and `f64`.

use esosmc_core::{
    sat, AdrcConfig, ConfigError, ControlLaw, EsoGains, EsoState, Fault, Float, PidConfig,
    PidState, Reference, SlidingModeConfig, SlidingModeState, SlidingModeTerms, Surface,
    ZohObserver,
};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use std::fmt::Debug;

/// A float type with the strategies the properties draw from.
trait Gen: Float + Debug + 'static {
    /// Anything, NaN and ±∞ included.
    fn any() -> BoxedStrategy<Self>;
    /// Finite values only: ordinary, tiny, subnormal, zero, huge.
    fn finite() -> BoxedStrategy<Self>;
    /// Gains: mostly plausible, some extreme, some invalid.
    fn gain() -> BoxedStrategy<Self>;
    /// The bit pattern, to compare states exactly (`-0.0` vs `0.0`, NaN).
    fn bits(self) -> u64;
}

macro_rules! gen_impl {
    ($t:ident) => {
        impl Gen for $t {
            fn any() -> BoxedStrategy<Self> {
                prop_oneof![
                    4 => Self::finite(),
                    2 => proptest::num::$t::ANY,
                    1 => prop::sample::select(vec![
                        $t::NAN,
                        -$t::NAN,
                        $t::INFINITY,
                        $t::NEG_INFINITY,
                    ]),
                ]
                .boxed()
            }

            fn finite() -> BoxedStrategy<Self> {
                prop_oneof![
                    4 => -10.0 as $t..10.0 as $t,
                    2 => -1e4 as $t..1e4 as $t,
                    2 => proptest::num::$t::NORMAL
                        | proptest::num::$t::SUBNORMAL
                        | proptest::num::$t::ZERO,
                    1 => prop::sample::select(vec![
                        0.0,
                        -0.0,
                        $t::MIN_POSITIVE,
                        -$t::MIN_POSITIVE,
                        $t::from_bits(1),
                        $t::EPSILON,
                        $t::MAX,
                        $t::MIN,
                        $t::MAX / 3.0,
                        1.0,
                        -1.0,
                    ]),
                ]
                .boxed()
            }

            fn gain() -> BoxedStrategy<Self> {
                prop_oneof![
                    8 => 1e-2 as $t..1e3 as $t,
                    1 => proptest::num::$t::POSITIVE
                        | proptest::num::$t::NORMAL
                        | proptest::num::$t::SUBNORMAL,
                    1 => prop::sample::select(vec![
                        0.0,
                        -0.0,
                        -1.0,
                        $t::NAN,
                        $t::INFINITY,
                        $t::NEG_INFINITY,
                        $t::MAX,
                        $t::from_bits(1),
                    ]),
                ]
                .boxed()
            }

            fn bits(self) -> u64 {
                u64::from(self.to_bits())
            }
        }
    };
}
gen_impl!(f32);
gen_impl!(f64);

fn finite_positive<T: Float>(v: T) -> bool {
    v.is_finite() && v > T::zero()
}

/// What the constructors accept for a width the law divides by (`εo`, `εc`):
/// finite, positive, with a finite reciprocal.
fn invertible_width<T: Float>(v: T) -> bool {
    finite_positive(v) && v.recip().is_finite()
}

/// What they accept for the input gain `b0`: finite, nonzero, with a finite
/// reciprocal.
fn invertible_gain<T: Float>(v: T) -> bool {
    v.is_finite() && v != T::zero() && v.recip().is_finite()
}

fn state_bits<T: Gen>(s: &SlidingModeState<T>) -> [u64; 4] {
    [s.xhat.x1, s.xhat.x2, s.xhat.x3, s.z].map(Gen::bits)
}

fn eso_bits<T: Gen>(s: &EsoState<T>) -> [u64; 3] {
    [s.x1, s.x2, s.x3].map(Gen::bits)
}

fn terms_finite<T: Float>(t: &SlidingModeTerms<T>) -> bool {
    [t.u, t.u_bar, t.s_hat, t.sigma, t.e_hat, t.z]
        .iter()
        .all(|v| v.is_finite())
        && t.xhat.is_finite()
}

/// Gains drawn at random, built through the validated constructors.
#[derive(Clone, Debug)]
struct RawGains<T> {
    bandwidth: T,
    explicit: Option<[T; 3]>,
    eps_o: T,
    c1: T,
    c2: Option<T>,
    k: T,
    eps_c: T,
    b0: T,
}

fn raw_gains<T: Gen>() -> impl Strategy<Value = RawGains<T>> {
    (
        T::gain(),
        prop::option::weighted(0.2, [T::gain(), T::gain(), T::gain()]),
        T::gain(),
        T::gain(),
        prop::option::of(T::gain()),
        T::gain(),
        T::gain(),
        prop_oneof![4 => T::gain(), 1 => T::gain().prop_map(|v| -v)],
    )
        .prop_map(
            |(bandwidth, explicit, eps_o, c1, c2, k, eps_c, b0)| RawGains {
                bandwidth,
                explicit,
                eps_o,
                c1,
                c2,
                k,
                eps_c,
                b0,
            },
        )
}

/// Builds the configuration, checking that the constructors refuse exactly the
/// invalid gains and that what they accept is valid.
fn build<T: Gen>(g: &RawGains<T>) -> Result<SlidingModeConfig<T>, TestCaseError> {
    let observer = match g.explicit {
        None => {
            let r = EsoGains::from_bandwidth(g.bandwidth, g.eps_o);
            let inputs_ok = finite_positive(g.bandwidth) && invertible_width(g.eps_o);
            match r {
                Ok(o) => {
                    prop_assert!(inputs_ok);
                    o
                }
                Err(e) => {
                    if inputs_ok {
                        // Only gains that overflow or underflow to zero may
                        // refuse valid inputs.
                        prop_assert!(
                            e == ConfigError::NotFinite("observer gains (from observer_bandwidth)")
                                || e == ConfigError::NotPositive("observer_bandwidth"),
                            "{e:?}"
                        );
                    }
                    return Err(TestCaseError::reject("refused observer"));
                }
            }
        }
        Some([l1, l2, l3]) => match EsoGains::new(l1, l2, l3, g.eps_o) {
            Ok(o) => {
                prop_assert!([l1, l2, l3].into_iter().all(finite_positive));
                prop_assert!(invertible_width(g.eps_o));
                prop_assert!(l1 * l2 > l3 * g.eps_o);
                o
            }
            Err(_) => {
                let hurwitz = (l1 * l2).is_finite() && l1 * l2 > l3 * g.eps_o;
                prop_assert!(
                    ![l1, l2, l3].into_iter().all(finite_positive)
                        || !invertible_width(g.eps_o)
                        || !hurwitz
                );
                return Err(TestCaseError::reject("refused observer"));
            }
        },
    };
    prop_assert!([
        observer.l1(),
        observer.l2(),
        observer.l3(),
        observer.eps_o()
    ]
    .into_iter()
    .all(finite_positive));
    let surface = match g.c2 {
        None => Surface::pd(g.c1),
        Some(c2) => Surface::pid(g.c1, c2),
    };
    let surface = match surface {
        Ok(s) => {
            prop_assert!(finite_positive(s.c1()));
            prop_assert!(s.c2().is_finite() && s.c2() >= T::zero());
            s
        }
        Err(_) => {
            let c2_ok = g.c2.is_none_or(|c2| c2.is_finite() && c2 >= T::zero());
            prop_assert!(!finite_positive(g.c1) || !c2_ok);
            return Err(TestCaseError::reject("refused surface"));
        }
    };
    match SlidingModeConfig::new(observer, surface, g.k, g.eps_c, g.b0) {
        Ok(c) => {
            prop_assert!(finite_positive(c.k()) && invertible_width(c.eps_c()));
            prop_assert!(invertible_gain(c.b0()));
            Ok(c)
        }
        Err(_) => {
            prop_assert!(
                !finite_positive(g.k) || !invertible_width(g.eps_c) || !invertible_gain(g.b0)
            );
            Err(TestCaseError::reject("refused controller"))
        }
    }
}

/// Runs `f` on the configuration when the constructors accept the gains; a
/// refusal (already checked by [`build`]) ends the case as a pass.
fn with_config<T: Gen>(
    g: &RawGains<T>,
    f: impl FnOnce(SlidingModeConfig<T>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    match build(g) {
        Ok(c) => f(c),
        Err(TestCaseError::Reject(_)) => Ok(()),
        Err(e) => Err(e),
    }
}

fn state<T: Gen>(
    s: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = SlidingModeState<T>> {
    (s.clone(), s.clone(), s.clone(), s).prop_map(|(x1, x2, x3, z)| SlidingModeState {
        xhat: EsoState { x1, x2, x3 },
        z,
    })
}

fn reference<T: Gen>(s: impl Strategy<Value = T> + Clone) -> impl Strategy<Value = Reference<T>> {
    (s.clone(), s.clone(), s).prop_map(|(r, dr, ddr)| Reference { r, dr, ddr })
}

fn terms<T: Gen>() -> impl Strategy<Value = SlidingModeTerms<T>> {
    (
        (T::any(), T::any(), T::any(), T::any()),
        (T::any(), T::any(), T::any(), T::any(), T::any()),
    )
        .prop_map(
            |((u, u_bar, s_hat, sigma), (e_hat, z, x1, x2, x3))| SlidingModeTerms {
                u,
                u_bar,
                s_hat,
                sigma,
                e_hat,
                z,
                xhat: EsoState { x1, x2, x3 },
            },
        )
}

// ----- the properties, generic over the float type -----

fn sat_is_total<T: Gen>(z: T, eps: T) -> Result<(), TestCaseError> {
    let v = sat(z, eps);
    if z.is_nan() {
        prop_assert!(v.is_nan());
    } else if eps.is_finite() || !z.is_infinite() {
        prop_assert!(
            v >= -T::one() && v <= T::one(),
            "sat({z:?}, {eps:?}) = {v:?}"
        );
        // Odd symmetry.
        prop_assert_eq!(sat(-z, eps).bits(), (-v).bits());
    }
    if finite_positive(eps) && !z.is_nan() {
        // Inside the layer it is linear; outside, ±1.
        if z.abs() >= eps {
            prop_assert_eq!(v.abs(), T::one());
        }
    }
    Ok(())
}

fn eso_step_is_total<T: Gen>(
    bandwidth: T,
    eps_o: T,
    x: [T; 3],
    y: T,
    b0: T,
    u: T,
    dt: T,
) -> Result<(), TestCaseError> {
    let Ok(g) = EsoGains::from_bandwidth(bandwidth, eps_o) else {
        return Ok(());
    };
    let mut s = EsoState {
        x1: x[0],
        x2: x[1],
        x3: x[2],
    };
    let err = y - s.x1;
    let sigma = g.step(&mut s, y, b0, u, dt);
    prop_assert_eq!(sigma.is_nan(), err.is_nan());
    if !sigma.is_nan() {
        prop_assert!(sigma.abs() <= T::one());
    }
    let _ = g.error_matrix();
    Ok(())
}

fn output_and_derivative_are_total<T: Gen>(
    c: SlidingModeConfig<T>,
    s: SlidingModeState<T>,
    y: T,
    r: Reference<T>,
    u: T,
) -> Result<(), TestCaseError> {
    let t = c.output(&s, y, &r);
    if !(y - s.xhat.x1).is_nan() {
        prop_assert!(t.sigma.abs() <= T::one());
    }
    if !c.surface().has_integral() {
        prop_assert_eq!(t.z.bits(), T::zero().bits());
    }
    let d = c.derivative(&s, &t, u);
    if !c.surface().has_integral() {
        prop_assert_eq!(d.z.bits(), T::zero().bits());
    }
    Ok(())
}

/// Runs `update` and checks the contract every input shares: `Ok` gives
/// finite terms and a finite state, a fault leaves the state exactly as it
/// was. Returns what `update` returned, for the caller's own checks.
fn update_holding_on_fault<T: Gen>(
    c: &SlidingModeConfig<T>,
    s: &mut SlidingModeState<T>,
    y: T,
    r: &Reference<T>,
    dt: T,
) -> Result<Result<SlidingModeTerms<T>, Fault>, TestCaseError> {
    let before = state_bits(s);
    let res = c.update(s, y, r, dt);
    match res {
        Ok(t) => {
            prop_assert!(terms_finite(&t), "{t:?}");
            prop_assert!(s.is_finite(), "{s:?}");
        }
        Err(f) => prop_assert_eq!(state_bits(s), before, "{:?}", f),
    }
    Ok(res)
}

/// `update` with finite inputs: `Ok` only for a valid period, and a fault is
/// `InvalidPeriod` for a bad period, `Overflow` otherwise.
fn update_finite<T: Gen>(
    dt: T,
    res: Result<SlidingModeTerms<T>, Fault>,
) -> Result<(), TestCaseError> {
    match res {
        Ok(_) => prop_assert!(finite_positive(dt)),
        Err(f) => {
            prop_assert!(!matches!(
                f,
                Fault::NonFiniteMeasurement | Fault::NonFiniteReference | Fault::NonFiniteInput
            ));
            if !finite_positive(dt) {
                prop_assert_eq!(f, Fault::InvalidPeriod);
            } else {
                prop_assert_eq!(f, Fault::Overflow);
            }
        }
    }
    Ok(())
}

/// `update` with a non-finite measurement or reference: the documented fault,
/// whatever the state and period.
fn update_non_finite<T: Gen>(
    y: T,
    r: &Reference<T>,
    res: Result<SlidingModeTerms<T>, Fault>,
) -> Result<(), TestCaseError> {
    let ref_ok = r.r.is_finite() && r.dr.is_finite() && r.ddr.is_finite();
    if !y.is_finite() {
        prop_assert_eq!(res, Err(Fault::NonFiniteMeasurement));
    } else if !ref_ok {
        prop_assert_eq!(res, Err(Fault::NonFiniteReference));
    }
    Ok(())
}

/// `advance` with anything: `Ok` leaves a finite state, a fault leaves it
/// unchanged.
fn advance_any<T: Gen>(
    c: SlidingModeConfig<T>,
    mut s: SlidingModeState<T>,
    t: SlidingModeTerms<T>,
    u: T,
    dt: T,
) -> Result<(), TestCaseError> {
    let before = state_bits(&s);
    match c.advance(&mut s, &t, u, dt) {
        Ok(()) => {
            prop_assert!(s.is_finite());
            prop_assert!(finite_positive(dt) && u.is_finite());
        }
        Err(f) => {
            prop_assert_eq!(state_bits(&s), before);
            if !finite_positive(dt) {
                prop_assert_eq!(f, Fault::InvalidPeriod);
            }
        }
    }
    Ok(())
}

/// A closed loop on a double integrator driven by random measurements noise,
/// references and periods: at every step `Ok` with finite results or a fault
/// with the state held.
fn trajectory<T: Gen>(c: SlidingModeConfig<T>, steps: Vec<(T, T, T)>) -> Result<(), TestCaseError> {
    let mut s = SlidingModeState::zero();
    let (mut x, mut v) = (T::zero(), T::zero());
    for (noise, r, dt) in steps {
        let y = x + noise;
        if let Ok(t) = update_holding_on_fault(&c, &mut s, y, &Reference::constant(r), dt)? {
            v = v + dt * t.u;
            x = x + dt * v;
        }
    }
    Ok(())
}

/// The baselines and the exact discretisation obey the same contract.
#[allow(clippy::too_many_arguments)]
fn baselines<T: Gen>(
    g: [T; 7],
    x: [T; 3],
    y: T,
    r: Reference<T>,
    u: T,
    dt: T,
) -> Result<(), TestCaseError> {
    let [a, wc, b0, kp, ki, kd, tf] = g;
    if let Ok(adrc) = AdrcConfig::from_bandwidths(a, wc, b0) {
        let mut e = EsoState {
            x1: x[0],
            x2: x[1],
            x3: x[2],
        };
        let before = eso_bits(&e);
        match adrc.update(&mut e, y, &r, dt) {
            Ok(t) => prop_assert!(t.u.is_finite() && e.is_finite()),
            Err(_) => prop_assert_eq!(eso_bits(&e), before),
        }
        let t = adrc.output(&e, y, &r);
        let _ = adrc.derivative(&e, &t, u);
    }
    if let Ok(pid) = PidConfig::new(kp, ki, kd, tf, ki, -kp - T::one(), kd + T::one()) {
        let mut p = PidState {
            integral: x[0],
            filter: x[1],
        };
        let before = [p.integral, p.filter].map(Gen::bits);
        match pid.update(&mut p, y, &r, dt) {
            Ok(t) => {
                prop_assert!(t.u.is_finite() && p.integral.is_finite() && p.filter.is_finite())
            }
            Err(_) => prop_assert_eq!([p.integral, p.filter].map(Gen::bits), before),
        }
    }
    if let Ok(obs) = EsoGains::from_bandwidth(a, wc) {
        if let Ok(zoh) = ZohObserver::new(obs, b0, dt) {
            let e = EsoState {
                x1: x[0],
                x2: x[1],
                x3: x[2],
            };
            let _ = zoh.step(&e, y, u);
            let _ = zoh.step_linear(&e, y, u);
            if let Ok(surface) = Surface::pid(kp, ki) {
                if let Ok(c) = SlidingModeConfig::new(obs, surface, kd, tf, b0) {
                    let mut s = SlidingModeState { xhat: e, z: x[2] };
                    let before = state_bits(&s);
                    let t = c.output(&s, y, &r);
                    match c.advance_zoh(&zoh, &mut s, &t, y, u) {
                        Ok(()) => prop_assert!(s.is_finite()),
                        Err(_) => prop_assert_eq!(state_bits(&s), before),
                    }
                }
            }
        }
    }
    Ok(())
}

// ----- instantiation for f32 and f64 -----

/// The extension proptest gives this file's name for its failures:
/// `never_panics.proptest-regressions`, beside this file (committed).
const REGRESSIONS: &str = "proptest-regressions";

/// `cases` cases; failures are kept beside this file
/// (`never_panics.proptest-regressions`) and replayed first.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(REGRESSIONS))),
        ..ProptestConfig::default()
    }
}

/// The persistence every property uses reads the committed file: its seeds
/// are loaded (and so replayed before any new case).
#[test]
fn committed_regressions_are_loaded() {
    let committed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/never_panics.proptest-regressions"
    );
    let seeds_in_file = std::fs::read_to_string(committed)
        .expect("the committed regressions file")
        .lines()
        .filter(|l| l.starts_with("cc "))
        .count();
    assert!(seeds_in_file > 0, "{committed} holds no seed");
    let persistence = config(1).failure_persistence.expect("a persistence");
    let loaded = persistence.load_persisted_failures2(Some(file!()));
    assert_eq!(loaded.len(), seeds_in_file, "seeds loaded from {committed}");
}

macro_rules! properties {
    ($m:ident, $t:ty) => {
        mod $m {
            use super::*;

            proptest! {
                #![proptest_config(config(512))]

                #[test]
                fn sat_never_panics(z in <$t>::any(), eps in <$t>::any()) {
                    sat_is_total(z, eps)?;
                }

                #[test]
                fn constructors_refuse_or_validate(g in raw_gains::<$t>()) {
                    with_config(&g, |_| Ok(()))?;
                }

                #[test]
                fn eso_step_never_panics(
                    bw in <$t>::gain(), eps in <$t>::gain(),
                    x in [<$t>::any(), <$t>::any(), <$t>::any()],
                    y in <$t>::any(), b0 in <$t>::any(), u in <$t>::any(), dt in <$t>::any(),
                ) {
                    eso_step_is_total(bw, eps, x, y, b0, u, dt)?;
                }

                #[test]
                fn output_and_derivative_never_panic(
                    g in raw_gains::<$t>(), s in state(<$t>::any()), y in <$t>::any(),
                    r in reference(<$t>::any()), u in <$t>::any(),
                ) {
                    with_config(&g, |c| output_and_derivative_are_total(c, s, y, r, u))?;
                }

                #[test]
                fn update_with_finite_inputs_is_ok_and_finite_or_holds(
                    g in raw_gains::<$t>(), mut s in state(<$t>::finite()), y in <$t>::finite(),
                    r in reference(<$t>::finite()),
                    dt in prop_oneof![4 => 1e-6 as $t..1e-1 as $t, 1 => <$t>::finite()],
                ) {
                    with_config(&g, |c| {
                        update_finite(dt, update_holding_on_fault(&c, &mut s, y, &r, dt)?)
                    })?;
                }

                #[test]
                fn update_with_non_finite_inputs_reports_and_holds(
                    g in raw_gains::<$t>(), mut s in state(<$t>::any()), y in <$t>::any(),
                    r in reference(<$t>::any()), dt in <$t>::any(),
                ) {
                    with_config(&g, |c| {
                        update_non_finite(y, &r, update_holding_on_fault(&c, &mut s, y, &r, dt)?)
                    })?;
                }

                #[test]
                fn advance_never_panics_and_holds_on_fault(
                    g in raw_gains::<$t>(), s in state(<$t>::any()), t in terms::<$t>(),
                    u in <$t>::any(), dt in <$t>::any(),
                ) {
                    with_config(&g, |c| advance_any(c, s, t, u, dt))?;
                }

                #[test]
                fn baselines_never_panic(
                    g in [<$t>::gain(), <$t>::gain(), <$t>::gain(), <$t>::gain(),
                          <$t>::gain(), <$t>::gain(), <$t>::gain()],
                    x in [<$t>::any(), <$t>::any(), <$t>::any()],
                    y in <$t>::any(), r in reference(<$t>::any()), u in <$t>::any(),
                    dt in prop_oneof![1e-5 as $t..1e-1 as $t, <$t>::any()],
                ) {
                    baselines(g, x, y, r, u, dt)?;
                }
            }

            proptest! {
                #![proptest_config(config(64))]

                #[test]
                fn closed_loop_steps_are_ok_or_held(
                    g in raw_gains::<$t>(),
                    steps in prop::collection::vec(
                        (
                            prop_oneof![4 => -1e-2 as $t..1e-2 as $t, 1 => <$t>::finite()],
                            prop_oneof![4 => -2.0 as $t..2.0 as $t, 1 => <$t>::finite()],
                            prop_oneof![8 => 1e-4 as $t..1e-2 as $t, 1 => <$t>::finite()],
                        ),
                        1..300,
                    ),
                ) {
                    with_config(&g, |c| trajectory(c, steps))?;
                }
            }
        }
    };
}

properties!(f32_props, f32);
properties!(f64_props, f64);

/// Found by the properties above: a bandwidth so small that the gains of
/// eq 21 underflow to zero used to be accepted (an observer that never
/// corrects).
#[test]
fn gains_that_underflow_to_zero_are_refused() {
    let refused = ConfigError::NotPositive("observer_bandwidth");
    assert_eq!(EsoGains::from_bandwidth(2.7e-37_f32, 0.01), Err(refused));
    assert_eq!(EsoGains::from_bandwidth(1e-200_f64, 1e-200), Err(refused));
    assert_eq!(EsoGains::from_bandwidth(1e-45_f32, 1e-3), Err(refused));
    assert!(EsoGains::from_bandwidth(1e-30_f64, 1e-30).is_ok());
}

/// A width whose reciprocal overflows (a subnormal `εo`, `εc`) or such an input
/// gain is refused by name: the laws multiply by the reciprocals.
#[test]
fn widths_without_a_finite_reciprocal_are_refused() {
    assert_eq!(
        EsoGains::from_bandwidth(1.0_f32, 1e-45),
        Err(ConfigError::TooSmall("eps_o"))
    );
    assert_eq!(
        EsoGains::new(3.0, 3.0, 1.0, 1e-310_f64),
        Err(ConfigError::TooSmall("eps_o"))
    );
    let g = EsoGains::from_bandwidth(15.0_f64, 1.0).unwrap();
    let pd = Surface::pd(5.0).unwrap();
    assert_eq!(
        SlidingModeConfig::new(g, pd, 50.0, 1e-310, 1.0),
        Err(ConfigError::TooSmall("eps_c"))
    );
    assert_eq!(
        SlidingModeConfig::new(g, pd, 50.0, 1.0, -1e-310),
        Err(ConfigError::TooSmall("b0"))
    );
    assert_eq!(
        AdrcConfig::from_bandwidths(15.0_f64, 5.0, 1e-310),
        Err(ConfigError::TooSmall("b0"))
    );
    // The smallest normal numbers still have finite reciprocals.
    assert!(SlidingModeConfig::new(g, pd, 50.0, f64::MIN_POSITIVE, f64::MIN_POSITIVE).is_ok());
}
