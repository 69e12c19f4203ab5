//! Parameter estimation per axis (paper Eqs. 44-54, docs/model.md §5): the H_f
//! filtered regressions and two [`rlse::Rls`] estimators.
//!
//! The model (docs/model.md §5.1), per axis:
//!
//! ```text
//! y1 = M xdd - A pL        = phi1^T theta1,  phi1 = [-xd, -S_f(xd), 1]
//! y2 = pLdot - q_L - F_p   = phi2^T theta2,  phi2 = 1
//! ```
//!
//! Neither xdd nor pLdot is measured. Both sides go through the same
//! relative-degree-3 filter H_f ([`rlse::RegressorFilter`]); five filter
//! channels per axis realize everything without numerical differentiation:
//!
//! | channel | input | used as |
//! |---|---|---|
//! | `x` | x | `H_f[-xd] = -d1`, `H_f[M xdd] = M d2` |
//! | `p_load` | pL | `H_f[A pL] = A value`, `H_f[pLdot] = d1` |
//! | `friction` | S_f(xd) | `H_f[-S_f(xd)] = -value` |
//! | `one` | 1 | `H_f[1] = value` (exactly 1 from the rest start) |
//! | `flow` | q_L + F_p | `H_f[q_L + F_p] = value` |
//!
//! so `phi1_f = [-x.d1, -friction.value, one.value]`,
//! `y1_f = M x.d2 - A p_load.value`, `phi2_f = [one.value]`,
//! `y2_f = p_load.d1 - flow.value`.
//!
//! **Start.** On the first measurement every channel is put at rest for its
//! current input ([`rlse::FilterState::at_rest`]: value = input, filtered
//! derivatives 0, an exact fixed point of the filter), so there is no start
//! transient from a zero filter state that would look like a huge
//! acceleration. A rig at rest is exactly that state.
//!
//! **Bad data.** A non-finite input is never fed to a filter; the estimators
//! hold (estimate kept, rate 0). If a filter state overflows anyway, all
//! channels restart at rest.

use nalgebra::{RealField, Vector1, Vector3};
use rlse::{FilterState, RegressorFilter, Rls};

/// What the estimator of one axis is fed in one period.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EstimatorInput<T> {
    /// Position x, m.
    pub x: T,
    /// Velocity xd, m/s.
    pub xdot: T,
    /// S_f(xd), the smooth Coulomb shape of the regressor (computed once
    /// per period by the controller; [`pneu_model::smooth_sign`]).
    pub coulomb_shape: T,
    /// Load pressure pL = pa - pb, Pa.
    pub p_load: T,
    /// The known part of the load-pressure rate, q_L + F_p, Pa/s (q_L from
    /// the command applied in the previous period, see the crate docs).
    pub known_rate: T,
}

impl<T: RealField + Copy> EstimatorInput<T> {
    fn is_finite(&self) -> bool {
        self.x.is_finite()
            && self.xdot.is_finite()
            && self.coulomb_shape.is_finite()
            && self.p_load.is_finite()
            && self.known_rate.is_finite()
    }
}

/// The filtered regression of one period and what the estimators did with it.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EstimationReport<T> {
    /// Filtered regressor phi1_f.
    pub phi1: Vector3<T>,
    /// Filtered output y1_f = H_f\[M xdd - A pL\].
    pub y1: T,
    /// Filtered output y2_f = H_f\[pLdot - q_L - F_p\] (phi2_f = H_f\[1\]).
    pub y2: T,
    /// Prediction error eps1 = phi1_f^T theta1_hat - y1_f (None: not updated).
    pub eps1: Option<T>,
    /// Prediction error eps2 (None: not updated).
    pub eps2: Option<T>,
}

impl<T: RealField + Copy> EstimationReport<T> {
    /// A report for a period without an update.
    pub fn held() -> Self {
        Self {
            phi1: Vector3::zeros(),
            y1: T::zero(),
            y2: T::zero(),
            eps1: None,
            eps2: None,
        }
    }
}

/// Filters and estimators of one axis.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct AxisEstimator<T> {
    x: FilterState<T>,
    p_load: FilterState<T>,
    friction: FilterState<T>,
    one: FilterState<T>,
    flow: FilterState<T>,
    theta1: Rls<T, 3>,
    theta2: Rls<T, 1>,
}

impl<T: RealField + Copy> AxisEstimator<T> {
    /// Estimators from validated [`Rls`] instances; filters at zero until
    /// [`AxisEstimator::start`].
    pub fn new(theta1: Rls<T, 3>, theta2: Rls<T, 1>) -> Self {
        Self {
            x: FilterState::new(),
            p_load: FilterState::new(),
            friction: FilterState::new(),
            one: FilterState::new(),
            flow: FilterState::new(),
            theta1,
            theta2,
        }
    }

    /// Put every filter channel at rest for `input` (no start transient).
    /// A non-finite input leaves the filters as they are.
    pub fn start(&mut self, input: &EstimatorInput<T>) {
        if !input.is_finite() {
            return;
        }
        self.x = FilterState::at_rest(input.x);
        self.p_load = FilterState::at_rest(input.p_load);
        self.friction = FilterState::at_rest(input.coulomb_shape);
        self.one = FilterState::at_rest(T::one());
        self.flow = FilterState::at_rest(input.known_rate);
    }

