//! Plants: the paper's second-order channel (eq 1) and the two-link arm
//! (section 3.2).
//!
//! Every plant has `n` channels, `k` internal states ([`Layout`]) and the
//! state layout `[q_1 … q_n, q̇_1 … q̇_n, z_1 … z_k]`: positions first, then
//! velocities, then the states no controller measures. A plant computes
//! `[q̈, ż]` from the time, the state, the inputs `u` and the disturbances `d`.
//!
//! Each kind lives in one file and implements [`PlantKind`]: its parameters,
//! its `[plant]` keys and their validation, its derivative, its channel
//! names, its linearisation and what the divergence scale needs of it. Both
//! simulation paths use that one trait through [`Plant::with`], monomorphised
//! per layout: a kind of fixed channel count gets its exact state length; a
//! kind whose scenario chooses the count (`runtime` in the registry, up to
//! [`MAX_CHANNELS`]) runs on the exact layout of one or two channels when it
//! has no internal states, else on one of the few [`STATE_BUCKETS`] lengths. A kind
//! may hold any data (`Clone`, not `Copy`). Adding a kind is one new file and
//! one line in the `plants!` list at the end of this file.

pub mod expression;
mod second_order;
mod two_link_arm;
pub mod urdf;

pub use expression::Expression;
pub use second_order::{Dynamics, SecondOrder};
pub use two_link_arm::{ArmJacobian, TwoLinkArm};
pub use urdf::Urdf;

use crate::analysis::metrics::Unit;
use crate::model::controller::LAW_STATE_LEN;
use crate::model::rigid_body::terms::RigidBodyTerms;
use crate::scenario::keys::{unknown_kind, Cx};
use crate::scenario::table::{table_at, Step};
use crate::scenario::ScenarioError;
use nalgebra::DMatrix;
use serde::de::DeserializeOwned;
use std::fmt::Debug;
use toml::Spanned;

/// The shape of a plant's state `[q_1 … q_n, q̇_1 … q̇_n, z_1 … z_k]`: `n`
/// channels (one input, one disturbance and one measured position `q_i` each)
/// and `k` internal states `z` (a motor current, a flexible mode) that no
/// controller measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// `n`, the channels.
    pub channels: usize,
    /// `k`, the internal states.
    pub internal: usize,
}

impl Layout {
    /// Length of the plant's state, `2 n + k`.
    pub const fn state_len(&self) -> usize {
        2 * self.channels + self.internal
    }

    /// Length of the continuous loop's state: the plant's and
    /// [`LAW_STATE_LEN`] per channel's law.
    pub const fn loop_len(&self) -> usize {
        self.state_len() + LAW_STATE_LEN * self.channels
    }
}

/// One kind of plant. Its channel count and internal states are either fixed
/// by the kind (its registry line names the count, and the continuous loop is
/// compiled for that exact layout) or chosen by the scenario (`runtime`: the
/// loop runs on the smallest [`STATE_BUCKETS`] length that holds it).
pub trait PlantKind: Clone + Debug + PartialEq {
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

    /// Its channels and internal states.
    fn layout(&self) -> Layout;

