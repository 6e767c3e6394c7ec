//! A plant written as equations in the scenario (`kind = "expression"`):
//! one acceleration per channel, `q̈_i = f_i(q, q̇, z, u, d, t)`, optional
//! internal states `ż_j = g_j(…)` (a motor, a flexible mode: plants of
//! higher order than two per channel, which the observer must treat as
//! disturbance), and named parameters. The channel count is the number of
//! accelerations (`runtime` in the registry).
//!
//! ```toml
//! [plant]
//! kind = "expression"
//! acceleration = ["-g_l*sin(q1) - c*dq1 + b*u1 + d1"]
//! [plant.parameters]
//! g_l = 19.6
//! c = 0.5
//! b = 2.0
//! ```
//!
//! The language is in [`lang`]; docs/expression-plants.md describes it.

pub mod lang;

use super::{
    Jacobian, JacobianDoc, JacobianEntry, Layout, Linearisation, PlantKind, Rest, ScaleTerms,
    MAX_CHANNELS, MAX_STATE,
};
use crate::analysis::metrics::Unit;
use crate::scenario::keys::{required, Cx, SNum};
use crate::scenario::ScenarioError;
use lang::{Compiled, Dual, Func, Name, Names, ParseError, Scalar, Slot};
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Spanned;

/// A plant of equations: its compiled accelerations and internal states.
#[derive(Clone, Debug, PartialEq)]
pub struct Expression {
    /// `q̈_i = f_i`, one per channel.
    accelerations: Vec<Compiled>,
    /// `ż_j = g_j`, one per internal state.
    internal: Vec<Compiled>,
    /// The internal states' names.
    internal_names: Vec<String>,
    /// `z(0)`.
    internal_initial: Vec<f64>,
    /// The equations as written, `(state, text)`, for reports.
    equations: Vec<(String, String)>,
}

/// The keys of an expression `[plant]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keys {
    kind: Spanned<String>,
    acceleration: Option<Spanned<Vec<Spanned<String>>>>,
    parameters: Option<BTreeMap<Spanned<String>, SNum>>,
    internal: Option<Vec<Spanned<RawInternal>>>,
    unit: Option<Spanned<String>>,
}

/// One `[[plant.internal]]` table: an internal state.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInternal {
    name: Spanned<String>,
    derivative: Spanned<String>,
    initial: Option<SNum>,
}

const WHAT: &str = "an expression plant";

/// The variables' names of a plant of `n` channels with internal states
/// `internal`, and its parameters.
struct Scope<'a> {
    n: usize,
    internal: &'a [String],
    parameters: &'a BTreeMap<String, f64>,
}

impl Scope<'_> {
    fn resolve(&self, name: &str) -> Option<Name> {
        let n = self.n;
        let index = |prefix: &str| -> Option<u16> {
            let digits = name.strip_prefix(prefix)?;
            if digits.starts_with('0') {
                return None;
            }
            let i: usize = digits.parse().ok()?;
            (1..=n).contains(&i).then(|| (i - 1) as u16)
        };
        if name == "t" {
            return Some(Name::Slot(Slot::Time));
        }
        if let Some(i) = index("dq") {
            return Some(Name::Slot(Slot::State(n as u16 + i)));
        }
        if let Some(i) = index("q") {
            return Some(Name::Slot(Slot::State(i)));
        }
        if let Some(i) = index("u") {
            return Some(Name::Slot(Slot::Input(i)));
        }
        if let Some(i) = index("d") {
            return Some(Name::Slot(Slot::Disturbance(i)));
        }
        if let Some(j) = self.internal.iter().position(|z| z == name) {
            return Some(Name::Slot(Slot::State((2 * n + j) as u16)));
        }
        self.parameters.get(name).map(|v| Name::Constant(*v))
    }

    fn listed(&self) -> String {
        let n = self.n;
        let range = |p: &str| {
            if n == 1 {
                format!("{p}1")
            } else {
                format!("{p}1..{p}{n}")
            }
        };
        let mut out = vec![range("q"), range("dq"), range("u"), range("d"), "t".into()];
        out.extend(self.internal.iter().cloned());
        out.extend(self.parameters.keys().cloned());
        out.join(", ")
    }
}

