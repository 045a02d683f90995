//! Continuous Lyapunov equation A X + X A' + Q = 0 for Hurwitz A.

use super::dense::{hurwitz_by_eigenvalues, lu_solve_in_place, mul_to, view};
use super::sda::cayley_shift;
use super::sign::sign_iteration;
use super::sylvester::kronecker;
use super::{accepted, asymmetry, check_shape, relative, symmetrize, SolveError};
use nalgebra::DMatrix;

/// Solves A X + X A' + Q = 0 (python-control's `lyap(A, Q)` convention) for Hurwitz A.
///
/// Bartels-Stewart on the real Schur form A = U T U' (backward stable). nalgebra's Schur
/// iteration is capped, and where it does not converge the matrix sign function takes over:
/// Roberts' method, sign([[A, Q], [0, -A']]) = [[-I, 2X], [0, I]], computed blockwise so only A
/// is inverted, then refined by reapplying the same linear map to the residual (lightly damped
/// modes make the iterates nearly singular on the way and cost accuracy). Either way A must be
/// Hurwitz and the residual is verified.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, SolveError> {
    let n = a.nrows();
    check_shape("A", a, (n, n))?;
    check_shape("Q", q, (n, n))?;
    let stage = "lyap";
    let mut x = match schur(a) {
        Some((u, t)) => {
            if !quasi_triangular_is_hurwitz(&t) {
                return Err(SolveError::NotHurwitz { stage });
            }
            let solve = |rhs: &DMatrix<f64>| {
                let y = quasi_triangular_lyap(&t, -(u.transpose() * rhs * &u))?;
                Some(&u * y * u.transpose())
            };
            refined(a, q, solve).ok_or(SolveError::Singular { stage })?
        }
        None => roberts(a, q)?,
    };
    if asymmetry(q) == 0.0 {
        symmetrize(&mut x);
    }
    let ax = a * &x;
    let residual = relative(&(&ax + ax.transpose() + q), 2.0 * ax.norm() + q.norm());
    if !accepted(residual) {
        return Err(SolveError::Unverified {
            stage,
            residual,
            asymmetry: asymmetry(&x),
            stable: true,
        });
    }
    Ok(x)
}

/// X = solve(Q), then X += solve(residual) while the residual of A X + X A' + Q shrinks:
/// iterative refinement with an approximate solver (rounding in the Schur form or in the sign
/// iterates), the residual itself computed with the true A.
fn refined(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    solve: impl Fn(&DMatrix<f64>) -> Option<DMatrix<f64>>,
) -> Option<DMatrix<f64>> {
    let residual_of = |x: &DMatrix<f64>| {
        let ax = a * x;
        let res = &ax + ax.transpose() + q;
        let rel = relative(&res, 2.0 * ax.norm() + q.norm());
        (res, rel)
    };
    let mut x = solve(q)?;
    let (mut res, mut residual) = residual_of(&x);
    for _ in 0..MAX_REFINEMENTS {
        if residual <= REFINED {
            break;
        }
        let next = &x + solve(&res)?;
        let (next_res, next_residual) = residual_of(&next);
        if next_residual.is_nan() || next_residual >= residual {
            break;
        }
        (x, res, residual) = (next, next_res, next_residual);
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Real Schur form (U, T) with a capped iteration count; `None` when it does not converge.
fn schur(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let max_iterations = 100 * a.nrows().max(10);
    a.clone()
        .try_schur(f64::EPSILON, max_iterations)
        .map(|s| s.unpack())
        .filter(|(u, t)| u.iter().chain(t.iter()).all(|v| v.is_finite()))
}

/// Diagonal blocks of a quasi-triangular T: (start, size) with size 1 or 2.
fn blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        let size = if i + 1 < n && t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        };
        out.push((i, size));
        i += size;
    }
    out
}

