//! A scenario's channel law in the form the link carries: its parameters
//! rounded to `f32` ([`esosmc_link::LawSpec`]), from which both the firmware
//! and the host's `f32` loop build the core's `f32` law with the same
//! constructors.

use crate::model::controller::{ChannelLaw, ChannelParams, Discretisation};
use crate::model::effects::Effects;
use esosmc_link::law::SPEC_PARAMS;
use esosmc_link::{Actuator, Discretisation as LinkDiscretisation, LawKind, LawSpec};

/// The law of channel `ch`, `law` with parameters `params`, at sample period
/// `dt`, behind the scenario's actuator `effects`: every parameter and limit
/// rounded to the nearest `f32`.
///
/// * sliding mode: `[l1, l2, l3, εo, K, εc, b0, c1, c2]` from the law's own
///   gains (`c2 = 0` for the PD surface);
/// * PID: `[kp, ki, kd, Tf, kt, u_min, u_max]` from the law's own gains;
/// * ADRC: `[ωo, ωc, b0]` as given (the core builds ADRC from its
///   bandwidths).
pub fn law_spec(
    law: &ChannelLaw,
    params: &ChannelParams,
    effects: &Effects,
    ch: usize,
    dt: f64,
) -> LawSpec {
    let mut p = [0.0_f32; SPEC_PARAMS];
    let mut set = |values: &[f64]| {
        for (slot, v) in p.iter_mut().zip(values) {
            *slot = *v as f32;
        }
    };
    let (kind, disc) = match law {
        ChannelLaw::SlidingMode(c)
        | ChannelLaw::SlidingModeZoh(crate::model::controller::Zoh { config: c, .. }) => {
            let (o, s) = (c.observer(), c.surface());
            let c2 = if s.has_integral() { s.c2() } else { 0.0 };
            set(&[
                o.l1(),
                o.l2(),
                o.l3(),
                o.eps_o(),
                c.k(),
                c.eps_c(),
                c.b0(),
                s.c1(),
                c2,
            ]);
            (LawKind::SlidingMode, discretisation_of(law))
        }
        ChannelLaw::Pid(c) => {
            set(&[c.kp(), c.ki(), c.kd(), c.tf(), c.kt(), c.u_min(), c.u_max()]);
            (LawKind::Pid, LinkDiscretisation::ForwardEuler)
        }
        ChannelLaw::Adrc(_) | ChannelLaw::AdrcZoh(_) => {
            if let ChannelParams::Adrc(a) = params {
                set(&[a.observer_bandwidth, a.controller_bandwidth, a.b0]);
            }
            (LawKind::Adrc, discretisation_of(law))
        }
    };
    let limit = |l: &Option<Vec<f64>>| {
        l.as_ref()
            .and_then(|v| v.get(ch))
            .map_or(f32::INFINITY, |v| *v as f32)
    };
    LawSpec {
        kind,
        discretisation: disc,
        dt: dt as f32,
        params: p,
        actuator: Actuator {
            limit: limit(&effects.input_limit),
            rate: limit(&effects.rate_limit),
        },
    }
}

/// How `law` steps its observer.
fn discretisation_of(law: &ChannelLaw) -> LinkDiscretisation {
    match law {
        ChannelLaw::SlidingModeZoh(_) | ChannelLaw::AdrcZoh(_) => LinkDiscretisation::ZeroOrderHold,
        _ => LinkDiscretisation::ForwardEuler,
    }
}

/// The host's name of the link's discretisation.
pub fn host_discretisation(d: LinkDiscretisation) -> Discretisation {
    match d {
        LinkDiscretisation::ForwardEuler => Discretisation::ForwardEuler,
        LinkDiscretisation::ZeroOrderHold => Discretisation::ZeroOrderHold,
    }
}
