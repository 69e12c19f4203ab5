//! The controller's configuration: every gain of docs/model.md §7, the nominal plant
//! model, the estimator and filter configurations, the sample period and
//! the safeguards. This is the paper's law only; the options beyond the
//! paper ([`crate::LawOptions`]) are passed separately
//! ([`crate::Diarc::with_options`]), by [`crate::extended`].

use crate::antiwindup::AntiWindup;
use crate::coupling::Coupling;
use crate::error::{check, Error};
use crate::fault::{FaultPolicy, MeasurementLimits};
use crate::supervisor::SupervisorConfig;
use nalgebra::{RealField, SVector, Vector1, Vector3};
use pneu_model::{convert as c, PlantModel};
use rlse::{FilterConfig, RegressorFilter, RlsConfig};

/// Configuration of the DIARC synchronization controller (docs/model.md §3, 4, 5, 7).
///
/// Per-axis gains are vectors (the paper's diagonal matrices). Validate with
/// [`DiarcConfig::validate`]; [`crate::Diarc::new`] does it for you.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct DiarcConfig<T: RealField + Copy, const N: usize> {
    /// Coupling gain beta (Eq. 14), `>= 0`; 0 removes the integral coupling
    /// of `E` and `Ed`.
    pub beta: SVector<T, N>,
    /// Lambda (Eq. 15), 1/s, `> 0`: `r = Ed + Lambda E`.
    pub lambda: SVector<T, N>,
    /// K_sigma (Eq. 19), N/m, `>= 0`: the synchronization feedback
    /// `-K_sigma T^T sigma` of p_Lda1 (paper: K_c).
    pub k_sigma: SVector<T, N>,
    /// K_p (Eq. 19, E7), N s/m, `> 0`: `p_Lds1 = -K_p r / A`.
    pub k_p: SVector<T, N>,
    /// K_q (Eq. 33), 1/s, `> 0`: the pressure-loop feedback `-K_q e_p`.
    pub k_q: SVector<T, N>,
    /// h1 (Eq. 28), `>= 0`: bound of the Step-1 uncertainty.
    pub h1: SVector<T, N>,
    /// eta1 (Eq. 28), `> 0`: `p_Lds2 = -(h1^2 / (4 eta1)) r / A`.
    pub eta1: SVector<T, N>,
    /// h2 (Eq. 37), `>= 0`: bound of the Step-2 uncertainty.
    pub h2: SVector<T, N>,
    /// eta2 (Eq. 37), `> 0`: the robust term `-(h2^2 / (4 eta2)) e_p`.
    pub eta2: SVector<T, N>,
    /// gamma_c1 (Eq. 24), `> 0`: adaptation rate of dc1_hat.
    pub gamma_c1: SVector<T, N>,
    /// dc1M (Eq. 24), N, `> 0`: bound of |dc1_hat|.
    pub dc1_max: SVector<T, N>,
    /// gamma_c2 (Eq. 40), `> 0`: adaptation rate of dc2_hat.
    pub gamma_c2: SVector<T, N>,
    /// dc2M (Eq. 40), Pa/s, `> 0`: bound of |dc2_hat|.
    pub dc2_max: SVector<T, N>,
    /// The synchronization transform T (default: the ring form).
    pub coupling: Coupling<T, N>,
    /// The controller's nominal plant: mass M, geometry (A, volumes), gas,
    /// heat transfer, polytropic exponent, valve table.
    pub model: PlantModel<T>,
    /// Estimator of theta1 = [b, A_f, -F_L + f_n] (same for every axis). Its
    /// `ts` is replaced by [`DiarcConfig::ts`].
    pub theta1: RlsConfig<T, 3>,
    /// Estimator of theta2 = d_n (same for every axis). Its `ts` is replaced
    /// by [`DiarcConfig::ts`].
    pub theta2: RlsConfig<T, 1>,
    /// The regressor filter H_f (Eq. 46).
    pub filter: FilterConfig<T>,
    /// Sample period Ts, s (default 1e-3). The discretizations of Z, dc1,
    /// dc2, the estimators and the filter use it.
    pub ts: T,
    /// Plausibility limits of the measurement (see [`crate::fault`]).
    pub limits: MeasurementLimits<T>,
    /// The command of a fault period and how the controller resumes (see
    /// [`crate::fault`]).
    pub fault_policy: FaultPolicy<T, N>,
    /// Conditional integration of Z, dc1, dc2 (see [`crate::antiwindup`]).
    pub anti_windup: AntiWindup<T, N>,
    /// The synchronization supervisor of
    /// [`crate::Controller::update_tracking`] (see [`crate::supervisor`]).
    pub supervisor: SupervisorConfig<T>,
}

