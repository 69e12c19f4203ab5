//! Gains tuned for the simulated rigs by `pneu tune` (the root package's
//! Nelder-Mead tuner, `pneu::tune`), as an alternative to the paper's
//! [`DiarcConfig::paper`], which is kept faithful.
//!
//! The paper's pressure-loop gain K_q + h2^2/(4 eta2) = 4400 1/s is far above
//! the valve's bandwidth, so with `paper()` the valve command sits at a limit
//! in ~96 % of the periods (docs/model.md §7). The tuned configurations differ from
//! `paper()` in the gains below and nothing else (the estimators' other
//! settings, the filter, the model, the safeguards are `paper()`'s):
//!
//! | | paper() | tuned() (150 Hz) | tuned_harsh() (100 Hz) |
//! |---|---|---|---|
//! | K_q + h2^2/(4 eta2), 1/s | 4400 | 206 | 235 |
//! | K_r = K_p + h1^2/(4 eta1), N s/m (axis 1 / 2) | 655 / 665 | 445 / 587 | 280 / 377 |
//! | Lambda, 1/s | 100 | 241 | 136 |
//! | K_sigma, N/m | 45 | 78 | 88 |
//! | beta | 0.3 | 0.43 | 0.34 |
//! | gamma_c1 | 150 | 44134 | 51309 |
//! | dc1M, N | 10 | 385 | 187 |
//! | A_f bound (`theta1.theta_max[1]`), N | 250 | 1.9 | 1.3 |
//! | offset bound (`theta1` index 2), N | +-100 | +-2.5 | +-2.3 |
//!
//! What the tuner found: a pressure loop at about a quarter of the valve's
//! bandwidth, the Coulomb friction left to the fast compensation dc1 (a
//! large, fast, bounded integral of r) instead of the estimate A_f S_f(xd)
//! of the noisy measured velocity (which relays at every reversal), and the
//! estimator's offset held near zero (else it absorbs the friction the capped
//! A_f leaves). On the paper-like rig the valve is then at a limit in 3-4 %
//! of the periods instead of 96 %, air use drops from ~24 to ~4 g/s, and the
//! errors drop too (README of the root package).
//!
//! [`ExtendedConfig::robust`] (`diarc-robust`) is tuned for a family of rigs
//! and is the law with desired compensation: there the Coulomb estimate is
//! learned again and K_sigma is 1.6e4 N/m (see its documentation).

use crate::config::DiarcConfig;
use crate::extended::{ExtendedConfig, Reversal, SlipRelease, ValveGovernor};
use crate::options::{CompensationVelocity, LawOptions};
use nalgebra::{RealField, SVector};
use pneu_model::convert as c;