fn quasi_triangular_is_hurwitz(t: &DMatrix<f64>) -> bool {
    blocks(t).iter().all(|&(i, size)| {
        if size == 1 {
            t[(i, i)] < 0.0
        } else {
            // A 2x2 block's eigenvalues have real part trace / 2 when complex, and are the
            // block's real eigenvalues otherwise: both negative iff trace < 0 and det > 0.
            let tr = t[(i, i)] + t[(i + 1, i + 1)];
            let det = t[(i, i)] * t[(i + 1, i + 1)] - t[(i, i + 1)] * t[(i + 1, i)];
            tr < 0.0 && det > 0.0
        }
    })
}

/// Solves T Y + Y T' = C for quasi-upper-triangular T, block by block from the bottom right:
/// T_kk Y_kl + Y_kl T_ll' = C_kl - sum_{j>k} T_kj Y_jl - sum_{j>l} Y_kj T_lj'.
fn quasi_triangular_lyap(t: &DMatrix<f64>, c: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = t.nrows();
    let bl = blocks(t);
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(l, sl) in bl.iter().rev() {
        for &(k, sk) in bl.iter().rev() {
            let (ke, le) = (k + sk, l + sl);
            let mut rhs = c.view((k, l), (sk, sl)).into_owned();
            if ke < n {
                rhs -= t.view((k, ke), (sk, n - ke)) * y.view((ke, l), (n - ke, sl));
            }
            if le < n {
                rhs -= y.view((k, le), (sk, n - le)) * t.view((l, le), (sl, n - le)).transpose();
            }
            let tkk = t.view((k, k), (sk, sk)).into_owned();
            let tll = t.view((l, l), (sl, sl)).into_owned();
            let block = kronecker(&tkk, &tll.transpose(), &rhs)?;
            y.view_mut((k, l), (sk, sl)).copy_from(&block);
        }
    }
    Some(y)
}