/// True when `name` is reserved: a variable of some channel, `t` or a
/// function.
fn reserved(name: &str) -> bool {
    let numbered = |p: &str| {
        name.strip_prefix(p)
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    name == "t"
        || ["q", "dq", "u", "d"].into_iter().any(numbered)
        || Func::ALL.iter().any(|f| f.name() == name)
}

/// A name usable for a parameter or an internal state.
fn check_name(cx: &Cx, name: &Spanned<String>, key: &str) -> Result<(), ScenarioError> {
    let s = name.get_ref();
    let mut chars = s.chars();
    let ident = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ident {
        return Err(cx.err(
            name.span(),
            key,
            format!("`{s}` is not a name (letters, digits and `_`, not starting with a digit)"),
        ));
    }
    if reserved(s) {
        return Err(cx.err(
            name.span(),
            key,
            format!("`{s}` is reserved (a variable or a function of the language)"),
        ));
    }
    Ok(())
}

/// The error of a refused expression at `span` (a TOML string): on the line
/// and column of the bad token when the string is written without escapes,
/// else at the string with the token's place in the expression.
fn expression_error(cx: &Cx, span: Range<usize>, key: &str, e: &ParseError) -> ScenarioError {
    let raw = cx.text.get(span.clone()).unwrap_or_default();
    let plain = (raw.starts_with('"') && !raw.starts_with("\"\"\"") && !raw.contains('\\'))
        || (raw.starts_with('\'') && !raw.starts_with("'''"));
    let at = span.start + 1 + e.offset;
    if plain && at < span.end && cx.text.is_char_boundary(at) {
        let line_start = cx.text[..at].rfind('\n').map_or(0, |i| i + 1);
        let column = cx.text[line_start..at].chars().count() + 1;
        cx.err(at..at, key, format!("column {column}: {}", e.message))
    } else {
        cx.err(
            span,
            key,
            format!("at byte {} of the expression: {}", e.offset + 1, e.message),
        )
    }
}

/// Compiles the expression `text` at `span` of key `key` in `scope`.
fn compile(
    cx: &Cx,
    scope: &Scope,
    text: &Spanned<String>,
    key: &str,
) -> Result<Compiled, ScenarioError> {
    let listed = scope.listed();
    let resolve = |name: &str| scope.resolve(name);
    let names = Names {
        resolve: &resolve,
        listed: &listed,
    };
    Compiled::new(text.get_ref(), &names).map_err(|e| expression_error(cx, text.span(), key, &e))
}

/// The validated parameters: names, then values.
fn parameters(cx: &Cx, keys: &Keys) -> Result<BTreeMap<String, f64>, ScenarioError> {
    let mut out = BTreeMap::new();
    for (name, value) in keys.parameters.iter().flatten() {
        check_name(cx, name, &format!("plant.parameters.{}", name.get_ref()))?;
        out.insert(name.get_ref().clone(), value.get_ref().0);
    }
    Ok(out)
}

impl Expression {
    /// The validated internal states: names and initial values.
    fn internal_states(
        cx: &Cx,
        keys: &Keys,
        parameters: &BTreeMap<String, f64>,
    ) -> Result<(Vec<String>, Vec<f64>), ScenarioError> {
        let (mut names, mut initial) = (Vec::new(), Vec::new());
        for (j, raw) in keys.internal.iter().flatten().enumerate() {
            let r = raw.get_ref();
            let key = format!("plant.internal[{j}].name");
            check_name(cx, &r.name, &key)?;
            let name = r.name.get_ref();
            if names.contains(name) || parameters.contains_key(name) {
                let msg = format!("`{name}` is already a parameter or an internal state");
                return Err(cx.err(r.name.span(), key, msg));
            }
            names.push(name.clone());
            initial.push(r.initial.as_ref().map_or(0.0, |v| v.get_ref().0));
        }
        Ok((names, initial))
    }

    /// Its accelerations, at least one and at most [`MAX_CHANNELS`].
    fn acceleration_texts<'k>(
        cx: &Cx,
        keys: &'k Keys,
    ) -> Result<&'k [Spanned<String>], ScenarioError> {
        let list = required(
            cx,
            &keys.acceleration,
            keys.kind.span(),
            "plant.acceleration",
            WHAT,
        )?;
        let n = list.get_ref().len();
        if n == 0 || n > MAX_CHANNELS {
            return Err(cx.err(
                list.span(),
                "plant.acceleration",
                format!("give one expression per channel, 1 to {MAX_CHANNELS}; found {n}"),
            ));
        }
        Ok(list.get_ref())
    }

    /// The value of every acceleration and internal derivative at `x`, `u`,
    /// `d = 0`, `t = 0`, on dual numbers.
    fn residual(&self, x: &[Dual], u: &[Dual]) -> Vec<Dual> {
        let d = vec![Dual::ZERO; self.accelerations.len()];
        let t = Dual::new(0.0, 0.0);
        self.accelerations
            .iter()
            .chain(&self.internal)
            .map(|c| c.eval(x, u, &d, t))
            .collect()
    }

    /// The Jacobian of `[q̈, ż]` (rows) with respect to the state, the inputs
    /// and the disturbances (columns `[x (2n + k), u (n), d (n)]`) at `x`,
    /// `u`, `d = 0`, `t = 0`: one dual-number evaluation per column.
    fn jacobian(&self, x: &[f64], u: &[f64]) -> DMatrix<f64> {
        let (n, len) = (self.accelerations.len(), x.len());
        let rows = n + self.internal.len();
        let mut jac = DMatrix::zeros(rows, len + 2 * n);
        for col in 0..len + 2 * n {
            let seed = |v: f64, i: usize| Dual::new(v, if i == col { 1.0 } else { 0.0 });
            let xs: Vec<Dual> = x.iter().enumerate().map(|(i, &v)| seed(v, i)).collect();
            let us: Vec<Dual> = u
                .iter()
                .enumerate()
                .map(|(i, &v)| seed(v, len + i))
                .collect();
            let ds: Vec<Dual> = (0..n).map(|i| seed(0.0, len + n + i)).collect();
            let t = Dual::new(0.0, 0.0);
            for (row, c) in self.accelerations.iter().chain(&self.internal).enumerate() {
                jac[(row, col)] = c.eval(&xs, &us, &ds, t).d;
            }
        }
        jac
    }

    /// The state `[q, 0, z]`.
    fn rest_state(&self, q: &[f64], z: &[f64]) -> Vec<f64> {
        let mut x = q.to_vec();
        x.extend(std::iter::repeat_n(0.0, q.len()));
        x.extend_from_slice(z);
        x
    }
}