    /// The plant's derivative at time `t` for state `x = [q, q̇, z]` (length
    /// [`Layout::state_len`]), inputs `u` and disturbances `d` (one per
    /// channel): writes `[q̈ (n), ż (k)]` into `out` (length `n + k`).
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]);

    /// The initial internal states `z(0)` into `out` (length `k`; zero unless
    /// the kind says otherwise).
    fn initial_internal(&self, out: &mut [f64]) {
        out.fill(0.0);
    }

    /// Name of channel `ch` for messages and column headers.
    fn channel_name(&self, ch: usize) -> String;

    /// Names of the states `[q…, q̇…, z…]` of its linearisation.
    fn state_names(&self) -> Vec<String>;

    /// The rest point at positions `q*` (`q̈ = 0`, `ż = 0` at `q̇ = 0`,
    /// `d = 0`): the inputs `u*` and internal states `z*` that hold it;
    /// `None` when no input can.
    fn rest(&self, q: &[f64]) -> Option<Rest>;

    /// The Jacobian of the derivative at the rest point `(q*, 0, z*)`, `u*`.
    fn linearisation(&self, q: &[f64], rest: &Rest) -> Linearisation;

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
    fn jacobian_doc(&self, q: &[f64], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc;

    /// Its rigid-body terms `M(q)`, `C(q, q̇) q̇ + g(q)` and `g(q)` at the
    /// positions `q` and velocities `q̇` (one per channel), without friction or
    /// damping, for a kind that is a rigid-body model (`esosmc model`); `None`
    /// for any other. The terms' `acceleration` is left empty.
    fn rigid_body_terms(&self, _q: &[f64], _dq: &[f64]) -> Option<RigidBodyTerms> {
        None
    }
}

/// `plant.unit` of a kind whose channels may be angles or linear axes: `rad`
/// (the default) or `m`.
pub(crate) fn rad_or_m(unit: &Option<Spanned<String>>, cx: &Cx) -> Result<Unit, ScenarioError> {
    match unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
        None | Some(("rad", _)) => Ok(Unit::Rad),
        Some(("m", _)) => Ok(Unit::M),
        Some((other, span)) => Err(cx.err(
            span,
            "plant.unit",
            format!("expected `rad` (an angle) or `m` (a linear axis), found `{other}`"),
        )),
    }
}

/// A rest point of a plant: [`PlantKind::rest`].
#[derive(Clone, Debug, PartialEq)]
pub struct Rest {
    /// `u*`, one per channel.
    pub input: Vec<f64>,
    /// `z*`, one per internal state.
    pub internal: Vec<f64>,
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

