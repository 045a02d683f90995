//! The dense kernels whose cost dominates the solvers, done by faer (blocked, SIMD) on views of
//! nalgebra storage (an LU copies its input: O(n²) beside O(n³) work). nalgebra stays the API
//! type.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::solvers::{DenseSolveCore, Solve, SolveLstsq};
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{c64, Accum, Mat, MatMut, MatRef, Par};
use nalgebra::DMatrix;

pub(crate) fn view(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// C = A B, or C += A B with `add`: faer's kernels, measured 1.5x faster than nalgebra's
/// matrixmultiply on the 40 x 40 products of Phase 1, working in place on nalgebra storage.
pub(crate) fn mul_to(c: &mut DMatrix<f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, add: bool) {
    let accum = if add { Accum::Add } else { Accum::Replace };
    product(c, a, b, accum, 1.0);
}

/// C += alpha A B.
pub(crate) fn mul_to_scaled(
    c: &mut DMatrix<f64>,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
) {
    product(c, a, b, Accum::Add, alpha);
}

/// C = A B, or C += A B with `add`, where C and A B are symmetric: only the lower triangle is
/// computed, then mirrored into the upper. faer's triangular product took 0.78, 0.55 and 0.63
/// of the full product's time at n = 40, 200 and 400 (AVX2).
pub(crate) fn mul_to_symmetric(
    c: &mut DMatrix<f64>,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    add: bool,
) {
    let n = c.nrows();
    debug_assert_eq!(n, c.ncols(), "a symmetric result is square");
    let accum = if add { Accum::Add } else { Accum::Replace };
    triangular::matmul(
        MatMut::from_column_major_slice_mut(c.as_mut_slice(), n, n),
        BlockStructure::TriangularLower,
        accum,
        a,
        BlockStructure::Rectangular,
        b,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    for j in 0..n {
        for i in j + 1..n {
            c[(j, i)] = c[(i, j)];
        }
    }
}

/// A B, newly allocated.
pub(crate) fn mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(a.nrows(), b.ncols());
    mul_to(&mut c, a, b, false);
    c
}

fn product(c: &mut DMatrix<f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, accum: Accum, alpha: f64) {
    let (rows, cols) = c.shape();
    matmul(
        MatMut::from_column_major_slice_mut(c.as_mut_slice(), rows, cols),
        accum,
        a,
        b,
        alpha,
        Par::Seq,
    );
}

fn back(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Inverse and ln|det| from one LU factorisation with partial pivoting; `None` when singular.
pub(crate) fn inverse_logdet(m: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let lu = view(m).partial_piv_lu();
    let mut logdet = 0.0;
    for d in lu.U().diagonal().column_vector().iter() {
        if *d == 0.0 || !d.is_finite() {
            return None;
        }
        logdet += d.abs().ln();
    }
    let inv = back(lu.inverse().as_ref());
    inv.as_slice()
        .iter()
        .all(|v| v.is_finite())
        .then_some((inv, logdet))
}

/// The inverse by LU with partial pivoting; `None` when singular.
pub(crate) fn inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    inverse_logdet(m).map(|(inv, _)| inv)
}

/// The solution of A X = B by LU with partial pivoting; `None` when it is not finite.
pub(crate) fn lu_solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let mut x = b.clone();
    lu_solve_in_place(a, &mut x).then_some(x)
}

/// Solves A X = B in place of B by LU with partial pivoting, on the nalgebra storage; `false`
/// when the answer is not finite. The row interchanges are applied here and the two triangular
/// solves left to faer: its combined LU solve measured 3.5x slower at n = 40.
pub(crate) fn lu_solve_in_place(a: &DMatrix<f64>, b: &mut DMatrix<f64>) -> bool {
    let (rows, cols) = b.shape();
    let lu = view(a).partial_piv_lu();
    let (forward, _) = lu.P().arrays();
    let mut column = vec![0.0; rows];
    for col in b.as_mut_slice().chunks_exact_mut(rows) {
        column.copy_from_slice(col);
        for (dst, &src) in col.iter_mut().zip(forward) {
            *dst = column[src];
        }
    }
    let mut x = MatMut::from_column_major_slice_mut(b.as_mut_slice(), rows, cols);
    solve_unit_lower_triangular_in_place(lu.L(), x.as_mut(), Par::Seq);
    solve_upper_triangular_in_place(lu.U(), x.as_mut(), Par::Seq);
    b.as_slice().iter().all(|v| v.is_finite())
}

