//! Plants: the paper's second-order channel (eq 1) and the two-link arm
//! (section 3.2).
//!
//! Every plant has `C` channels and the state layout `[q_1 … q_C, q̇_1 … q̇_C]`:
//! positions first, then velocities. A plant computes accelerations from the
//! state, the inputs `u` and the disturbances `d`.
//!
//! Each kind lives in one file and implements [`PlantKind`]: its parameters,
//! its `[plant]` keys and their validation, its accelerations, its channel
//! names, its linearisation and what the divergence scale needs of it. Both
//! simulation paths use that one trait: the sampled path through
//! [`Plant::acceleration`], the continuous path monomorphised per kind through
//! [`Plant::with`]. Adding a kind is one new file and one line in the
//! `plants!` list at the end of this file.

mod second_order;
mod two_link_arm;

pub use second_order::{Dynamics, SecondOrder};
pub use two_link_arm::{ArmJacobian, TwoLinkArm};

use crate::analysis::metrics::Unit;
use crate::model::controller::LAW_STATE_LEN;
use crate::scenario::keys::{unknown_kind, Cx};
use crate::scenario::table::{table_at, Step};
use crate::scenario::ScenarioError;
use serde::de::DeserializeOwned;
use std::fmt::Debug;
use toml::Spanned;

/// One kind of plant of `C` channels.
pub trait PlantKind<const C: usize>: Copy + Debug + PartialEq {
    /// The kind's name, `plant.kind` in a scenario.
    const KIND: &'static str;
    /// The kind's name in messages (`a second-order plant`).
    const WHAT: &'static str;
    /// The kind's own `[plant]` table, with `#[serde(deny_unknown_fields)]`:
    /// the keys it declares are the only ones accepted.
    type Keys: DeserializeOwned;

    /// The plant of a validated `[plant]` table.
    fn from_keys(keys: &Self::Keys, cx: &Cx) -> Result<Self, ScenarioError>;

    /// The unit of the channels' positions (`plant.unit`, when the kind has it).
    fn unit(keys: &Self::Keys, cx: &Cx) -> Result<Unit, ScenarioError>;

    /// Accelerations `q̈` for state `x = [q, q̇]`, inputs `u` and
    /// disturbances `d`.
    fn acceleration(&self, x: &[f64], u: &[f64; C], d: &[f64; C]) -> [f64; C];

    /// Name of channel `ch` for messages and column headers.
    fn channel_name(&self, ch: usize) -> String;

    /// Names of the states `[q…, q̇…]` of its linearisation.
    fn state_names(&self) -> &'static [&'static str];

    /// The inputs `u*` that hold positions `q*` at rest (`q̈ = 0` at `q̇ = 0`,
    /// `d = 0`); `None` when no input can.
    fn holding_input(&self, q: [f64; C]) -> Option<[f64; C]>;

    /// The Jacobian of the accelerations at rest at `q*`.
    fn linearisation(&self, q: [f64; C]) -> Linearisation<C>;

    /// What the divergence scale needs of the plant ([`crate::sim::scale`]).
    fn scale(&self) -> ScaleTerms;

    /// The units of a disturbance and of its rate, as printed after a value
    /// (`" N·m"`, `" N·m/s"`).
    fn disturbance_units(&self) -> (&'static str, &'static str);

    /// The known dynamics as a formula, numbers written by `num`.
    fn dynamics_formula(&self, num: &dyn Fn(f64) -> String) -> String;

    /// Its linearisation at rest at `q*`, as `esosmc bode` reports it: in
    /// words (`at` the operating point as written, numbers written by `num`)
    /// and as the named entries of its Jacobian.
    fn jacobian_doc(&self, q: [f64; C], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc;
}

/// A plant's linearisation as reported: [`PlantKind::jacobian_doc`].
#[derive(Clone, Debug, PartialEq)]
pub struct JacobianDoc {
    /// The linearisation in words.
    pub label: String,
    /// The Jacobian's entries, named, in the order they are reported.
    pub jacobian: Jacobian,
}

/// The named entries of a plant's Jacobian; serialised as a map in their order.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian(pub Vec<(&'static str, JacobianEntry)>);

/// One entry of a [`Jacobian`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum JacobianEntry {
    /// A number.
    Number(f64),
    /// A matrix, by rows.
    Matrix(Vec<Vec<f64>>),
}

impl JacobianEntry {
    /// A 2×2 matrix.
    pub fn matrix2(m: [[f64; 2]; 2]) -> Self {
        JacobianEntry::Matrix(m.iter().map(|r| r.to_vec()).collect())
    }
}

impl serde::Serialize for Jacobian {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, entry) in &self.0 {
            map.serialize_entry(name, entry)?;
        }
        map.end()
    }
}

/// The Jacobian of a plant's accelerations at rest at `q*`:
/// `q̈ ≈ kq q + kv q̇ + ku u + kd d` (deviations from the operating point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearisation<const C: usize> {
    /// `∂q̈/∂q`.
    pub kq: [[f64; C]; C],
    /// `∂q̈/∂q̇`.
    pub kv: [[f64; C]; C],
    /// `∂q̈/∂u`.
    pub ku: [[f64; C]; C],
    /// `∂q̈/∂d`.
    pub kd: [[f64; C]; C],
}

/// What a plant contributes to the divergence scale ([`crate::sim::scale`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleTerms {
    /// Its fastest rate (1/s).
    pub rate: f64,
    /// The acceleration it is driven by without input.
    pub drift: f64,
    /// The largest acceleration per unit input.
    pub gain_max: f64,
    /// The smallest acceleration per unit input.
    pub gain_min: f64,
    /// The factor from a disturbance to an acceleration.
    pub disturbance_gain: f64,
}