    /// Filter one period's data and update both estimators (docs/model.md §5).
    pub fn update(
        &mut self,
        filter: &RegressorFilter<T>,
        mass: T,
        area: T,
        input: &EstimatorInput<T>,
    ) -> EstimationReport<T> {
        self.update_gated(filter, mass, area, input, T::zero())
    }

    /// [`AxisEstimator::update`], except that theta1 holds (the filters
    /// still run) while the measured or the filtered velocity is below
    /// `min_speed`: the friction regression `A_f S_f(xd)` does not describe
    /// a sticking piston, whose friction is anything within the static
    /// band. `min_speed = 0` is [`AxisEstimator::update`].
    pub fn update_gated(
        &mut self,
        filter: &RegressorFilter<T>,
        mass: T,
        area: T,
        input: &EstimatorInput<T>,
        min_speed: T,
    ) -> EstimationReport<T> {
        self.update_scheduled(filter, mass, area, input, min_speed, true)
    }

    /// [`AxisEstimator::update_gated`] on a period where the estimators
    /// update (`adapt`), or only the filters, with both estimates held
    /// (rates 0, `eps1` and `eps2` None), on a period where they do not
    /// ([`crate::LawOptions::estimation_stride`]).
    pub fn update_scheduled(
        &mut self,
        filter: &RegressorFilter<T>,
        mass: T,
        area: T,
        input: &EstimatorInput<T>,
        min_speed: T,
        adapt: bool,
    ) -> EstimationReport<T> {
        if !input.is_finite() {
            self.hold();
            return EstimationReport::held();
        }
        filter.step(&mut self.x, input.x);
        filter.step(&mut self.p_load, input.p_load);
        filter.step(&mut self.friction, input.coulomb_shape);
        // The constant channel is at rest from `start` on (`at_rest(1)`),
        // where a step is the identity bit for bit: it is only stepped
        // when it is not (never started).
        if self.one != FilterState::at_rest(T::one()) {
            filter.step(&mut self.one, T::one());
        }
        filter.step(&mut self.flow, input.known_rate);
        let ok = self.x.is_finite()
            && self.p_load.is_finite()
            && self.friction.is_finite()
            && self.one.is_finite()
            && self.flow.is_finite();
        if !ok {
            self.start(input);
            self.hold();
            return EstimationReport::held();
        }
        let phi1 = Vector3::new(-self.x.d1(), -self.friction.value(), self.one.value());
        let y1 = mass * self.x.d2() - area * self.p_load.value();
        let phi2 = Vector1::new(self.one.value());
        let y2 = self.p_load.d1() - self.flow.value();
        if !adapt {
            self.hold();
            return EstimationReport {
                phi1,
                y1,
                y2,
                eps1: None,
                eps2: None,
            };
        }
        let moving = input.xdot.abs() >= min_speed && self.x.d1().abs() >= min_speed;
        let eps1 = if moving {
            self.theta1
                .update(&phi1, y1)
                .ok()
                .map(|s| s.prediction_error)
        } else {
            self.theta1.hold();
            None
        };
        let eps2 = self
            .theta2
            .update(&phi2, y2)
            .ok()
            .map(|s| s.prediction_error);
        EstimationReport {
            phi1,
            y1,
            y2,
            eps1,
            eps2,
        }
    }

    /// Skip a period: estimates kept, rates zero, filters untouched.
    pub fn hold(&mut self) {
        self.theta1.hold();
        self.theta2.hold();
    }

    /// Back to the initial estimates; the filters restart at the next
    /// [`AxisEstimator::start`].
    pub fn reset(&mut self) {
        self.theta1.reset();
        self.theta2.reset();
        *self = Self::new(self.theta1, self.theta2);
    }

    /// theta1_hat = [b, A_f, -F_L + f_n].
    pub fn theta1(&self) -> Vector3<T> {
        *self.theta1.estimate()
    }

    /// theta2_hat = d_n.
    pub fn theta2(&self) -> T {
        self.theta2.estimate().x
    }

    /// The last applied rate thetadot1_hat (0 after a held period).
    pub fn theta1_rate(&self) -> Vector3<T> {
        *self.theta1.rate()
    }

    /// The last applied rate thetadot2_hat.
    pub fn theta2_rate(&self) -> T {
        self.theta2.rate().x
    }

    /// The theta1 estimator (covariance, configuration).
    pub fn theta1_estimator(&self) -> &Rls<T, 3> {
        &self.theta1
    }

    /// The theta2 estimator.
    pub fn theta2_estimator(&self) -> &Rls<T, 1> {
        &self.theta2
    }

    /// The filter channels `[x, p_load, friction, one, flow]`.
    pub fn filter_states(&self) -> [FilterState<T>; 5] {
        [self.x, self.p_load, self.friction, self.one, self.flow]
    }
}