/// The inverse of a complex matrix by LU with partial pivoting; `None` when it is not finite
/// (singular). nalgebra's unblocked complex inverse took 60% of setting up Phase 1 at n = 10.
pub(crate) fn complex_inverse(m: &DMatrix<c64>) -> Option<DMatrix<c64>> {
    let lu = MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols()).partial_piv_lu();
    let inv = lu.inverse();
    let inv = DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| inv[(i, j)]);
    inv.iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
        .then_some(inv)
}

/// The solution z of (A + d I) z = r for complex d and r, by complex LU with partial
/// pivoting; `None` when it is not finite.
pub(crate) fn shifted_complex_solve(a: &DMatrix<f64>, d: c64, r: &[c64]) -> Option<Vec<c64>> {
    let n = a.nrows();
    let m = Mat::<c64>::from_fn(n, n, |i, j| {
        let v = c64::new(a[(i, j)], 0.0);
        if i == j {
            v + d
        } else {
            v
        }
    });
    let z = m
        .partial_piv_lu()
        .solve(MatRef::from_column_major_slice(r, n, 1));
    let z: Vec<c64> = (0..n).map(|i| z[(i, 0)]).collect();
    z.iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
        .then_some(z)
}

/// The least-squares solution of A X = B by Householder QR (A tall, full column rank);
/// `None` when the answer is not finite.
pub(crate) fn lstsq(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let x = back(view(a).qr().solve_lstsq(view(b)).as_ref());
    x.as_slice().iter().all(|v| v.is_finite()).then_some(x)
}

/// M = V diag(values) V⁻¹ for a real square M, with V⁻¹ formed once.
pub(crate) struct Modal {
    pub values: Vec<c64>,
    pub v: Mat<c64>,
    pub v_inv: Mat<c64>,
}

/// The eigendecomposition of `m`, or `None` when the iteration fails, or V is singular or
/// worse conditioned than `max_condition` (Frobenius norms of V and V⁻¹), or V Λ V⁻¹ misses M
/// by more than 1e-10 relative: near-defective matrices are left to callers' direct routes.
pub(crate) fn modal(m: &DMatrix<f64>, max_condition: f64) -> Option<Modal> {
    let evd = view(m).eigen().ok()?;
    let v = evd.U().to_owned();
    let values: Vec<c64> = evd.S().column_vector().iter().copied().collect();
    let v_inv = v.partial_piv_lu().inverse();
    let condition = v.norm_l2() * v_inv.norm_l2();
    if !(condition.is_finite() && condition <= max_condition) {
        return None;
    }
    let scaled = Mat::<c64>::from_fn(v.nrows(), v.ncols(), |i, j| v[(i, j)] * values[j]);
    let rebuilt = &scaled * &v_inv;
    let miss = Mat::<c64>::from_fn(m.nrows(), m.ncols(), |i, j| {
        rebuilt[(i, j)] - c64::new(m[(i, j)], 0.0)
    });
    (miss.norm_l2() <= 1e-10 * m.norm().max(f64::MIN_POSITIVE)).then_some(Modal {
        values,
        v,
        v_inv,
    })
}

/// The eigenvalues (ascending) and orthonormal eigenvectors of the symmetric `m` (its lower
/// triangle is read); `None` when the iteration does not converge. faer's: 5x faster than
/// nalgebra's at 802 x 802.
pub(crate) fn symmetric_eigen(m: &DMatrix<f64>) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let evd = view(m).self_adjoint_eigen(faer::Side::Lower).ok()?;
    let values = evd.S().column_vector().iter().copied().collect();
    let u = evd.U();
    Some((
        values,
        DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| u[(i, j)]),
    ))
}

