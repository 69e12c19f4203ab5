//! Cross-coupling (paper Eqs. 12-15, docs/model.md §3): the synchronization transform
//! `T` that maps the tracking errors `e` to the synchronization errors
//! `sigma = T e`.

use crate::error::Error;
use nalgebra::{RealField, SMatrix, SVector};

/// The synchronization transform `T` (paper Eq. 13) with the products the
/// control law needs, `T^T` and `G = T^T T`, computed once.
///
/// With the `serde` feature it is written as the rows of `T` (`[[1, -1],
/// [-1, 1]]` for the ring form of N = 2) and read through
/// [`Coupling::from_matrix`].
///
/// [`Coupling::ring`] is the default: `sigma_i = e_i - e_(i+1 mod N)`, which
/// for N = 2 is the paper's `T = [[1, -1], [-1, 1]]` and for N = 1 is `T = 0`
/// (a single axis has nothing to synchronize with).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Coupling<T: RealField + Copy, const N: usize> {
    t: SMatrix<T, N, N>,
    t_tr: SMatrix<T, N, N>,
    gram: SMatrix<T, N, N>,
}

impl<T: RealField + Copy, const N: usize> Coupling<T, N> {
    /// The ring form `sigma_i = e_i - e_(i+1 mod N)`.
    pub fn ring() -> Self {
        let t = SMatrix::<T, N, N>::from_fn(|i, j| {
            let next = if i + 1 == N { 0 } else { i + 1 };
            let mut v = T::zero();
            if j == i {
                v += T::one();
            }
            if j == next {
                v -= T::one();
            }
            v
        });
        Self::from_matrix_unchecked(t)
    }

    /// A user-defined transform (every entry finite).
    pub fn from_matrix(t: SMatrix<T, N, N>) -> Result<Self, Error> {
        if t.iter().all(|v| v.is_finite()) {
            Ok(Self::from_matrix_unchecked(t))
        } else {
            Err(Error::NonFinite("coupling"))
        }
    }

    fn from_matrix_unchecked(t: SMatrix<T, N, N>) -> Self {
        let t_tr = t.transpose();
        Self {
            t,
            t_tr,
            gram: t_tr * t,
        }
    }

    /// Check that every entry is finite.
    pub fn validate(&self) -> Result<(), Error> {
        if self.t.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::NonFinite("coupling"))
        }
    }

    /// The matrix `T`.
    pub fn matrix(&self) -> &SMatrix<T, N, N> {
        &self.t
    }

    /// `T^T`.
    pub fn transpose(&self) -> &SMatrix<T, N, N> {
        &self.t_tr
    }

    /// `G = T^T T`.
    pub fn gram(&self) -> &SMatrix<T, N, N> {
        &self.gram
    }

    /// Synchronization error `sigma = T e`.
    pub fn sync_error(&self, e: &SVector<T, N>) -> SVector<T, N> {
        self.t * e
    }

    /// `T^T v` (how a synchronization quantity acts back on the axes).
    pub fn back(&self, v: &SVector<T, N>) -> SVector<T, N> {
        self.t_tr * v
    }
}

impl<T: RealField + Copy, const N: usize> Default for Coupling<T, N> {
    fn default() -> Self {
        Self::ring()
    }
}

#[cfg(feature = "serde")]
mod serde_impl {
    use super::Coupling;
    use nalgebra::{RealField, SMatrix};
    use pneu_model::serde_array::Array;
    use serde::de::{self, Deserialize, Deserializer};
    use serde::ser::{Serialize, Serializer};

    impl<T: RealField + Copy + Serialize, const N: usize> Serialize for Coupling<T, N> {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let t = self.matrix();
            let rows: [Array<T, N>; N] =
                core::array::from_fn(|i| Array(core::array::from_fn(|j| t[(i, j)])));
            Array(rows).serialize(serializer)
        }
    }

    impl<'de, T: RealField + Copy + Deserialize<'de>, const N: usize> Deserialize<'de>
        for Coupling<T, N>
    {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            let Array(rows) = Array::<Array<T, N>, N>::deserialize(deserializer)?;
            let t = SMatrix::<T, N, N>::from_fn(|i, j| rows[i].0[j]);
            Coupling::from_matrix(t).map_err(de::Error::custom)
        }
    }
}
