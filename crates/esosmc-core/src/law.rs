//! The interface every control law of this crate shares: its two faces, in the
//! spirit of quartiq idsp's `SplitProcess` (the configuration, validated once
//! and shared, kept apart from the state of each channel).
//!
//! * The continuous-time face, [`ControlLaw::output`] and
//!   [`ControlLaw::derivative`], for a simulator that integrates the law's
//!   states together with the plant:
//!
//!   ```text
//!   terms(t) = output(state(t), y(t), r(t))
//!   state'(t) = derivative(state(t), terms(t), u_applied(t))
//!   ```
//!
//! * The discrete-time face, [`ControlLaw::update`] (output, then one step) and
//!   [`ControlLaw::advance`] (the step alone, with the input really applied),
//!   for deployment at a sample period `dt`. The step is explicit (forward)
//!   Euler of the continuous face, [`euler_step`]:
//!
//!   ```text
//!   terms_k   = output(state_k, y_k, r_k)
//!   state_k+1 = state_k + dt · derivative(state_k, terms_k, u_k)
//!   ```
//!
//!   The output at sample k depends on `y_k` and on states computed from
//!   samples before k only: there is no algebraic loop.
//!
//! Each law has its own [`ControlLaw::State`] (a [`StateVector`]) and its own
//! [`ControlLaw::Terms`] (a [`LawTerms`]): what one evaluation computed, not
//! only the control input.

use crate::{Fault, Float};

/// The reference at one instant: `r`, `ṙ`, `r̈`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference<T> {
    /// Desired position `r`.
    pub r: T,
    /// Desired velocity `ṙ`.
    pub dr: T,
    /// Desired acceleration `r̈`.
    pub ddr: T,
}

impl<T: Float> Reference<T> {
    /// A constant set-point (`ṙ = r̈ = 0`).
    pub fn constant(r: T) -> Self {
        Reference {
            r,
            dr: T::zero(),
            ddr: T::zero(),
        }
    }

    /// True when `r`, `ṙ` and `r̈` are all finite.
    pub fn is_finite(&self) -> bool {
        crate::all_finite([self.r, self.dr, self.ddr])
    }
}

/// The state of one channel of a law, as a vector: what the shared Euler step
/// ([`euler_step`]) needs.
pub trait StateVector<T: Float>: Copy {
    /// The state whose every component is `f(a, b)`, `a` and `b` the same
    /// component of `self` and `other`.
    fn zip_map(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self;

    /// True when every component is finite.
    fn is_finite(&self) -> bool;
}

/// What one evaluation of a law computed.
pub trait LawTerms<T: Float>: Copy {
    /// The control input the law asks for (before any actuator limit).
    fn u(&self) -> T;

    /// True when every computed term is finite.
    fn is_finite(&self) -> bool;
}

/// One explicit (forward) Euler step of period `dt`,
/// `state + dt · rate`, computed component by component; refused with
/// [`Fault::Overflow`] when the result is not finite.
#[inline]
pub fn euler_step<T: Float, S: StateVector<T>>(state: &S, rate: &S, dt: T) -> Result<S, Fault> {
    finite(state.zip_map(rate, |x, dx| x + dt * dx))
}

/// A control law of a second-order channel: a validated configuration, with
/// the continuous-time and discrete-time faces described in the
/// [module documentation](self).
pub trait ControlLaw<T: Float> {
    /// The state of one channel (observer estimates, integrators, filters).
    type State: StateVector<T>;
    /// What one evaluation computes.
    type Terms: LawTerms<T>;

    /// The law's output for state `state`, measurement `y` and reference
    /// `reference`. Pure: the state is not changed.
    fn output(&self, state: &Self::State, y: T, reference: &Reference<T>) -> Self::Terms;

    /// Continuous-time face: the time derivative of the state, given the terms
    /// of [`Self::output`] at the same instant and the input `u_applied`
    /// actually applied to the plant (equal to [`LawTerms::u`] unless an
    /// actuator limits it).
    fn derivative(&self, state: &Self::State, terms: &Self::Terms, u_applied: T) -> Self::State;

