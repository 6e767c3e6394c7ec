//! One discrete step of the observer and of the ESO-based PIDSMC, against the
//! documented equations worked by hand (docs/model.md sections 3-4, eqs 6-8,
//! 21, 25, 35-37), in `f64` and `f32`.
//!
//! Every number is a short binary fraction (the boundary layers, `b0` and the
//! step are powers of two), so each step is exact in both types and is
//! compared with `assert_eq!`: one wrong sign, gain or factor changes a
//! result.
//!
//! The gains: bandwidth a = 2, εo = 1/2, so l1 = 3 a εo = 3, l2 = 3 a² εo = 6,
//! l3 = a³ εo = 4 (eq 21).

use esosmc_core::{
    ControlLaw, EsoGains, EsoState, Float, Reference, SlidingModeConfig, SlidingModeState, Surface,
};

/// `v` in `T` (every value here is exact in `f32`).
fn n<T: Float>(v: f64) -> T {
    T::from(v).expect("a representable value")
}

fn state<T: Float>(x: [f64; 3]) -> EsoState<T> {
    EsoState {
        x1: n(x[0]),
        x2: n(x[1]),
        x3: n(x[2]),
    }
}

/// x̂ = (1/4, -1/2, 1), b0 = 2, u = 3/4, dt = 1/8; y chosen for each case.
///
/// ```text
/// σ = sat(y - x̂1, εo);  x̂ += dt · (x̂2 + l1 σ,  x̂3 + l2 σ + b0 u,  l3 σ)
/// ```
fn check_observer_step<T: Float + std::fmt::Debug>() {
    let g = EsoGains::<T>::from_bandwidth(n(2.0), n(0.5)).expect("valid gains");
    assert_eq!((g.l1(), g.l2(), g.l3()), (n(3.0), n(6.0), n(4.0)));
    let cases: [(f64, f64, [f64; 3]); 3] = [
        // Inside the layer: σ = (1/2 - 1/4)/(1/2) = 1/2;
        // x̂' = (-1/2 + 3/2, 1 + 3 + 3/2, 2) = (1, 11/2, 2).
        (0.5, 0.5, [0.25 + 0.125, -0.5 + 0.6875, 1.0 + 0.25]),
        // Above: σ = 1; x̂' = (-1/2 + 3, 1 + 6 + 3/2, 4) = (5/2, 17/2, 4).
        (3.0, 1.0, [0.25 + 0.3125, -0.5 + 1.0625, 1.0 + 0.5]),
        // Below: σ = -1; x̂' = (-1/2 - 3, 1 - 6 + 3/2, -4) = (-7/2, -7/2, -4).
        (-3.0, -1.0, [0.25 - 0.4375, -0.5 - 0.4375, 1.0 - 0.5]),
    ];
    for (y, sigma, next) in cases {
        let mut x = state::<T>([0.25, -0.5, 1.0]);
        let s = g.step(&mut x, n(y), n(2.0), n(0.75), n(0.125));
        assert_eq!(s, n(sigma), "σ at y = {y}");
        assert_eq!(x, state(next), "x̂ after the step at y = {y}");
    }
}

#[test]
fn observer_step_is_forward_euler_of_eqs_6_to_8_f64() {
    check_observer_step::<f64>();
}

#[test]
fn observer_step_is_forward_euler_of_eqs_6_to_8_f32() {
    check_observer_step::<f32>();
}

/// The PIDSMC with K = 4, εc = 1/2, c1 = 2, c2 = 1/2, b0 = 2 and the
/// observer above, from x̂ = (1/4, -1/2, 1), z = 1/2, measuring y = 1/2, with
/// r = 1/8, ṙ = 1/4, r̈ = -1/2 and dt = 1/8:
///
/// ```text
/// σ  = sat(1/4, 1/2) = 1/2,   ê = x̂1 - r = 1/8
/// ŝ  = x̂2 + l1 σ - ṙ + c1 ê + c2 z = -1/2 + 3/2 - 1/4 + 1/4 + 1/4 = 5/4
/// ū  = -K sat(ŝ, εc) - (l2 + c1 l1) σ + r̈ - c1 (x̂2 - ṙ) - c2 ê
///    = -4 - 6 - 1/2 + 3/2 - 1/16 = -145/16
/// u  = (ū - x̂3)/b0 = -161/32
/// x̂' = (x̂2 + l1 σ, x̂3 + l2 σ + b0 u, l3 σ) = (1, -97/16, 2),   z' = ê = 1/8
/// ```
fn check_law_update<T: Float + std::fmt::Debug>() {
    let g = EsoGains::<T>::from_bandwidth(n(2.0), n(0.5)).expect("valid gains");
    let surface = Surface::pid(n(2.0), n(0.5)).expect("valid surface");
    let law = SlidingModeConfig::new(g, surface, n(4.0), n(0.5), n(2.0)).expect("valid law");
    let mut s = SlidingModeState {
        xhat: state::<T>([0.25, -0.5, 1.0]),
        z: n(0.5),
    };
    let reference = Reference {
        r: n(0.125),
        dr: n(0.25),
        ddr: n(-0.5),
    };
    let terms = law
        .update(&mut s, n(0.5), &reference, n(0.125))
        .expect("a finite step");
    assert_eq!(terms.sigma, n(0.5));
    assert_eq!(terms.e_hat, n(0.125));
    assert_eq!(terms.s_hat, n(1.25));
    assert_eq!(terms.u_bar, n(-145.0 / 16.0));
    assert_eq!(terms.u, n(-161.0 / 32.0));
    assert_eq!(terms.z, n(0.5));
    assert_eq!(terms.xhat, state([0.25, -0.5, 1.0]), "the estimates used");
    let next = SlidingModeState {
        xhat: state([0.25 + 0.125, -0.5 - 97.0 / 128.0, 1.0 + 0.25]),
        z: n(0.5 + 1.0 / 64.0),
    };
    assert_eq!(s, next);
}

#[test]
fn pidsmc_update_is_eqs_25_and_35_to_37_then_one_euler_step_f64() {
    check_law_update::<f64>();
}

#[test]
fn pidsmc_update_is_eqs_25_and_35_to_37_then_one_euler_step_f32() {
    check_law_update::<f32>();
}
