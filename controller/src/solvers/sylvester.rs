//! Sylvester equation A X + X B = C.

use super::dense::lu_solve;
use super::{accepted, check_shape, relative, SolveError};
use nalgebra::DMatrix;

/// Largest N p handled by the direct Kronecker solve (an LU of size N p).
pub const SYLVESTER_LIMIT: usize = 4096;

/// Solves A X + X B = C for X (N x p), scipy's `solve_sylvester` convention.
///
/// Direct solve of (I_p ⊗ A + B' ⊗ I_N) vec X = vec C. Meant for a small second dimension p, as in
/// the reference block of the tracking problem (p = 1 or 2); solvable whenever A and -B share no
/// eigenvalue, otherwise the system is singular and a typed error is returned.
pub fn sylvester(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<DMatrix<f64>, SolveError> {
    let (n, p) = (a.nrows(), b.nrows());
    check_shape("A", a, (n, n))?;
    check_shape("B", b, (p, p))?;
    check_shape("C", c, (n, p))?;
    let stage = "sylvester";
    let size = n * p;
    if size > SYLVESTER_LIMIT {
        return Err(SolveError::TooLarge {
            stage,
            size,
            limit: SYLVESTER_LIMIT,
        });
    }
    let x = kronecker(a, b, c).ok_or(SolveError::Singular { stage })?;
    let residual = relative(
        &(a * &x + &x * b - c),
        (a * &x).norm() + (&x * b).norm() + c.norm(),
    );
    if !accepted(residual) {
        return Err(SolveError::Unverified {
            stage,
            residual,
            asymmetry: 0.0,
            stable: true,
        });
    }
    Ok(x)
}

/// A X + X B = C by the Kronecker system (I_p ⊗ A + B' ⊗ I_N) vec X = vec C; `None` if singular.
pub(crate) fn kronecker(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let (n, p) = (a.nrows(), b.nrows());
    // Block row j: A x_j + sum_i B[i, j] x_i = c_j.
    let mut k = DMatrix::zeros(n * p, n * p);
    for j in 0..p {
        k.view_mut((j * n, j * n), (n, n)).copy_from(a);
        for i in 0..p {
            for d in 0..n {
                k[(j * n + d, i * n + d)] += b[(i, j)];
            }
        }
    }
    let sol = lu_solve(&k, &DMatrix::from_column_slice(n * p, 1, c.as_slice()))?;
    Some(DMatrix::from_column_slice(n, p, sol.as_slice()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn scalar_closed_form() {
        let x = sylvester(
            &DMatrix::from_element(1, 1, -2.0),
            &DMatrix::from_element(1, 1, -0.5),
            &DMatrix::from_element(1, 1, 5.0),
        )
        .unwrap();
        assert_relative_eq!(x[(0, 0)], -2.0, max_relative = 1e-15);
    }

    #[test]
    fn rectangular_solution_satisfies_the_equation() {
        let a = DMatrix::from_row_slice(3, 3, &[-4.0, 1.0, 0.0, 0.5, -3.0, 1.0, 0.0, 2.0, -5.0]);
        let b = DMatrix::from_row_slice(2, 2, &[-0.25, 1.0, -1.0, -0.25]);
        let c = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let x = sylvester(&a, &b, &c).unwrap();
        assert!((&a * &x + &x * &b - &c).amax() < 1e-13);
    }

    #[test]
    fn shared_eigenvalue_is_singular() {
        let a = DMatrix::from_element(1, 1, 1.0);
        let b = DMatrix::from_element(1, 1, -1.0);
        let err = sylvester(&a, &b, &DMatrix::from_element(1, 1, 1.0)).unwrap_err();
        assert_eq!(err, SolveError::Singular { stage: "sylvester" });
    }
}
