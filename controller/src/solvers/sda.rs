//! Structure-preserving doubling (SDA) for the CARE A'X + XA - XSX + Q = 0.
//!
//! The Cayley transform (H - gI)^-1 (H + gI) of the Hamiltonian maps its stable eigenvalues
//! into the unit disc; written in standard symplectic form it is a discrete Riccati problem
//! X = H0 + E0' X (I + G0 X)^-1 E0 with the same stabilising X, which doubling solves with
//! error ~ rho(T)^(2^k), T = (A_cl - gI)^-1 (A_cl + gI). Every matrix is n x n, where the sign
//! function works on 2n x 2n, so one step costs about a third as much (Chu, Fan and Lin 2005).

use super::dense::{inverse, lu_solve_in_place, norm1};
use nalgebra::DMatrix;

const MAX_STEPS: usize = 60;
/// H_k changes by about ||E_k||² per step and E_k squares, so a change of 1e-8 leaves an error of
/// about 1e-16 in the new iterate: one more step would only confirm it.
const TOL: f64 = 1e-8;

/// The stabilising X, the Cayley shift g used and the number of doubling steps; `None` when A - gI or the Cayley form is
/// singular, a value is not finite, or the steps run out. The caller verifies X.
pub(crate) fn sda(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, f64, usize)> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let gamma = cayley_shift(a)?;
    let am = a - &id * gamma;
    let am_inv = inverse(&am)?;
    let w_inv = inverse(&(am.transpose() + q * &am_inv * s))?;
    let mut e = &id + w_inv.transpose() * (2.0 * gamma);
    let mut g = &am_inv * s * &w_inv * (2.0 * gamma);
    let mut h = &w_inv * q * &am_inv * (2.0 * gamma);
    // Buffers reused every step: a step then allocates nothing but inside the LU.
    let mut m = DMatrix::zeros(n, n);
    let mut y = DMatrix::zeros(n, 2 * n);
    let (mut et, mut t1, mut t2) = (e.transpose(), DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let mut dh = DMatrix::zeros(n, n);
    for step in 1..=MAX_STEPS {
        // [Y1 Y2] = (I + G H)^-1 [E G].
        m.gemm(1.0, &g, &h, 0.0);
        for i in 0..n {
            m[(i, i)] += 1.0;
        }
        y.view_mut((0, 0), (n, n)).copy_from(&e);
        y.view_mut((0, n), (n, n)).copy_from(&g);
        if !lu_solve_in_place(&m, &mut y) {
            return None;
        }
        let (y1, y2) = (y.view((0, 0), (n, n)), y.view((0, n), (n, n)));
        // dH = E' H Y1;  G += E Y2 E';  E <- E Y1.
        t1.gemm(1.0, &et, &h, 0.0);
        dh.gemm(1.0, &t1, &y1, 0.0);
        t2.gemm(1.0, &e, &y2, 0.0);
        g.gemm(1.0, &t2, &et, 1.0);
        t1.gemm(1.0, &e, &y1, 0.0);
        std::mem::swap(&mut e, &mut t1);
        e.transpose_to(&mut et);
        h += &dh;
        let change = dh.norm() / h.norm();
        if !change.is_finite() {
            return None;
        }
        if change < TOL {
            return Some((h, gamma, step));
        }
    }
    None
}

/// The Cayley shift g: near the geometric mean of A's largest and smallest eigenvalue moduli
/// (bounded by ||A||_1 and 1 / ||A^-1||_1), which balances the contraction of fast and slow
/// modes. `None` when A is singular.
pub(crate) fn cayley_shift(a: &DMatrix<f64>) -> Option<f64> {
    let gamma = (norm1(a) / norm1(&inverse(a)?)).sqrt();
    (gamma.is_finite() && gamma > 0.0).then_some(gamma)
}