/// Most Newton iterations of [`Expression::rest`].
const REST_ITERATIONS: usize = 50;

impl PlantKind for Expression {
    const KIND: &'static str = "expression";
    const WHAT: &'static str = WHAT;
    type Keys = Keys;

    fn from_keys(keys: &Keys, cx: &Cx) -> Result<Self, ScenarioError> {
        let texts = Self::acceleration_texts(cx, keys)?;
        let parameters = parameters(cx, keys)?;
        let (internal_names, internal_initial) = Self::internal_states(cx, keys, &parameters)?;
        let n = texts.len();
        let layout = Layout {
            channels: n,
            internal: internal_names.len(),
        };
        if layout.loop_len() > MAX_STATE {
            let span = keys
                .internal
                .as_ref()
                .and_then(|v| v.last())
                .map(|r| r.span());
            return Err(cx.err(
                span.unwrap_or(keys.kind.span()),
                "plant.internal",
                format!(
                    "too many states: 6 per channel and one per internal state must be at most \
                     {MAX_STATE}, found {}",
                    layout.loop_len()
                ),
            ));
        }
        let scope = Scope {
            n,
            internal: &internal_names,
            parameters: &parameters,
        };
        let mut equations = Vec::new();
        let mut accelerations = Vec::new();
        for (i, text) in texts.iter().enumerate() {
            accelerations.push(compile(
                cx,
                &scope,
                text,
                &format!("plant.acceleration[{i}]"),
            )?);
            equations.push((format!("q{}''", i + 1), text.get_ref().clone()));
        }
        let mut internal = Vec::new();
        for (j, raw) in keys.internal.iter().flatten().enumerate() {
            let key = format!("plant.internal[{j}].derivative");
            internal.push(compile(cx, &scope, &raw.get_ref().derivative, &key)?);
            let text = raw.get_ref().derivative.get_ref().clone();
            equations.push((format!("{}'", internal_names[j]), text));
        }
        Ok(Expression {
            accelerations,
            internal,
            internal_names,
            internal_initial,
            equations,
        })
    }

