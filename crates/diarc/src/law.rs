//! The robust control law, backstepping Steps 1-3 (paper Eqs. 12-40,
//! docs/model.md §3 and 4), as pure functions of the validated configuration
//! ([`Diarc`]) and their inputs: no state is read or written here.
//!
//! Products of diagonal gains with vectors are written `k∘v` (per axis).

use crate::controller::Diarc;
use crate::options::CompensationVelocity;
use crate::trajectory::Reference;
use nalgebra::{RealField, SVector, Vector3};

pub use crate::terms::{
    CoulombShapes, LoadFlowDemand, LoadFlowTerms, LoadPressureDemand, LoadPressureRate,
    LoadPressureTerms, SyncErrors, ValveDemand, ValveDirection,
};
use pneu_model::{smooth_sign, smooth_sign_derivative, PathCoefficients};

impl<T: RealField + Copy, const N: usize> Diarc<T, N> {
    /// The errors of docs/model.md §3 from the measured `x`, `xdot`, the integral
    /// `z` = Z of sigma and the reference.
    pub fn sync_errors(
        &self,
        x: &SVector<T, N>,
        xdot: &SVector<T, N>,
        z: &SVector<T, N>,
        reference: &Reference<T>,
    ) -> SyncErrors<T, N> {
        let c = &self.cfg;
        let e = x.add_scalar(-reference.x);
        let e_dot = xdot.add_scalar(-reference.xdot);
        let sigma = c.coupling.sync_error(&e);
        let e_c = e + c.beta.component_mul(&c.coupling.back(z));
        let e_c_dot = e_dot + c.beta.component_mul(&c.coupling.back(&sigma));
        let r = e_c_dot + c.lambda.component_mul(&e_c);
        SyncErrors {
            e,
            e_dot,
            sigma,
            e_c,
            e_c_dot,
            r,
        }
    }

    /// phi1^T theta1_hat per axis, phi1 = [-xd, -S_f(xd), 1] (E1).
    pub fn model_force(xdot: &SVector<T, N>, theta1: &[Vector3<T>; N]) -> SVector<T, N> {
        Self::shaped_model_force(xdot, &xdot.map(smooth_sign), theta1)
    }

    /// [`Diarc::model_force`] with `S_f(xd)` given (`shape`).
    fn shaped_model_force(
        xdot: &SVector<T, N>,
        shape: &SVector<T, N>,
        theta1: &[Vector3<T>; N],
    ) -> SVector<T, N> {
        SVector::from_fn(|i, _| {
            let th = theta1.get(i).copied().unwrap_or_else(Vector3::zeros);
            -xdot[i] * th.x - shape[i] * th.y + th.z
        })
    }

    /// S_f of the measured and of the compensation velocity, evaluated once
    /// per period (each is an `atan`; the law and the estimator use them
    /// four times per axis).
    pub fn coulomb_shapes(
        &self,
        xdot: &SVector<T, N>,
        reference: &Reference<T>,
    ) -> CoulombShapes<T, N> {
        let measured = xdot.map(smooth_sign);
        let (compensation_velocity, compensation) = match self.opts.compensation_velocity {
            CompensationVelocity::Measured => (*xdot, measured),
            CompensationVelocity::Desired => (
                SVector::repeat(reference.xdot),
                SVector::repeat(smooth_sign(reference.xdot)),
            ),
        };
        CoulombShapes {
            measured,
            compensation_velocity,
            compensation,
        }
    }

    /// The model force in xdd_hat = (A pL + f) / M: `phi1^T theta1_hat` at
    /// the measured velocity, except that with desired compensation and a
    /// resting reference the Coulomb term is left out (the piston is then
    /// held by static friction, not pushed by `S_f` of the velocity noise).
    fn model_force_for_acceleration(
        &self,
        xdot: &SVector<T, N>,
        shapes: &CoulombShapes<T, N>,
        theta1: &[Vector3<T>; N],
        reference: &Reference<T>,
    ) -> SVector<T, N> {
        if self.opts.compensation_velocity == CompensationVelocity::Desired && reference.is_rest() {
            SVector::from_fn(|i, _| {
                let th = theta1.get(i).copied().unwrap_or_else(Vector3::zeros);
                -xdot[i] * th.x + th.z
            })
        } else {
            Self::shaped_model_force(xdot, &shapes.measured, theta1)
        }
    }

    /// The velocity of Step 1's model compensation: the measured `xdot`
    /// (paper) or the reference velocity ([`CompensationVelocity`]).
    pub fn compensation_velocity(
        &self,
        xdot: &SVector<T, N>,
        reference: &Reference<T>,
    ) -> SVector<T, N> {
        match self.opts.compensation_velocity {
            CompensationVelocity::Measured => *xdot,
            CompensationVelocity::Desired => SVector::repeat(reference.xdot),
        }
    }

