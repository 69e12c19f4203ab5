//! A small `no_std` matrix exponential (scaling and squaring with a Taylor
//! series), used once at construction to discretize the regressor filter.
//!
//! The primary routine computes `expm(X) - I` directly, which stays accurate
//! when `X` is small (as it is for `A * Ts` with a short sample period): the
//! squaring step is carried out on `E = e^Y - I` as `E <- E (E + 2 I)`, so the
//! identity is never added and subtracted again.

use nalgebra::{convert, RealField, SMatrix};

/// Degree of the truncated Taylor series used after scaling to `||Y||_1 <= 1/2`.
/// The first neglected term is below `0.5^19 / 19! < 2e-23`.
const TAYLOR_DEGREE: u32 = 18;

/// Upper bound on the number of halvings (enough for any finite `f64` norm).
const MAX_HALVINGS: u32 = 2200;

/// Induced 1-norm (maximum absolute column sum).
pub fn one_norm<T: RealField + Copy, const N: usize>(x: &SMatrix<T, N, N>) -> T {
    x.column_iter()
        .map(|c| c.iter().fold(T::zero(), |acc, v| acc + v.abs()))
        .fold(T::zero(), |acc, v| if v > acc { v } else { acc })
}

/// `e^X - I` by scaling and squaring.
///
/// Returns `None` if `X` or the result is not finite (e.g. overflow).
pub fn expm_minus_identity<T: RealField + Copy, const N: usize>(
    x: &SMatrix<T, N, N>,
) -> Option<SMatrix<T, N, N>> {
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let half: T = convert(0.5);
    let two: T = convert(2.0);
    let mut y = *x;
    let mut norm = one_norm(&y);
    let mut halvings = 0u32;
    // Halving by 0.5 is exact in binary floating point (barring underflow).
    while norm > half && halvings < MAX_HALVINGS {
        y *= half;
        norm *= half;
        halvings += 1;
    }
    if norm > half {
        return None;
    }
    let id = SMatrix::<T, N, N>::identity();
    // Horner: e^Y - I = Y (I + Y/2 (I + Y/3 (... (I + Y/n))))
    let mut acc = id;
    let mut j = TAYLOR_DEGREE;
    while j >= 2 {
        let inv_j = T::one() / convert::<f64, T>(f64::from(j));
        acc = id + (y * acc) * inv_j;
        j -= 1;
    }
    let mut e = y * acc;
    // (e^Y)^2 - I = E^2 + 2E
    for _ in 0..halvings {
        e = e * e + e * two;
    }
    if e.iter().all(|v| v.is_finite()) {
        Some(e)
    } else {
        None
    }
}

/// The matrix exponential `e^X` (`I + expm_minus_identity(X)`).
///
/// Returns `None` if `X` or the result is not finite.
pub fn expm<T: RealField + Copy, const N: usize>(x: &SMatrix<T, N, N>) -> Option<SMatrix<T, N, N>> {
    expm_minus_identity(x).map(|e| e + SMatrix::<T, N, N>::identity())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3};

    #[test]
    fn zero_matrix() {
        let e = expm_minus_identity(&Matrix3::<f64>::zeros()).unwrap();
        assert_eq!(e, Matrix3::zeros());
    }

    #[test]
    fn diagonal() {
        let x = Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-9, -3.0, 40.0));
        let e = expm(&x).unwrap();
        assert!((e[(0, 0)] - 1e-9f64.exp()).abs() < 1e-15);
        assert!((e[(1, 1)] / (-3.0f64).exp() - 1.0).abs() < 1e-13);
        assert!((e[(2, 2)] / 40.0f64.exp() - 1.0).abs() < 1e-12);
        let em1 = expm_minus_identity(&x).unwrap();
        assert!((em1[(0, 0)] / 1e-9f64.exp_m1() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn rotation() {
        for &t in &[0.001, 0.7, 3.0, 25.0] {
            let x = Matrix2::new(0.0, -t, t, 0.0);
            let e = expm(&x).unwrap();
            let r = Matrix2::new(f64::cos(t), -f64::sin(t), f64::sin(t), f64::cos(t));
            assert!((e - r).amax() < 1e-12 * (1.0 + t), "t={t}: {e} vs {r}");
        }
    }

    #[test]
    fn nilpotent() {
        // e^N = I + N + N^2/2 for a strictly upper triangular 3x3 N.
        let n = Matrix3::new(0.0, 2.0, 3.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let e = expm(&n).unwrap();
        let expected = Matrix3::identity() + n + n * n * 0.5;
        assert!((e - expected).amax() < 1e-12);
    }

    #[test]
    fn non_finite() {
        let mut x = Matrix2::<f64>::zeros();
        x[(0, 1)] = f64::NAN;
        assert!(expm(&x).is_none());
        let big = Matrix2::new(800.0, 0.0, 0.0, 1.0);
        assert!(expm(&big).is_none());
    }
}