impl<T: RealField + Copy, const N: usize> DiarcConfig<T, N> {
    /// Gains tuned on the paper-like rig (`Rig::paper_like()`, 150 Hz
    /// valve) on sine-0.25, sine-0.5 and multisine (noise seed 1), objective
    /// weights acc 1, sync 1, valve 5, air 0.01, peak 1 (see `pneu::tune`).
    /// Axes 3, 5, ... take axis 1's K_p and eta1, axes 4, 6, ... axis 2's.
    ///
    /// Reproduce (80 Nelder-Mead iterations, 130 evaluations, ~24 s on two
    /// cores):
    ///
    /// ```text
    /// pneu tune --rig paper-like --scenario sine-0.25 --scenario sine-0.5
    ///     --scenario multisine --noise-seed 1 --seed 1 --iterations 80
    ///     --weights 1,1,5,0.01,1,0
    ///     --params k_r,k_r_ratio,k_pl,lambda,k_sigma,beta,gamma_c1,dc1_max,af_max,fl_max
    ///     --spread 0.5
    /// ```
    ///
    /// (every option there is the default: `pneu tune --rig paper-like
    /// --seed 1` is the same command).
    pub fn tuned() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        let mut cfg = Self::paper();
        cfg.beta = v(0.42846867800565763);
        cfg.lambda = v(241.09313019229273);
        cfg.k_sigma = v(78.30154079016091);
        cfg.k_p = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                20.359719256184214
            } else {
                35.32179794029514
            })
        });
        cfg.k_q = v(18.738206609086852);
        cfg.eta1 = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                5.893990898894654
            } else {
                4.529780739656853
            })
        });
        cfg.eta2 = v(213.46760036578164);
        cfg.gamma_c1 = v(44134.27614564246);
        cfg.dc1_max = v(385.28704903113737);
        cfg.theta1.theta_min[2] = c(-2.5474376236674976);
        cfg.theta1.theta_max[1] = c(1.9101756336290883);
        cfg.theta1.theta_max[2] = c(2.5474376236674976);
        cfg.theta1.theta0[1] = c(1.9101756336290883);
        cfg
    }

    /// Gains tuned on the harsh rig (`Rig::harsh()`: `paper_like()` with a
    /// 100 Hz valve), same scenarios and objective as [`DiarcConfig::tuned`].
    ///
    /// Reproduce (80 Nelder-Mead iterations, ~25 s on two cores):
    ///
    /// ```text
    /// pneu tune --rig harsh --scenario sine-0.25 --scenario sine-0.5
    ///     --scenario multisine --noise-seed 1 --seed 1 --iterations 80
    ///     --weights 1,1,5,0.01,1,0
    ///     --params k_r,k_r_ratio,k_pl,lambda,k_sigma,beta,gamma_c1,dc1_max,af_max,fl_max
    ///     --spread 0.5
    /// ```
    ///
    /// (`pneu tune --rig harsh --seed 1` is the same command).
    pub fn tuned_harsh() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        let mut cfg = Self::paper();
        cfg.beta = v(0.33577198014397763);
        cfg.lambda = v(135.61787153221474);
        cfg.k_sigma = v(87.88559576456865);
        cfg.k_p = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                12.830993845994923
            } else {
                22.694115879683395
            })
        });
        cfg.k_q = v(21.391776677680532);
        cfg.eta1 = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                9.35235426345847
            } else {
                7.050285670887837
            })
        });
        cfg.eta2 = v(186.9877411432341);
        cfg.gamma_c1 = v(51308.804064146934);
        cfg.dc1_max = v(186.89613214474124);
        cfg.theta1.theta_min[2] = c(-2.2991820915607084);
        cfg.theta1.theta_max[1] = c(1.3452406005618587);
        cfg.theta1.theta_max[2] = c(2.2991820915607084);
        cfg.theta1.theta0[1] = c(1.3452406005618587);
        cfg
    }

    /// The plain law's gains tuned for a family of rigs around the
    /// paper-like rig (the previous `diarc-robust`, which is now
    /// [`ExtendedConfig::robust`]; issue 16's documented family: valve 80-250 Hz, damping 0.5-0.9,
    /// measurement delay 0-1 period, supply 5-7 bar absolute, payload 0-4
    /// kg per axis, Coulomb and static friction 0.5-1.5x, valve gain
    /// +-10 %): `pneu::tune` from `tuned()`, 200 iterations over every
    /// gain of `pneu::tune::Param`, on `paper_like()` plus 8 draws of that
    /// family (`pneu::family::RigFamily::paper()`, seed 101), sine-0.25,
    /// sine-0.5 and multisine, noise seed 1, CVaR 0.3 of the per-rig mean
    /// scores, weights acc 1, sync 1, valve 5, air 0.05, peak 1, limit
    /// cycle 1 per s; reproduced bit for bit by `pneu tune --start tuned
    /// --family-draws 8 --family-seed 101 --aggregate cvar:0.3 --weights
    /// 1,1,5,0.05,1,0,1 --iterations 200` (about 4 minutes on 2 cores). Chosen from two such runs (started from `tuned()`
    /// and `tuned_harsh()`) on 20 draws of seed 202 (noise seed 7);
    /// judged on 20 draws of seed 303 (noise seed 8) it never saw (README,
    /// `tests/robust.rs`). A smooth default for a rig that is not the
    /// nominal one: it trades the nominal rig's peak figures for the
    /// family's.
    pub fn robust() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        let mut cfg = Self::paper();
        cfg.beta = v(0.3136492534232896);
        cfg.lambda = v(188.71224268031253);
        cfg.k_sigma = v(60.45720995370652);
        cfg.k_p = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                25.30755977743427
            } else {
                38.340687030762965
            })
        });
        cfg.k_q = v(10.280267871609196);
        cfg.eta1 = SVector::from_fn(|i, _| {
            c(if i % 2 == 0 {
                4.741666168343862
            } else {
                4.173112492001583
            })
        });
        cfg.eta2 = v(389.0949195056209);
        cfg.gamma_c1 = v(19834.127530893362);
        cfg.dc1_max = v(216.04592748888848);
        cfg.theta1.theta_min[2] = c(-2.1675293855066697);
        cfg.theta1.theta_max[1] = c(2.0471825904740357);
        cfg.theta1.theta_max[2] = c(2.1675293855066697);
        cfg.theta1.theta0[1] = c(2.0471825904740357);
        cfg
    }
}