    /// Step 1 (Eqs. 19, 23, 24, 28; E2, E7): the desired load pressure as a
    /// pure function of the measured `x`, `xdot`, the estimates `theta1`
    /// (one per axis), `dc1` = dc1_hat, the integral `z` = Z, the
    /// reference and `shapes` = [`Diarc::coulomb_shapes`] of `xdot` and the
    /// reference.
    ///
    /// ```text
    /// A p_Lda1 = -phi1^T theta1_hat + M (xdd_d - beta∘(G ed) - Lambda∘Ed) - K_sigma∘(T^T sigma)
    /// A p_Lda2 = -dc1_hat
    /// A p_Lds1 = -K_p∘r
    /// A p_Lds2 = -(h1^2 / (4 eta1))∘r
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn load_pressure_demand(
        &self,
        x: &SVector<T, N>,
        xdot: &SVector<T, N>,
        theta1: &[Vector3<T>; N],
        dc1: &SVector<T, N>,
        z: &SVector<T, N>,
        reference: &Reference<T>,
        shapes: &CoulombShapes<T, N>,
    ) -> LoadPressureDemand<T, N> {
        let c = &self.cfg;
        let errors = self.sync_errors(x, xdot, z, reference);
        let inv_a = self.inv_area;
        let m = c.model.mass;
        let g_ed = c.coupling.gram() * errors.e_dot;
        let accel = (-c.beta.component_mul(&g_ed) - c.lambda.component_mul(&errors.e_c_dot))
            .add_scalar(reference.xddot)
            * m;
        let model = (-Self::shaped_model_force(
            &shapes.compensation_velocity,
            &shapes.compensation,
            theta1,
        ) + accel
            - self
                .sync_gain
                .component_mul(&c.coupling.back(&errors.sigma)))
            * inv_a;
        let terms = LoadPressureTerms {
            model,
            compensation: -dc1 * inv_a,
            feedback: -c.k_p.component_mul(&errors.r) * inv_a,
            robust: -self.robust1.component_mul(&errors.r) * inv_a,
        };
        LoadPressureDemand {
            errors,
            p_ld: terms.total(),
            terms,
        }
    }

    /// docs/model.md §4.3: the calculable derivative of p_Ld, with the unknown
    /// acceleration replaced by xdd_hat = (A pL + phi1^T theta1_hat) / M,
    /// the estimator rate `theta1_rate` and the compensation rate
    /// `dc1_rate` (`shapes` = [`Diarc::coulomb_shapes`]). With K_r = K_p + h1^2/(4 eta1), G = T^T T and
    /// edd_hat = xdd_hat - xdd_d:
    ///
    /// ```text
    /// A pdot_Ldc = -(-theta1_1 - theta1_2 S_f'(xd)) xdd_hat - phi1^T thetadot1_hat
    ///              + M (xddd_d - beta∘(G edd_hat) - Lambda∘(edd_hat + beta∘(G ed)))
    ///              - K_sigma∘(G ed) - dcdot1_hat
    ///              - K_r∘(edd_hat + beta∘(G ed) + Lambda∘Ed)
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn load_pressure_rate(
        &self,
        x: &SVector<T, N>,
        xdot: &SVector<T, N>,
        p_load: &SVector<T, N>,
        theta1: &[Vector3<T>; N],
        theta1_rate: &[Vector3<T>; N],
        dc1_rate: &SVector<T, N>,
        reference: &Reference<T>,
        shapes: &CoulombShapes<T, N>,
    ) -> LoadPressureRate<T, N> {
        let c = &self.cfg;
        let a = c.model.cylinder.area;
        let m = c.model.mass;
        let e = x.add_scalar(-reference.x);
        let e_dot = xdot.add_scalar(-reference.xdot);
        let g = c.coupling.gram();
        let g_ed = g * e_dot;
        let e_c_dot = e_dot
            + c.beta
                .component_mul(&(c.coupling.back(&c.coupling.sync_error(&e))));
        let xddot_hat = (p_load * a
            + self.model_force_for_acceleration(xdot, shapes, theta1, reference))
            * self.inv_mass;
        let e_ddot = xddot_hat.add_scalar(-reference.xddot);
        // d/dt (phi1^T theta1_hat) through the compensation velocity (xd
        // with the model acceleration xdd_hat, or xd_d with the known
        // xdd_d), and phi1^T thetadot1_hat.
        let v_comp = &shapes.compensation_velocity;
        let measured = self.opts.compensation_velocity == CompensationVelocity::Measured;
        let phi_dot_theta = SVector::<T, N>::from_fn(|i, _| {
            let th = theta1.get(i).copied().unwrap_or_else(Vector3::zeros);
            let accel = if measured {
                xddot_hat[i]
            } else {
                reference.xddot
            };
            (-th.x - th.y * smooth_sign_derivative(v_comp[i])) * accel
        });
        let phi_theta_dot = Self::shaped_model_force(v_comp, &shapes.compensation, theta1_rate);
        let beta_g_ed = c.beta.component_mul(&g_ed);
        let accel = (-c.beta.component_mul(&(g * e_ddot))
            - c.lambda.component_mul(&(e_ddot + beta_g_ed)))
        .add_scalar(reference.xdddot)
            * m;
        let a_pdot = -phi_dot_theta - phi_theta_dot + accel
            - self.sync_gain.component_mul(&g_ed)
            - dc1_rate
            - self
                .k_r
                .component_mul(&(e_ddot + beta_g_ed + c.lambda.component_mul(&e_c_dot)));
        LoadPressureRate {
            pdot_ldc: a_pdot * self.inv_area,
            xddot_hat,
        }
    }

