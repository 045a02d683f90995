//! The matrix sign function by the scaled Newton iteration Z <- (Z / c + c Z^-1) / 2.

use super::dense::inverse_logdet;
use super::SolveError;
use nalgebra::DMatrix;

pub(crate) const MAX_ITERATIONS: usize = 100;
/// Relative change at which the iteration has converged.
const TOL: f64 = 1e-14;
/// Unscaled Newton converges quadratically: a change below sqrt(TOL) leaves an error of about
/// TOL in the new iterate, so the confirming step that would show it is skipped (Higham,
/// Functions of Matrices, 5.8). Callers verify their answer anyway.
const QUADRATIC: f64 = 1e-7;
/// Below this change, a change that no longer shrinks means rounding has been reached.
const STAGNATION: f64 = 1e-10;

/// One scaled Newton step applied to a block-upper-triangular pair: returns the new Z and, through
/// `coupled`, lets the caller update its coupling block with Z^-1 and the scale c.
/// Converges to sign(Z); stops when the relative change falls below TOL or stagnates at rounding
/// level, when Z is singular (an eigenvalue on the imaginary axis) or after MAX_ITERATIONS.
pub(crate) fn sign_iteration(
    stage: &'static str,
    mut z: DMatrix<f64>,
    mut coupled: impl FnMut(&DMatrix<f64>, f64),
) -> Result<(DMatrix<f64>, usize), SolveError> {
    let n = z.nrows() as f64;
    let mut change = f64::INFINITY;
    for it in 1..=MAX_ITERATIONS {
        let (inv, logdet) = inverse_logdet(&z).ok_or(SolveError::Singular { stage })?;
        // Determinant scaling while far from convergence; plain Newton near the end keeps the
        // quadratic convergence.
        let scaled = change > 1e-2;
        let c = if scaled { (logdet / n).exp() } else { 1.0 };
        coupled(&inv, c);
        let next = (&z / c + &inv * c) * 0.5;
        let previous = change;
        change = (&next - &z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            return Err(SolveError::Singular { stage });
        }
        if change < TOL
            || (!scaled && change < QUADRATIC)
            || (change < STAGNATION && change >= previous)
        {
            return Ok((z, it));
        }
    }
    Err(SolveError::NotConverged {
        stage,
        iterations: MAX_ITERATIONS,
        change,
    })
}