    /// The state a channel starts in when it is initialised from its first
    /// measurement `y` and the reference at that instant, rather than at
    /// zero: an observer's position estimate at `y` (its velocity and
    /// extended-state estimates zero), a derivative filter at the first
    /// error, every integral zero. With it the first output does not answer a
    /// jump from zero to `y` that the plant never made.
    ///
    /// # Faults
    ///
    /// A non-finite `y` ([`Fault::NonFiniteMeasurement`]) or reference
    /// ([`Fault::NonFiniteReference`]).
    fn measured_start(&self, y: T, reference: &Reference<T>) -> Result<Self::State, Fault>;

    /// Discrete-time face, for deployment at sample period `dt`: the output
    /// from the current state and the measurement, then one
    /// [`Self::advance`] with the computed input applied.
    ///
    /// # Faults
    ///
    /// A non-finite `y` ([`Fault::NonFiniteMeasurement`]) or reference
    /// ([`Fault::NonFiniteReference`]), then any fault of [`Self::advance`].
    /// On `Err` the state is left exactly as it was: the caller keeps
    /// applying its last output (hold) or goes to a safe state. On `Ok`, every
    /// returned term and the new state are finite.
    #[inline]
    fn update(
        &self,
        state: &mut Self::State,
        y: T,
        reference: &Reference<T>,
        dt: T,
    ) -> Result<Self::Terms, Fault> {
        if !y.is_finite() {
            return Err(Fault::NonFiniteMeasurement);
        }
        if !reference.is_finite() {
            return Err(Fault::NonFiniteReference);
        }
        let terms = self.output(state, y, reference);
        self.advance(state, &terms, terms.u(), dt)?;
        Ok(terms)
    }

    /// The second half of [`Self::update`], for callers whose actuator limits
    /// the input: one forward-Euler step ([`euler_step`]) of period `dt` of
    /// [`Self::derivative`] with the input `u_applied` really applied.
    ///
    /// # Faults
    ///
    /// In this order: `dt` not finite and positive
    /// ([`Fault::InvalidPeriod`]), a term not finite ([`Fault::Overflow`]),
    /// `u_applied` not finite ([`Fault::NonFiniteInput`]), a new state that
    /// would not be finite ([`Fault::Overflow`]). The state is unchanged on
    /// `Err`.
    #[inline]
    fn advance(
        &self,
        state: &mut Self::State,
        terms: &Self::Terms,
        u_applied: T,
        dt: T,
    ) -> Result<(), Fault> {
        if !(dt.is_finite() && dt > T::zero()) {
            return Err(Fault::InvalidPeriod);
        }
        check_input(terms, u_applied)?;
        let rate = self.derivative(state, terms, u_applied);
        *state = euler_step(state, &rate, dt)?;
        Ok(())
    }
}

/// The checks of a step before it computes, after the period's: finite terms
/// ([`Fault::Overflow`]: so an `update` whose output overflowed says so), then
/// a finite applied input ([`Fault::NonFiniteInput`]).
#[inline]
pub(crate) fn check_input<T: Float>(terms: &impl LawTerms<T>, u_applied: T) -> Result<(), Fault> {
    if !terms.is_finite() {
        Err(Fault::Overflow)
    } else if !u_applied.is_finite() {
        Err(Fault::NonFiniteInput)
    } else {
        Ok(())
    }
}

/// The checks of an exact (zero-order-hold) observer step: a finite
/// measurement ([`Fault::NonFiniteMeasurement`]), then those of
/// [`check_input`].
#[inline]
pub(crate) fn check_zoh_step<T: Float>(
    terms: &impl LawTerms<T>,
    y: T,
    u_applied: T,
) -> Result<(), Fault> {
    if !y.is_finite() {
        return Err(Fault::NonFiniteMeasurement);
    }
    check_input(terms, u_applied)
}

/// The checks of [`ControlLaw::measured_start`]: a finite measurement, then
/// a finite reference.
#[inline]
pub(crate) fn check_start<T: Float>(y: T, reference: &Reference<T>) -> Result<(), Fault> {
    if !y.is_finite() {
        Err(Fault::NonFiniteMeasurement)
    } else if !reference.is_finite() {
        Err(Fault::NonFiniteReference)
    } else {
        Ok(())
    }
}

/// `next` when it is finite, else [`Fault::Overflow`].
#[inline]
pub(crate) fn finite<T: Float, S: StateVector<T>>(next: S) -> Result<S, Fault> {
    if next.is_finite() {
        Ok(next)
    } else {
        Err(Fault::Overflow)
    }
}
