//! Matrix equation solvers that never hang and verify their answer.
//!
//! Misuse (wrong shapes, non-finite entries) and numerical outcomes (no stabilising solution,
//! no convergence within the iteration cap, a solution that fails verification) are both typed
//! [`SolveError`]s; nothing here panics on bad numbers. Every iteration is capped and needs only
//! products, LU and Cholesky factorisations: structure-preserving doubling for the CARE, with
//! the matrix sign function as the fallback (nalgebra's Schur decomposition does not always
//! converge on these stiff chains).

mod care;
pub(crate) mod dense;
mod lyapunov;
mod sda;
mod sign;
mod sylvester;

pub use care::{care, Care, CareFamily};
pub use lyapunov::lyap;
pub use sylvester::sylvester;
pub(crate) use sylvester::{sylvester_verified, SmallSide};

use nalgebra::DMatrix;

/// Why a solver gave no verified answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("matrix {matrix} must be {expected:?}, got {got:?}")]
    Dimension {
        matrix: &'static str,
        expected: (usize, usize),
        got: (usize, usize),
    },
    #[error("matrix {matrix} has a non-finite entry")]
    NonFinite { matrix: &'static str },
    #[error("matrix {matrix} must be symmetric positive definite")]
    NotPositiveDefinite { matrix: &'static str },
    #[error("{stage}: the matrix must be Hurwitz (all eigenvalues in the open left half-plane)")]
    NotHurwitz { stage: &'static str },
    #[error("{stage}: problem of size {size} exceeds the direct solver's limit {limit}")]
    TooLarge {
        stage: &'static str,
        size: usize,
        limit: usize,
    },
    #[error("{stage}: singular matrix (an eigenvalue on or near the imaginary axis, or a mode that cannot be stabilised)")]
    Singular { stage: &'static str },
    #[error(
        "{stage}: no convergence after {iterations} iterations (last relative change {change:.3e})"
    )]
    NotConverged {
        stage: &'static str,
        iterations: usize,
        change: f64,
    },
    #[error("{stage}: solution failed verification (relative residual {residual:.3e}, asymmetry {asymmetry:.3e}, closed loop stable: {stable})")]
    Unverified {
        stage: &'static str,
        residual: f64,
        asymmetry: f64,
        stable: bool,
    },
}

/// Relative residual below which a solution is accepted.
pub const RESIDUAL_TOL: f64 = 1e-9;

/// Whether a relative residual passes verification (NaN never does).
pub(crate) fn accepted(residual: f64) -> bool {
    residual <= RESIDUAL_TOL
}

/// ||res||_F / scale, guarding against a zero scale.
pub(crate) fn relative(res: &DMatrix<f64>, scale: f64) -> f64 {
    let r = res.norm();
    if scale > 0.0 {
        r / scale
    } else {
        r
    }
}

pub(crate) fn check_shape(
    matrix: &'static str,
    m: &DMatrix<f64>,
    expected: (usize, usize),
) -> Result<(), SolveError> {
    if m.shape() != expected {
        return Err(SolveError::Dimension {
            matrix,
            expected,
            got: m.shape(),
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::NonFinite { matrix });
    }
    Ok(())
}

/// ||M - M'||_F / ||M||_F (0 for the zero matrix).
pub(crate) fn asymmetry(m: &DMatrix<f64>) -> f64 {
    let norm = m.norm();
    if norm == 0.0 {
        0.0
    } else {
        (m - m.transpose()).norm() / norm
    }
}

pub(crate) fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for i in 0..n {
        for j in i + 1..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}