impl<T: RealField + Copy, const N: usize> ExtendedConfig<T, N> {
    /// `diarc-robust`: the DIARC law with desired compensation (section 1
    /// of [`crate::extended`]), the theta1 estimator held below 2 mm/s
    /// (section 2), integral action on the reference shift while the
    /// reference moves (`k_i` 7 1/s), the valve governor (section 6, also
    /// on K_sigma from 5 % at a limit), dc1_hat reversed at the reference's turns (section 7)
    /// and released at every breakaway (section 8), with gains tuned for
    /// the family of rigs around the paper-like rig (issue 16's family:
    /// valve 80-250 Hz, damping 0.5-0.9, measurement delay 0-1 period,
    /// supply 5-7 bar absolute, payload 0-4 kg per axis, Coulomb and
    /// static friction 0.5-1.5x, valve gain +-10 %).
    ///
    /// What makes it work over the family where [`DiarcConfig::robust`]
    /// (the plain law) does not: the Coulomb friction estimate A_f is
    /// learned again and its feed-forward `A_f S_f(xd_d)` follows the
    /// reference (smooth, no relay at a reversal; A_f bounded by 125 N,
    /// starting at 80 N) and held while the pistons rest (otherwise it
    /// drifts at its rate limit through a dwell and the axes break away
    /// apart), and K_sigma is 1.3e4 N/m: the synchronization term
    /// `K_sigma T^T sigma` only acts against the feedback `K_r r` (a few
    /// hundred N s/m times r ~ Lambda e) from about 1e4 N/m up, so the
    /// paper's 45 N/m (and `robust()`'s 60) leave the axes uncoupled in
    /// effect when their friction differs.
    ///
    /// The gains (with `k_i`) were found by `pneu tune --extended` (11
    /// parameters, 150 iterations, on `paper_like()` plus 8 draws of
    /// `RigFamily::paper()` seed 101, the five scenarios, noise seed 1,
    /// CVaR 0.3) from the start file `docs/data/robust_integral_start.json`
    /// with the governor in the loop (docs/family.md, "Integral action
    /// with the governor inside the tuning"). The layers of sections 7 and
    /// 8, the governor (its smallest scale 0.1, its action on the fast
    /// compensation's rate and on K_sigma, its engagement on the time at a
    /// limit alone), the estimator's gate, beta (0.05) and K_sigma were
    /// chosen after the gains, on the development draws (seeds 202, 404,
    /// 505, 606, 707, 808, 909 and 333-353, noise seeds 5-7) and the
    /// nominal rig's noise seeds 11-60; judged on the nominal rig's noise
    /// seeds 1-10 and on 20 draws each of seeds 383 and 393 (noise seeds
    /// 8-10) that no tuning or choice saw (`tests/robust.rs`, README,
    /// docs/family.md "The estimator held at rest and K_sigma under the
    /// governor"). Axes 3, 5, ... take axis 1's K_p and eta1, axes 4, 6,
    /// ... axis 2's.
    pub fn robust() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        let alt =
            |a: f64, b: f64| SVector::<T, N>::from_fn(|i, _| c(if i % 2 == 0 { a } else { b }));
        let mut inner = DiarcConfig::paper();
        inner.beta = v(0.05);
        inner.lambda = v(42.305942689546384);
        inner.k_sigma = v(13000.0);
        inner.k_p = alt(16.270697987849932, 7.943813125325054);
        inner.k_q = v(42.95312186406222);
        inner.eta1 = alt(7.375221400434663, 20.14146071612843);
        inner.eta2 = v(93.12477944348672);
        inner.gamma_c1 = v(40094.52958972579);
        inner.dc1_max = v(52.98262667782416);
        inner.theta1.theta_max[1] = c(124.59700078822212);
        inner.theta1.theta_min[2] = c(-0.6584545326562323);
        inner.theta1.theta_max[2] = c(0.6584545326562323);
        Self {
            inner,
            law: LawOptions {
                compensation_velocity: CompensationVelocity::Desired,
                estimation_min_speed: c(0.002),
                ..LawOptions::paper()
            },
            k_i: v(6.960177495272494),
            governor: Some(ValveGovernor::robust()),
            reversal: Some(Reversal::full()),
            slip_release: Some(SlipRelease::robust()),
            ..Self::paper()
        }
    }

    /// Where `pneu commission` starts its tuning: `diarc-robust`'s law and
    /// gains as they were before the estimator's gate and the governed
    /// K_sigma (beta 0.26, K_sigma 7.3e3 N/m, the theta1 estimator never
    /// held; `docs/data/robust_governed_rate.json`), without the valve
    /// governor. The tuning runs without a governor, and from these gains
    /// it finds calmer, better synchronised gains on the family's slow
    /// corner than from [`ExtendedConfig::robust`]'s, whose K_sigma relies
    /// on the governor (docs/family.md, "The estimator held at rest and
    /// K_sigma under the governor").
    pub fn commissioning_start() -> Self {
        let mut cfg = Self::robust();
        cfg.inner.beta = SVector::repeat(c(0.2618281368890317));
        cfg.inner.k_sigma = SVector::repeat(c(7298.948816839838));
        cfg.law.estimation_min_speed = T::zero();
        cfg.governor = None;
        cfg
    }
}