    /// Step 2 (Eqs. 30, 33, 36, 37): the desired load flow
    ///
    /// ```text
    /// e_p  = pL - p_Ld
    /// q_Ld = -A r - F_p - theta2_hat + pdot_Ldc - K_q∘e_p - dc2_hat - (h2^2/(4 eta2))∘e_p
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn load_flow_demand(
        &self,
        p_load: &SVector<T, N>,
        p_ld: &SVector<T, N>,
        r: &SVector<T, N>,
        f_p: &SVector<T, N>,
        theta2: &SVector<T, N>,
        pdot_ldc: &SVector<T, N>,
        dc2: &SVector<T, N>,
    ) -> LoadFlowDemand<T, N> {
        let c = &self.cfg;
        let e_p = p_load - p_ld;
        let terms = LoadFlowTerms {
            coupling: -r * c.model.cylinder.area,
            known: -f_p,
            offset: -theta2,
            feedforward: *pdot_ldc,
            feedback: -c.k_q.component_mul(&e_p),
            compensation: -dc2,
            robust: -self.robust2.component_mul(&e_p),
        };
        LoadFlowDemand {
            e_p,
            q_ld: terms.total(),
            terms,
        }
    }

    /// Step 3 (docs/model.md §4.4): invert the nominal open-path flow model for the
    /// effective area, then the valve map for the command, and clamp.
    ///
    /// ```text
    /// q_Ld >= 0: A_v =  q_Ld / gain_towards_a,  u = u0 + u_map^-1(A_v)
    /// q_Ld <  0: A_v = -q_Ld / gain_towards_b,  u = u0 - u_map^-1(A_v)
    /// ```
    ///
    /// A zero or non-finite denominator (nothing drives the flow) gives the
    /// full opening in the requested direction; a negative one (only with a
    /// chamber above supply) the centre; q_Ld = 0 and a non-finite q_Ld the
    /// centre.
    pub fn valve_command(
        &self,
        q_ld: &SVector<T, N>,
        paths: &[PathCoefficients<T>; N],
    ) -> ValveDemand<T, N> {
        let valve = &self.cfg.model.valve;
        let zero = T::zero();
        let mut out = ValveDemand {
            u: SVector::repeat(valve.centre),
            u_unclamped: SVector::repeat(valve.centre),
            area: SVector::zeros(),
            direction: [ValveDirection::TowardsA; N],
            invalid: [false; N],
        };
        for (i, p) in paths.iter().enumerate() {
            let q = q_ld[i];
            if !q.is_finite() {
                out.invalid[i] = true;
                continue;
            }
            let (dir, denom, sign) = if q >= zero {
                (ValveDirection::TowardsA, p.gain_towards_a(), T::one())
            } else {
                (ValveDirection::TowardsB, p.gain_towards_b(), -T::one())
            };
            out.direction[i] = dir;
            let area = if q == zero {
                zero
            } else if !denom.is_finite() || denom == zero {
                valve.full_area()
            } else if denom < zero {
                zero
            } else {
                let a = q.abs() / denom;
                if a.is_finite() {
                    a
                } else {
                    valve.full_area()
                }
            };
            out.area[i] = area;
            let offset = valve.offset_for_area(area);
            out.u_unclamped[i] = valve.centre + sign * offset;
            out.u[i] = valve.clamp_command(out.u_unclamped[i]);
        }
        out
    }
}