    /// A matrix of any size, by rows.
    pub fn of_matrix(m: &DMatrix<f64>) -> Self {
        JacobianEntry::Matrix(
            (0..m.nrows())
                .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
                .collect(),
        )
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

/// The Jacobian of a plant's derivative at a rest point: `ẋ ≈ A x + Bu u +
/// Bd d` in deviations from it, `x = [q, q̇, z]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearisation {
    /// `A = ∂ẋ/∂x`, `(2n + k) × (2n + k)`.
    pub a: DMatrix<f64>,
    /// `Bu = ∂ẋ/∂u`, `(2n + k) × n`.
    pub b_u: DMatrix<f64>,
    /// `Bd = ∂ẋ/∂d`, `(2n + k) × n`.
    pub b_d: DMatrix<f64>,
}

impl Linearisation {
    /// The linearisation of a plant without internal states from the
    /// Jacobian of its accelerations, `q̈ ≈ kq q + kv q̇ + ku u + kd d`:
    /// `A = [[0, I], [kq, kv]]`, `Bu = [0; ku]`, `Bd = [0; kd]`.
    pub fn second_order<const C: usize>(
        kq: [[f64; C]; C],
        kv: [[f64; C]; C],
        ku: [[f64; C]; C],
        kd: [[f64; C]; C],
    ) -> Self {
        let mut a = DMatrix::zeros(2 * C, 2 * C);
        let mut b_u = DMatrix::zeros(2 * C, C);
        let mut b_d = DMatrix::zeros(2 * C, C);
        for i in 0..C {
            a[(i, i + C)] = 1.0;
            for k in 0..C {
                a[(i + C, k)] = kq[i][k];
                a[(i + C, k + C)] = kv[i][k];
                b_u[(i + C, k)] = ku[i][k];
                b_d[(i + C, k)] = kd[i][k];
            }
        }
        Linearisation { a, b_u, b_d }
    }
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

/// Length of the continuous loop's state for `channels` channels of a plant
/// without internal states: the plant's `[q, q̇]` and [`LAW_STATE_LEN`] per
/// channel's law.
pub const fn loop_state_len(channels: usize) -> usize {
    channels * (2 + LAW_STATE_LEN)
}

/// Most channels of a plant whose channel count the scenario chooses.
pub const MAX_CHANNELS: usize = 12;

/// The state lengths the loops of a `runtime` kind are compiled for: a loop
/// runs on the smallest that holds [`Layout::loop_len`], the entries past it
/// zero with zero derivative (so they change no result; the adaptive methods'
/// error norm is corrected for them). None equals
/// `loop_state_len(MAX_CHANNELS)`, which marks a fixed kind's exact layout.
pub const STATE_BUCKETS: [usize; 5] = [8, 16, 32, 64, 128];

/// The longest loop state of any plant.
pub const MAX_STATE: usize = STATE_BUCKETS[STATE_BUCKETS.len() - 1];

const _: () = {
    let mut i = 0;
    while i < STATE_BUCKETS.len() {
        assert!(STATE_BUCKETS[i] != loop_state_len(MAX_CHANNELS));
        i += 1;
    }
};

/// True when a loop of `C` channels and state length `N` is a fixed kind's
/// exact layout (`n = C`, no internal states: a fixed kind, or a `runtime`
/// kind of one or two channels without internal states), false for a
/// `runtime` kind's bucket (`C = MAX_CHANNELS`, `N` in [`STATE_BUCKETS`]).
pub const fn is_exact(channels: usize, len: usize) -> bool {
    len == loop_state_len(channels)
}

/// A computation on a plant of any kind, monomorphised per layout: for a kind
/// of fixed channel count, `C` its channels and `N` = [`loop_state_len`]`(C)`;
/// for a `runtime` kind, the same when it has one or two channels and no
/// internal states, else `C` = [`MAX_CHANNELS`] and `N` the bucket of
/// [`STATE_BUCKETS`] that holds its loop (see [`is_exact`]).
pub trait PlantVisitor {
    /// What the computation returns.
    type Output;
    /// Runs on plant `p`.
    fn visit<const C: usize, const N: usize, P: PlantKind>(self, p: &P) -> Self::Output;
}

/// `v` on a `runtime` kind's plant: on the exact layout of a fixed kind
/// when it has one or two channels and no internal states (so the paper's
/// plants written as equations or URDF files run the built-in plants' loops,
/// with no padding), else on the smallest bucket that holds its loop (the
/// largest if none does; scenario validation refuses that).
fn visit_runtime<V: PlantVisitor, P: PlantKind>(v: V, p: &P) -> V::Output {
    let layout = p.layout();
    match (layout.channels, layout.internal) {
        (1, 0) => return v.visit::<1, { loop_state_len(1) }, P>(p),
        (2, 0) => return v.visit::<2, { loop_state_len(2) }, P>(p),
        _ => {}
    }
    match layout.loop_len() {
        0..=8 => v.visit::<MAX_CHANNELS, 8, P>(p),
        9..=16 => v.visit::<MAX_CHANNELS, 16, P>(p),
        17..=32 => v.visit::<MAX_CHANNELS, 32, P>(p),
        33..=64 => v.visit::<MAX_CHANNELS, 64, P>(p),
        _ => v.visit::<MAX_CHANNELS, 128, P>(p),
    }
}

/// One registry line's dispatch: a fixed channel count, or `runtime`.
macro_rules! visit_kind {
    ($v:ident, $p:ident, $ty:ty, runtime) => {
        visit_runtime::<V, $ty>($v, $p)
    };
    ($v:ident, $p:ident, $ty:ty, $channels:literal) => {
        $v.visit::<$channels, { loop_state_len($channels) }, $ty>($p)
    };
}

/// The registry: one line per kind, `Variant(Type, channels)` with the
/// kind's fixed channel count or `runtime` (chosen by the scenario).
/// Generates the [`Plant`] enum, its dispatch and the list of kind names.
macro_rules! plants {
    ($($(#[$doc:meta])* $variant:ident($ty:ty, $channels:tt);)*) => {
        /// A plant of the simulator.
        #[derive(Clone, Debug, PartialEq)]
        pub enum Plant {
            $($(#[$doc])* $variant($ty),)*
        }

        impl Plant {
            /// Every kind's name (`plant.kind`).
            pub const KINDS: &'static [&'static str] = &[$(<$ty as PlantKind>::KIND),*];

            /// Runs `v` on the plant, monomorphised for its kind's layout.
            #[inline]
            pub fn with<V: PlantVisitor>(&self, v: V) -> V::Output {
                match self {
                    $(Plant::$variant(p) => visit_kind!(v, p, $ty, $channels),)*
                }
            }

            /// Its channels and internal states.
            pub fn layout(&self) -> Layout {
                match self {
                    $(Plant::$variant(p) => p.layout(),)*
                }
            }

            /// Name of channel `ch` for messages and column headers.
            pub fn channel_name(&self, ch: usize) -> String {
                match self {
                    $(Plant::$variant(p) => p.channel_name(ch),)*
                }
            }

            /// The derivative `[q̈, ż]` for state `x = [q, q̇, z]`, inputs `u`
            /// and disturbances `d` at `t` into `out` ([`PlantKind::derivative`]).
            #[inline]
            pub fn derivative(&self, t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
                match self {
                    $(Plant::$variant(p) => p.derivative(t, x, u, d, out),)*
                }
            }

            /// The internal states' initial values `z(0)` into `out`
            /// ([`PlantKind::initial_internal`]).
            pub fn initial_internal(&self, out: &mut [f64]) {
                match self {
                    $(Plant::$variant(p) => p.initial_internal(out),)*
                }
            }

            /// The rest point at `position`, `None` when no input holds it.
            pub fn rest(&self, position: &[f64]) -> Option<Rest> {
                match self {
                    $(Plant::$variant(p) => p.rest(position),)*
                }
            }

            /// The Jacobian at the rest point ([`PlantKind::linearisation`]).
            pub fn linearisation(&self, position: &[f64], rest: &Rest) -> Linearisation {
                match self {
                    $(Plant::$variant(p) => p.linearisation(position, rest),)*
                }
            }

            /// Names of the states `[q…, q̇…, z…]`.
            pub fn state_names(&self) -> Vec<String> {
                match self {
                    $(Plant::$variant(p) => p.state_names(),)*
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

            /// Its rigid-body terms, for a kind that has them
            /// ([`PlantKind::rigid_body_terms`]).
            pub fn rigid_body_terms(&self, q: &[f64], dq: &[f64]) -> Option<RigidBodyTerms> {
                match self {
                    $(Plant::$variant(p) => p.rigid_body_terms(q, dq),)*
                }
            }

            /// The kind's name (`plant.kind`).
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Plant::$variant(_) => <$ty as PlantKind>::KIND,)*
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
                    $(Plant::$variant(p) => p.jacobian_doc(position, at, num),)*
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
                $(if kind.get_ref() == <$ty as PlantKind>::KIND {
                    let what = <$ty as PlantKind>::WHAT;
                    let keys = table_at::<<$ty as PlantKind>::Keys>(cx, &path, what)?;
                    let plant = <$ty as PlantKind>::from_keys(&keys, cx)?;
                    let unit = <$ty as PlantKind>::unit(&keys, cx)?;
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
    /// A plant written as equations, its channels as many as its
    /// accelerations.
    Expression(Expression, runtime);
    /// A robot of a URDF file, one channel per movable joint.
    Urdf(Urdf, runtime);
}

impl Plant {
    /// Number of channels (inputs = measured positions).
    pub fn channels(&self) -> usize {
        self.layout().channels
    }

    /// Length of the state `[q…, q̇…, z…]`.
    pub fn state_len(&self) -> usize {
        self.layout().state_len()
    }
}
