//! Structure-preserving doubling (SDA) for the CARE A'X + XA - XSX + Q = 0.
//!
//! The Cayley transform (H - gI)^-1 (H + gI) of the Hamiltonian maps its stable eigenvalues
//! into the unit disc; written in standard symplectic form it is a discrete Riccati problem
//! X = H0 + E0' X (I + G0 X)^-1 E0 with the same stabilising X, which doubling solves with
//! error ~ rho(T)^(2^k), T = (A_cl - gI)^-1 (A_cl + gI). Every matrix is n x n, where the sign
//! function works on 2n x 2n, so one step costs about a third as much (Chu, Fan and Lin 2005).

use super::dense::{inverse, lu_solve_in_place, mul, mul_to, mul_to_scaled, view};
use nalgebra::DMatrix;

const MAX_STEPS: usize = 60;
/// H_k changes by about ||E_k||² per step and E_k squares, so a change of 1e-8 leaves an error of
/// about 1e-16 in the new iterate: one more step would only confirm it.
const TOL: f64 = 1e-8;

/// What the doubling needs of A and Q alone: the Cayley shift g, (A - gI)^-1 and Q (A - gI)^-1.
/// Computed once where many CAREs share A and Q (Phase 1 solves one per candidate actuator set).
#[derive(Clone, Debug)]
pub(crate) struct Cayley {
    pub(crate) gamma: f64,
    am_inv: DMatrix<f64>,
    q_am_inv: DMatrix<f64>,
}

impl Cayley {
    /// `None` when A or A - gI is singular.
    pub(crate) fn new(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<Self> {
        let gamma = cayley_shift(a)?;
        let n = a.nrows();
        let am_inv = inverse(&(a - DMatrix::identity(n, n) * gamma))?;
        let q_am_inv = mul(view(q), view(&am_inv));
        Some(Self {
            gamma,
            am_inv,
            q_am_inv,
        })
    }
}

/// The stabilising X and the number of doubling steps; `None` when the Cayley form is singular,
/// a value is not finite, or the steps run out. The caller verifies X.
pub(crate) fn sda(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    cayley: &Cayley,
) -> Option<(DMatrix<f64>, usize)> {
    let n = a.nrows();
    let two_g = 2.0 * cayley.gamma;
    // W = (A - gI)' + Q (A - gI)^-1 S;  E0 = I + 2g W^-T, G0 = 2g (A - gI)^-1 S W^-1,
    // H0 = 2g W^-1 Q (A - gI)^-1.
    let mut w = mul(view(&cayley.q_am_inv), view(s));
    for j in 0..n {
        for i in 0..n {
            w[(i, j)] += a[(j, i)];
        }
        w[(j, j)] -= cayley.gamma;
    }
    let w_inv = inverse(&w)?;
    let mut e = w_inv.transpose() * two_g;
    for i in 0..n {
        e[(i, i)] += 1.0;
    }
    let mut g = mul(view(&mul(view(&cayley.am_inv), view(s))), view(&w_inv)) * two_g;
    let mut h = mul(view(&w_inv), view(&cayley.q_am_inv)) * two_g;
    // Buffers reused every step: a step then allocates nothing but inside the LU.
    let zeros = || DMatrix::zeros(n, n);
    let (mut m, mut y2, mut he, mut y1, mut dh, mut t) =
        (zeros(), zeros(), zeros(), zeros(), zeros(), zeros());
    for step in 1..=MAX_STEPS {
        // Y2 = (I + G H)^-1 G, and Y1 = (I + G H)^-1 E = E - Y2 H E (as (I + GH)^-1 = I -
        // (I + GH)^-1 G H): one solve with n right-hand sides instead of 2n.
        mul_to(&mut m, view(&g), view(&h), false);
        for i in 0..n {
            m[(i, i)] += 1.0;
        }
        y2.copy_from(&g);
        if !lu_solve_in_place(&m, &mut y2) {
            return None;
        }
        mul_to(&mut he, view(&h), view(&e), false);
        y1.copy_from(&e);
        mul_to_scaled(&mut y1, view(&y2), view(&he), -1.0);
        // dH = E' H Y1 = (H E)' Y1;  G += E Y2 E';  E <- E Y1.
        mul_to(&mut dh, view(&he).transpose(), view(&y1), false);
        mul_to(&mut t, view(&e), view(&y2), false);
        mul_to(&mut g, view(&t), view(&e).transpose(), true);
        mul_to(&mut t, view(&e), view(&y1), false);
        std::mem::swap(&mut e, &mut t);
        h += &dh;
        let change = dh.norm() / h.norm();
        if !change.is_finite() {
            return None;
        }
        if change < TOL {
            return Some((h, step));
        }
    }
    None
}

/// The Cayley shift g: the geometric mean of A's largest and smallest eigenvalue moduli, which
/// balances the contraction of fast and slow modes. Each modulus is estimated by
/// ||M^16||_F^(1/16) of A and A^-1 (four squarings each): on the paper's stiff chain, ||A||_1
/// overstates the largest modulus twelvefold and costs doubling steps. `None` when A is singular.
pub(crate) fn cayley_shift(a: &DMatrix<f64>) -> Option<f64> {
    let gamma = (spectral_radius_bound(a) / spectral_radius_bound(&inverse(a)?)).sqrt();
    (gamma.is_finite() && gamma > 0.0).then_some(gamma)
}

/// ||M^16||_F^(1/16) >= rho(M), by squarings rescaled to unit norm (no overflow).
fn spectral_radius_bound(m: &DMatrix<f64>) -> f64 {
    let mut p = m.clone();
    let mut square = DMatrix::zeros(m.nrows(), m.ncols());
    let mut log = 0.0;
    let mut power = 1.0;
    for _ in 0..4 {
        let norm = p.norm();
        if norm == 0.0 || !norm.is_finite() {
            return norm;
        }
        log += norm.ln() / power;
        p /= norm;
        mul_to(&mut square, view(&p), view(&p), false);
        std::mem::swap(&mut p, &mut square);
        power *= 2.0;
    }
    (log + p.norm().ln() / power).exp()
}