/// The eigenvalues (ascending) of the symmetric `m` (its lower triangle is read).
pub(crate) fn symmetric_eigenvalues(m: &DMatrix<f64>) -> Option<Vec<f64>> {
    view(m).self_adjoint_eigenvalues(faer::Side::Lower).ok()
}

/// The largest eigenvalue modulus of `m`; `None` when the eigenvalue iteration does not converge.
pub(crate) fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    let ev = view(m).eigenvalues().ok()?;
    Some(ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// Whether every eigenvalue has a negative real part; `None` when the eigenvalue iteration
/// does not converge.
pub(crate) fn hurwitz_by_eigenvalues(m: &DMatrix<f64>) -> Option<bool> {
    let ev = view(m).eigenvalues().ok()?;
    Some(ev.iter().all(|z| z.re < 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_logdet_and_lstsq_agree_with_closed_forms() {
        let m = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 2.0, 3.0]);
        let (inv, logdet) = inverse_logdet(&m).unwrap();
        assert!((&m * inv - DMatrix::identity(2, 2)).amax() < 1e-15);
        assert!((logdet - 10f64.ln()).abs() < 1e-15);
        assert!(inverse_logdet(&DMatrix::zeros(2, 2)).is_none());
        // Fit of y = 1 + 2 t at t = 0, 1, 2 (exact data).
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0]);
        let b = DMatrix::from_row_slice(3, 1, &[1.0, 3.0, 5.0]);
        let x = lstsq(&a, &b).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] - 2.0).abs() < 1e-14);
    }

    #[test]
    fn lu_solve_in_place_pivots_correctly() {
        // A zero leading entry forces a row interchange; X is known.
        let a = DMatrix::from_fn(7, 7, |i, j| {
            if i == j && i == 0 {
                0.0
            } else {
                ((i * 5 + j * 3) % 7) as f64 - 3.0 + if i == j { 9.0 } else { 0.0 }
            }
        });
        let x = DMatrix::from_fn(7, 3, |i, j| (i as f64 + 1.0) * (j as f64 - 1.5));
        let mut b = &a * &x;
        assert!(lu_solve_in_place(&a, &mut b));
        assert!((&b - &x).amax() < 1e-12, "{:e}", (&b - &x).amax());
        assert!(!lu_solve_in_place(
            &DMatrix::zeros(2, 2),
            &mut DMatrix::identity(2, 2)
        ));
    }

    #[test]
    fn a_symmetric_product_is_the_full_product_mirrored_from_its_lower_half() {
        // A B' with B = A W (W symmetric) is symmetric; sizes on both sides of faer's blocking.
        for n in [1, 5, 40, 67] {
            let a = DMatrix::from_fn(n, 9, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
            let w = DMatrix::from_fn(9, 9, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
            let b = &a * &w;
            let full = &a * b.transpose();
            let mut c = DMatrix::zeros(n, n);
            mul_to_symmetric(&mut c, view(&a), view(&b).transpose(), false);
            assert!((&c - &full).amax() <= 1e-12 * full.amax(), "n = {n}");
            assert_eq!(c, c.transpose(), "exactly symmetric, n = {n}");
            let before = c.clone();
            mul_to_symmetric(&mut c, view(&a), view(&b).transpose(), true);
            assert!(
                (&c - &before * 2.0).amax() <= 1e-12 * full.amax(),
                "n = {n}"
            );
            assert_eq!(c, c.transpose(), "exactly symmetric after adding, n = {n}");
        }
    }

    #[test]
    fn hurwitz_by_eigenvalues_sees_the_sign_of_the_real_parts() {
        let damped = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.1]);
        assert_eq!(hurwitz_by_eigenvalues(&damped), Some(true));
        let unstable = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.1]);
        assert_eq!(hurwitz_by_eigenvalues(&unstable), Some(false));
    }
}