    /// `plant.unit`: `rad` (the default) or `m`.
    fn unit(keys: &Keys, cx: &Cx) -> Result<Unit, ScenarioError> {
        super::rad_or_m(&keys.unit, cx)
    }

    fn layout(&self) -> Layout {
        Layout {
            channels: self.accelerations.len(),
            internal: self.internal.len(),
        }
    }

    #[inline(always)]
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
        for (o, c) in out
            .iter_mut()
            .zip(self.accelerations.iter().chain(&self.internal))
        {
            *o = c.eval(x, u, d, t);
        }
    }

    fn initial_internal(&self, out: &mut [f64]) {
        for (o, z) in out.iter_mut().zip(&self.internal_initial) {
            *o = *z;
        }
    }

    fn channel_name(&self, ch: usize) -> String {
        format!("q{}", ch + 1)
    }

    fn state_names(&self) -> Vec<String> {
        let n = self.accelerations.len();
        let mut out: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
        out.extend((1..=n).map(|i| format!("dq{i}")));
        out.extend(self.internal_names.iter().cloned());
        out
    }

    /// Newton's method on `[q̈, ż](q*, 0, z, u, 0, 0) = 0` for `(u, z)`, from
    /// `u = 0` and `z = z(0)`, its Jacobian exact (dual numbers); `None` when
    /// it is singular or the iteration does not converge.
    fn rest(&self, q: &[f64]) -> Option<Rest> {
        let (n, k) = (self.accelerations.len(), self.internal.len());
        let mut u = vec![0.0; n];
        let mut z = self.internal_initial.clone();
        for _ in 0..REST_ITERATIONS {
            let x = self.rest_state(q, &z);
            let xd: Vec<Dual> = x.iter().map(|&v| Dual::new(v, 0.0)).collect();
            let ud: Vec<Dual> = u.iter().map(|&v| Dual::new(v, 0.0)).collect();
            let f: Vec<f64> = self.residual(&xd, &ud).iter().map(|r| r.v).collect();
            let size = f.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if !size.is_finite() {
                return None;
            }
            if size <= 1e-12 {
                return Some(Rest {
                    input: u,
                    internal: z,
                });
            }
            let jac = self.jacobian(&x, &u);
            // Unknowns: u (columns 2n + k ..) and z (columns 2n ..).
            let mut m = DMatrix::zeros(n + k, n + k);
            for r in 0..n + k {
                for c in 0..n {
                    m[(r, c)] = jac[(r, 2 * n + k + c)];
                }
                for c in 0..k {
                    m[(r, n + c)] = jac[(r, 2 * n + c)];
                }
            }
            let step = m.lu().solve(&DVector::from_vec(f))?;
            for c in 0..n {
                u[c] -= step[c];
            }
            for c in 0..k {
                z[c] -= step[n + c];
            }
        }
        None
    }

    /// The Jacobian of `[q̈, ż]` by dual numbers, exact, under the rows
    /// `q̇' = q̇` of `A`.
    fn linearisation(&self, q: &[f64], rest: &Rest) -> Linearisation {
        let (n, k) = (self.accelerations.len(), self.internal.len());
        let len = 2 * n + k;
        let x = self.rest_state(q, &rest.internal);
        let jac = self.jacobian(&x, &rest.input);
        let mut a = DMatrix::zeros(len, len);
        let mut b_u = DMatrix::zeros(len, n);
        let mut b_d = DMatrix::zeros(len, n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        for r in 0..n + k {
            for c in 0..len {
                a[(n + r, c)] = jac[(r, c)];
            }
            for c in 0..n {
                b_u[(n + r, c)] = jac[(r, len + c)];
                b_d[(n + r, c)] = jac[(r, len + n + c)];
            }
        }
        Linearisation { a, b_u, b_d }
    }

    /// From the linearisation at rest at the origin (or at the state `z(0)`
    /// and no input when it has no rest there) and the accelerations without
    /// input at a few positions: the input gains `|∂q̈_i/∂u_i|`, the rate
    /// `max(√|∂q̈/∂q|, |∂q̈/∂q̇|)` over the entries, the drift `max |q̈|`.
    fn scale(&self) -> ScaleTerms {
        let n = self.accelerations.len();
        let zero = vec![0.0; n];
        let rest = self.rest(&zero).unwrap_or_else(|| Rest {
            input: zero.clone(),
            internal: self.internal_initial.clone(),
        });
        let lin = self.linearisation(&zero, &rest);
        let finite = |v: f64| if v.is_finite() { v.abs() } else { 0.0 };
        let gains: Vec<f64> = (0..n).map(|i| finite(lin.b_u[(n + i, i)])).collect();
        let (mut rate, mut drift, mut disturbance) = (0.0_f64, 0.0_f64, 0.0_f64);
        for i in n..lin.a.nrows() {
            for c in 0..lin.a.ncols() {
                let v = finite(lin.a[(i, c)]);
                rate = rate.max(if (n..2 * n).contains(&c) { v } else { v.sqrt() });
            }
            for c in 0..n {
                disturbance = disturbance.max(finite(lin.b_d[(i, c)]));
            }
        }
        for q in [
            0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
        ] {
            let x = self.rest_state(&vec![q; n], &self.internal_initial);
            let mut out = vec![0.0; n + self.internal.len()];
            self.derivative(0.0, &x, &zero, &zero, &mut out);
            drift = out[..n].iter().fold(drift, |m, v| m.max(finite(*v)));
        }
        let gain_max = gains.iter().fold(0.0_f64, |m, g| m.max(*g));
        let gain_min = gains.iter().fold(f64::INFINITY, |m, g| m.min(*g));
        ScaleTerms {
            rate,
            drift,
            gain_max,
            gain_min: if gain_min > 0.0 { gain_min } else { gain_max },
            disturbance_gain: disturbance.max(1.0),
        }
    }

    fn disturbance_units(&self) -> (&'static str, &'static str) {
        ("", " per second")
    }

    fn dynamics_formula(&self, _num: &dyn Fn(f64) -> String) -> String {
        let eqs: Vec<String> = self
            .equations
            .iter()
            .map(|(lhs, rhs)| format!("{lhs} = {rhs}"))
            .collect();
        eqs.join("; ")
    }

    /// The exact Jacobian `A`, `Bu`, `Bd` at rest at `q*`.
    fn jacobian_doc(&self, q: &[f64], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc {
        let rest = self.rest(q).unwrap_or_else(|| Rest {
            input: vec![0.0; q.len()],
            internal: self.internal_initial.clone(),
        });
        let lin = self.linearisation(q, &rest);
        let inputs: Vec<String> = rest.input.iter().map(|u| num(*u)).collect();
        JacobianDoc {
            label: format!(
                "true plant linearised at q = ({at}), q' = 0, u = ({}) (exact derivatives)",
                inputs.join(", ")
            ),
            jacobian: Jacobian(vec![
                ("a", JacobianEntry::of_matrix(&lin.a)),
                ("b_u", JacobianEntry::of_matrix(&lin.b_u)),
                ("b_d", JacobianEntry::of_matrix(&lin.b_d)),
            ]),
        }
    }
}
