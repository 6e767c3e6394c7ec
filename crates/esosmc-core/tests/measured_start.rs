//! [`ControlLaw::measured_start`]: each law started from its first measurement
//! asks for no input when the plant rests on the reference, where the zero
//! start answers a jump from 0 to `y`; a non-finite measurement or reference
//! is refused.

use esosmc_core::{
    AdrcConfig, ControlLaw, EsoGains, EsoState, Fault, PidConfig, PidState, Reference,
    SlidingModeConfig, SlidingModeState, Surface,
};

/// The plant rests at `y = -π/2` on a constant reference there.
const Y: f64 = -core::f64::consts::FRAC_PI_2;

fn pidsmc() -> SlidingModeConfig<f64> {
    let observer = EsoGains::from_bandwidth(30.0, 1.0).unwrap();
    SlidingModeConfig::new(observer, Surface::pid(10.0, 25.0).unwrap(), 50.0, 1.0, 0.5).unwrap()
}

#[test]
fn the_sliding_mode_law_starts_with_its_estimate_at_the_measurement() {
    let law = pidsmc();
    let r = Reference::constant(Y);
    let s = law.measured_start(Y, &r).unwrap();
    assert_eq!(
        s,
        SlidingModeState {
            xhat: EsoState {
                x1: Y,
                x2: 0.0,
                x3: 0.0
            },
            z: 0.0
        }
    );
    // σ = 0, ê = 0, ŝ = 0: u = 0 exactly.
    assert_eq!(law.output(&s, Y, &r).u, 0.0);
    // From zero: σ = sat(y / εo) = -1 and ê = -y, so a large input.
    let u0 = law.output(&SlidingModeState::zero(), Y, &r).u;
    assert!(u0.abs() > 100.0, "zero start asks {u0}");
}

#[test]
fn adrc_starts_with_its_estimate_at_the_measurement() {
    let law = AdrcConfig::from_bandwidths(60.0, 15.0, 0.5).unwrap();
    let r = Reference::constant(Y);
    let s = law.measured_start(Y, &r).unwrap();
    assert_eq!(s, EsoState::at(Y));
    assert_eq!((s.x1, s.x2, s.x3), (Y, 0.0, 0.0));
    assert_eq!(law.output(&s, Y, &r).u, 0.0);
    // From zero: u = kp (r - 0) / b0 = 15² · (-π/2) / 0.5.
    let u0 = law.output(&EsoState::zero(), Y, &r).u;
    assert!((u0 - 225.0 * Y / 0.5).abs() < 1e-9, "{u0}");
}

#[test]
fn pid_starts_its_derivative_filter_at_the_first_error() {
    let law = PidConfig::new(2.0, 1.0, 0.5, 0.01, 0.0, -100.0, 100.0).unwrap();
    // A reference 0.25 above the measurement: no derivative kick.
    let r = Reference::constant(Y + 0.25);
    let s = law.measured_start(Y, &r).unwrap();
    assert_eq!(
        s,
        PidState {
            integral: 0.0,
            filter: 0.25
        }
    );
    let t = law.output(&s, Y, &r);
    assert_eq!((t.derivative, t.u), (0.0, 2.0 * 0.25));
    // From zero: kd · ε / Tf = 0.5 · 0.25 / 0.01.
    let kick = law.output(&PidState::zero(), Y, &r).derivative;
    assert!((kick - 12.5).abs() < 1e-12, "{kick}");
}

#[test]
fn a_non_finite_measurement_or_reference_is_refused() {
    let sm = pidsmc();
    let adrc = AdrcConfig::from_bandwidths(60.0, 15.0, 0.5).unwrap();
    let pid = PidConfig::new(2.0, 1.0, 0.5, 0.01, 0.0, -1.0, 1.0).unwrap();
    let ok = Reference::constant(0.0);
    let bad = Reference::constant(f64::INFINITY);
    assert_eq!(
        sm.measured_start(f64::NAN, &ok),
        Err(Fault::NonFiniteMeasurement)
    );
    assert_eq!(sm.measured_start(0.0, &bad), Err(Fault::NonFiniteReference));
    assert_eq!(
        adrc.measured_start(f64::NAN, &ok),
        Err(Fault::NonFiniteMeasurement)
    );
    assert_eq!(
        adrc.measured_start(0.0, &bad),
        Err(Fault::NonFiniteReference)
    );
    assert_eq!(
        pid.measured_start(f64::NAN, &ok),
        Err(Fault::NonFiniteMeasurement)
    );
    assert_eq!(
        pid.measured_start(0.0, &bad),
        Err(Fault::NonFiniteReference)
    );
    // f32, as on the firmware.
    let sm32 = SlidingModeConfig::new(
        EsoGains::from_bandwidth(30.0_f32, 1.0).unwrap(),
        Surface::pd(10.0).unwrap(),
        50.0,
        1.0,
        0.5,
    )
    .unwrap();
    let s = sm32.measured_start(0.5, &Reference::constant(0.5)).unwrap();
    assert_eq!(s.xhat.x1, 0.5_f32);
}