/// The sign-function route, for when the Schur iteration does not converge.
fn roberts(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, SolveError> {
    let stage = "lyap";
    let n = a.nrows();
    let mut steps = Vec::new();
    let (sign, _) = sign_iteration(stage, a.clone(), |inv, c| steps.push((inv.clone(), c)))?;
    if (sign + DMatrix::identity(n, n)).norm() > 1e-6 * (n as f64).sqrt() {
        return Err(SolveError::NotHurwitz { stage });
    }
    let solve = |rhs: &DMatrix<f64>| {
        let mut w = rhs.clone();
        for (inv, c) in &steps {
            w = (&w / *c + inv * &w * inv.transpose() * *c) * 0.5;
        }
        Some(w * 0.5)
    };
    refined(a, q, solve).ok_or(SolveError::Singular { stage })
}

/// Refinement passes at most, and the residual at which they stop early.
const MAX_REFINEMENTS: usize = 6;
const REFINED: f64 = 1e-14;

/// Whether every eigenvalue of `a` has a negative real part: certified by the Cayley transform
/// when it can be, else from faer's eigenvalues, else the Schur form, else the sign iteration.
/// `shift` is the Cayley shift to use, if the caller has one (any g > 0 proves the same; without
/// it one is estimated, at the cost of an inverse).
pub(crate) fn is_hurwitz(a: &DMatrix<f64>, shift: Option<f64>) -> bool {
    if cayley_certifies_hurwitz(a, shift) {
        return true;
    }
    if let Some(stable) = hurwitz_by_eigenvalues(a) {
        return stable;
    }
    if let Some((_, t)) = schur(a) {
        return quasi_triangular_is_hurwitz(&t);
    }
    let n = a.nrows();
    match sign_iteration("hurwitz", a.clone(), |_, _| {}) {
        Ok((sign, _)) => (sign + DMatrix::identity(n, n)).norm() <= 1e-6 * (n as f64).sqrt(),
        Err(_) => false,
    }
}

/// Squarings of the Cayley transform at most (contraction by rho^(2^60) covers any rho < 1 - 1e-17).
const MAX_SQUARINGS: usize = 60;

/// Proves every eigenvalue of `a` in the open left half-plane, or says nothing (`false`): the
/// Cayley transform T = (A - gI)^-1 (A + gI) maps exactly those eigenvalues into the unit disc,
/// and rho(T)^(2^k) <= ||T^(2^k)||_F, so a power of norm below 1/2 proves it. A handful of
/// matrix products, where an eigenvalue solver costs about 10 n³ flops.
fn cayley_certifies_hurwitz(a: &DMatrix<f64>, shift: Option<f64>) -> bool {
    let Some(gamma) = shift
        .filter(|g| g.is_finite() && *g > 0.0)
        .or_else(|| cayley_shift(a))
    else {
        return false;
    };
    let (mut minus, mut t) = (a.clone(), a.clone());
    for i in 0..a.nrows() {
        minus[(i, i)] -= gamma;
        t[(i, i)] += gamma;
    }
    if !lu_solve_in_place(&minus, &mut t) {
        return false;
    }
    contracts(t)
}

/// Whether the powers of `t` prove rho(t) < 1: some ||t^(2^k)||_F < 1/2 (rho^(2^k) is at most
/// that norm), within [`MAX_SQUARINGS`].
pub(crate) fn contracts(mut t: DMatrix<f64>) -> bool {
    let mut square = DMatrix::zeros(t.nrows(), t.ncols());
    for _ in 0..MAX_SQUARINGS {
        let norm = t.norm();
        if !norm.is_finite() {
            return false;
        }
        if norm < 0.5 {
            return true;
        }
        mul_to(&mut square, view(&t), view(&t), false);
        std::mem::swap(&mut t, &mut square);
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn scalar_closed_form() {
        // 2 a x + q = 0  =>  x = -q / (2 a).
        let x = lyap(
            &DMatrix::from_element(1, 1, -3.0),
            &DMatrix::from_element(1, 1, 2.0),
        )
        .unwrap();
        assert_relative_eq!(x[(0, 0)], 1.0 / 3.0, max_relative = 1e-14);
    }

    #[test]
    fn oscillator_gramian_closed_form() {
        // A = [[0, 1], [-w², -2 z w]], Q = diag(0, 1): X = diag(1 / (4 z w³), 1 / (4 z w)).
        let (w, z) = (3.0, 0.2);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let q = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let x = lyap(&a, &q).unwrap();
        assert_relative_eq!(x[(0, 0)], 1.0 / (4.0 * z * w.powi(3)), max_relative = 1e-12);
        assert_relative_eq!(x[(1, 1)], 1.0 / (4.0 * z * w), max_relative = 1e-12);
        assert!(x[(0, 1)].abs() < 1e-14);
    }

    #[test]
    fn unstable_a_is_a_typed_error() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let err = lyap(&a, &DMatrix::identity(2, 2)).unwrap_err();
        assert_eq!(err, SolveError::NotHurwitz { stage: "lyap" });
        let centre = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(lyap(&centre, &DMatrix::identity(2, 2)).is_err());
        assert!(!is_hurwitz(&centre, None));
    }

    #[test]
    fn the_cayley_certificate_proves_only_stable_matrices() {
        // Lightly damped (needs many squarings), strongly non-normal, and unstable cases.
        let light = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e4, -1e-2]);
        assert!(cayley_certifies_hurwitz(&light, None));
        let jordan = DMatrix::from_row_slice(2, 2, &[-1.0, 1e3, 0.0, -1.0]);
        assert!(cayley_certifies_hurwitz(&jordan, None));
        for unstable in [
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e4, 1e-2]),
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1e-9]),
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]),
        ] {
            assert!(!cayley_certifies_hurwitz(&unstable, None));
            assert!(!cayley_certifies_hurwitz(&unstable, Some(10.0)));
            assert!(!is_hurwitz(&unstable, None));
        }
    }

    #[test]
    fn shape_and_finiteness_are_checked() {
        let a = DMatrix::identity(2, 2) * -1.0;
        assert!(matches!(
            lyap(&a, &DMatrix::identity(3, 3)),
            Err(SolveError::Dimension { matrix: "Q", .. })
        ));
        let mut q = DMatrix::identity(2, 2);
        q[(0, 1)] = f64::NAN;
        assert_eq!(lyap(&a, &q), Err(SolveError::NonFinite { matrix: "Q" }));
    }
}