/// Length of the continuous loop's state for `channels` channels: the
/// plant's `[q, q̇]` and [`LAW_STATE_LEN`] per channel's law.
pub const fn loop_state_len(channels: usize) -> usize {
    channels * (2 + LAW_STATE_LEN)
}

/// A computation on a plant of any kind, monomorphised per kind: `C` its
/// channels, `N` = [`loop_state_len`]`(C)` the continuous loop's state.
pub trait PlantVisitor {
    /// What the computation returns.
    type Output;
    /// Runs on plant `p`.
    fn visit<const C: usize, const N: usize, P: PlantKind<C>>(self, p: &P) -> Self::Output;
}

/// `N` values of a slice as an array (the first `N`; zero past its end).
#[inline(always)]
fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// The registry: one line per kind, `Variant(Type, channels)`. Generates the
/// [`Plant`] enum, its dispatch and the list of kind names.
macro_rules! plants {
    ($($(#[$doc:meta])* $variant:ident($ty:ty, $channels:literal);)*) => {
        /// A plant of the simulator.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Plant {
            $($(#[$doc])* $variant($ty),)*
        }

        impl Plant {
            /// Every kind's name (`plant.kind`).
            pub const KINDS: &'static [&'static str] =
                &[$(<$ty as PlantKind<$channels>>::KIND),*];

            /// Runs `v` on the plant, monomorphised for its kind.
            #[inline]
            pub fn with<V: PlantVisitor>(&self, v: V) -> V::Output {
                match self {
                    $(Plant::$variant(p) => v.visit::<$channels, { loop_state_len($channels) }, $ty>(p),)*
                }
            }

            /// Number of channels (inputs = measured positions).
            pub fn channels(&self) -> usize {
                match self {
                    $(Plant::$variant(_) => $channels,)*
                }
            }

            /// Name of channel `ch` for messages and column headers.
            pub fn channel_name(&self, ch: usize) -> String {
                match self {
                    $(Plant::$variant(p) => p.channel_name(ch),)*
                }
            }

            /// Accelerations for state `x`, inputs `u` and disturbances `d`
            /// into `acc` (all of length [`Self::channels`]).
            #[inline]
            pub fn acceleration(&self, x: &[f64], u: &[f64], d: &[f64], acc: &mut [f64]) {
                match self {
                    $(Plant::$variant(p) => {
                        let a = <$ty as PlantKind<$channels>>::acceleration(p, x, &array(u), &array(d));
                        acc[..$channels].copy_from_slice(&a);
                    })*
                }
            }

            /// The inputs that hold `position` at rest, `None` when none can.
            pub fn holding_input(&self, position: &[f64]) -> Option<Vec<f64>> {
                match self {
                    $(Plant::$variant(p) => p.holding_input(array(position)).map(|u| u.to_vec()),)*
                }
            }

            /// What the divergence scale needs of the plant.
            pub fn scale(&self) -> ScaleTerms {
                match self {
                    $(Plant::$variant(p) => p.scale(),)*
                }
            }

            /// The units of a disturbance and of its rate, as printed after a value.
            pub fn disturbance_units(&self) -> (&'static str, &'static str) {
                match self {
                    $(Plant::$variant(p) => p.disturbance_units(),)*
                }
            }

            /// The kind's name (`plant.kind`).
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Plant::$variant(_) => <$ty as PlantKind<$channels>>::KIND,)*
                }
            }

            /// Its linearisation at rest at `position`, as reported
            /// ([`PlantKind::jacobian_doc`]).
            pub fn jacobian_doc(
                &self,
                position: &[f64],
                at: &str,
                num: &dyn Fn(f64) -> String,
            ) -> JacobianDoc {
                match self {
                    $(Plant::$variant(p) => p.jacobian_doc(array(position), at, num),)*
                }
            }

            /// The known dynamics as a formula, numbers written by `num`.
            pub fn dynamics_formula(&self, num: &dyn Fn(f64) -> String) -> String {
                match self {
                    $(Plant::$variant(p) => p.dynamics_formula(num),)*
                }
            }

            /// The plant of a scenario's `[plant]` table of kind `kind`, and
            /// the unit of its channels: the table read as the kind's own keys.
            pub(crate) fn from_scenario(
                kind: &Spanned<String>,
                cx: &Cx,
            ) -> Result<(Plant, Unit), ScenarioError> {
                let path = [Step::Key("plant")];
                $(if kind.get_ref() == <$ty as PlantKind<$channels>>::KIND {
                    let what = <$ty as PlantKind<$channels>>::WHAT;
                    let keys = table_at::<<$ty as PlantKind<$channels>>::Keys>(cx, &path, what)?;
                    let plant = <$ty as PlantKind<$channels>>::from_keys(&keys, cx)?;
                    let unit = <$ty as PlantKind<$channels>>::unit(&keys, cx)?;
                    return Ok((Plant::$variant(plant), unit));
                })*
                Err(unknown_kind(cx, kind, "plant.kind", Plant::KINDS))
            }
        }
    };
}

plants! {
    /// One second-order channel.
    SecondOrder(SecondOrder, 1);
    /// The two-link arm: two channels (joints); the disturbance of each
    /// channel is a torque added to the joint's input torque.
    TwoLinkArm(TwoLinkArm, 2);
}

impl Plant {
    /// Length of the state `[q…, q̇…]`.
    pub fn state_len(&self) -> usize {
        2 * self.channels()
    }
}