impl<T: RealField + Copy, const N: usize> DiarcConfig<T, N> {
    /// The paper's values (docs/model.md §7): beta 0.3, Lambda 100, K_sigma 45,
    /// K_p 30 (axis 1) / 40 (axis 2), alternating for N > 2 (30 on axes
    /// 1, 3, 5, ..., 40 on axes 2, 4, 6, ...: the gains do not follow the
    /// rig's per-axis table, they are the paper's two values), K_q 400,
    /// h1 100, eta1 4, gamma_c1 150, dc1M 10, h2 400, eta2 10, gamma_c2 10,
    /// dc2M 10; Gamma1(0) = diag(100), Gamma2(0) = 10, alpha 0.1, nu 0.1,
    /// thetadot1_M = [10, 10, 10], thetadot2_M = 5, rho1_M 1000, rho2_M 100,
    /// theta1 in [0, 0, -100]..[300, 250, 100] from [100, 80, 0], theta2 in
    /// [-100, 100] from 0; the filter p_f 50, w_f 100, zeta 1; Ts = 1 ms.
    ///
    /// Reliability defaults (not in the paper): [`MeasurementLimits::paper`],
    /// the valve centre as the safe command with automatic resume,
    /// [`AntiWindup::paper`] and [`SupervisorConfig::paper`].
    pub fn paper() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        let ts: T = c(1e-3);
        Self {
            beta: v(0.3),
            lambda: v(100.0),
            k_sigma: v(45.0),
            k_p: SVector::from_fn(|i, _| c(if i % 2 == 0 { 30.0 } else { 40.0 })),
            k_q: v(400.0),
            h1: v(100.0),
            eta1: v(4.0),
            h2: v(400.0),
            eta2: v(10.0),
            gamma_c1: v(150.0),
            dc1_max: v(10.0),
            gamma_c2: v(10.0),
            dc2_max: v(10.0),
            coupling: Coupling::ring(),
            model: PlantModel::paper(),
            theta1: RlsConfig {
                gamma0: Vector3::repeat(c(100.0)),
                forgetting: c(0.1),
                normalization: c(0.1),
                rate_limit: Vector3::repeat(c(10.0)),
                covariance_bound: c(1000.0),
                theta_min: Vector3::new(T::zero(), T::zero(), c(-100.0)),
                theta_max: Vector3::new(c(300.0), c(250.0), c(100.0)),
                theta0: Vector3::new(c(100.0), c(80.0), T::zero()),
                ts,
            },
            theta2: RlsConfig {
                gamma0: Vector1::new(c(10.0)),
                forgetting: c(0.1),
                normalization: c(0.1),
                rate_limit: Vector1::new(c(5.0)),
                covariance_bound: c(100.0),
                theta_min: Vector1::new(c(-100.0)),
                theta_max: Vector1::new(c(100.0)),
                theta0: Vector1::new(T::zero()),
                ts,
            },
            filter: FilterConfig::paper(),
            ts,
            limits: MeasurementLimits::paper(),
            fault_policy: FaultPolicy::centred(PlantModel::<T>::paper().valve.centre),
            anti_windup: AntiWindup::paper(),
            supervisor: SupervisorConfig::paper(),
        }
    }

    /// This configuration with the paper's behaviour only: no anti-windup
    /// (Z unbounded), no supervisor holds, only finiteness checks of the
    /// measurement. Fault periods still command the safe command.
    pub fn without_safeguards(mut self) -> Self {
        self.limits = MeasurementLimits::finite_only();
        self.anti_windup = AntiWindup::disabled();
        self.supervisor = SupervisorConfig::disabled();
        self
    }

    /// The "no cross-coupling" baseline (docs/model.md §6 (a)): this configuration
    /// with beta = 0 **and** K_sigma = 0.
    ///
    /// beta = 0 alone removes the integral coupling from `E` and `Ed`, but
    /// p_Lda1 (Eq. 19) still contains `-K_sigma T^T sigma`, which couples the
    /// axes whatever beta is. With both at zero each axis is exactly a
    /// single-axis DIARC controller.
    pub fn uncoupled(mut self) -> Self {
        self.beta = SVector::zeros();
        self.k_sigma = SVector::zeros();
        self
    }

    /// This configuration with sample period `ts` (s).
    pub fn with_ts(mut self, ts: T) -> Self {
        self.ts = ts;
        self.theta1.ts = ts;
        self.theta2.ts = ts;
        self
    }

    /// The estimator configurations with the controller's `ts`.
    pub(crate) fn estimator_configs(&self) -> (RlsConfig<T, 3>, RlsConfig<T, 1>) {
        let mut a = self.theta1;
        let mut b = self.theta2;
        a.ts = self.ts;
        b.ts = self.ts;
        (a, b)
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.ts, "ts")?;
        check::all_non_negative(&self.beta, "beta")?;
        check::all_positive(&self.lambda, "lambda")?;
        check::all_non_negative(&self.k_sigma, "k_sigma")?;
        check::all_positive(&self.k_p, "k_p")?;
        check::all_positive(&self.k_q, "k_q")?;
        check::all_non_negative(&self.h1, "h1")?;
        check::all_positive(&self.eta1, "eta1")?;
        check::all_non_negative(&self.h2, "h2")?;
        check::all_positive(&self.eta2, "eta2")?;
        check::all_positive(&self.gamma_c1, "gamma_c1")?;
        check::all_positive(&self.dc1_max, "dc1_max")?;
        check::all_positive(&self.gamma_c2, "gamma_c2")?;
        check::all_positive(&self.dc2_max, "dc2_max")?;
        // Derived gains must be finite too (e.g. h1 = 1e200).
        for i in 0..N {
            let four: T = c(4.0);
            check::finite(self.h1[i] * self.h1[i] / (four * self.eta1[i]), "h1")?;
            check::finite(self.h2[i] * self.h2[i] / (four * self.eta2[i]), "h2")?;
        }
        self.coupling.validate()?;
        self.model.validate().map_err(Error::Model)?;
        let (t1, t2) = self.estimator_configs();
        t1.validate().map_err(|error| Error::Estimator {
            config: "theta1",
            error,
        })?;
        t2.validate().map_err(|error| Error::Estimator {
            config: "theta2",
            error,
        })?;
        RegressorFilter::new(self.filter, self.ts).map_err(|error| Error::Estimator {
            config: "filter",
            error,
        })?;
        self.limits.validate()?;
        let valve = &self.model.valve;
        for u in self.fault_policy.safe_command.iter() {
            if !(u.is_finite() && *u >= valve.command_min && *u <= valve.command_max) {
                return Err(Error::OutOfRange("safe_command"));
            }
        }
        self.anti_windup.validate()?;
        self.supervisor.validate()?;
        Ok(())
    }
}

impl<T: RealField + Copy, const N: usize> Default for DiarcConfig<T, N> {
    fn default() -> Self {
        Self::paper()
    }
}
