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

/// What the doubling needs of A and Q alone: the Cayley shift g, (A - gI)^-1, Q (A - gI)^-1 and,
/// where Q = F'F is given by a low-rank factor, F (A - gI)^-1. Computed once where many CAREs
/// share A and Q (Phase 1 solves one per candidate actuator set).
#[derive(Clone, Debug)]
pub(crate) struct Cayley {
    pub(crate) gamma: f64,
    am_inv: DMatrix<f64>,
    q_am_inv: DMatrix<f64>,
    f_am_inv: Option<DMatrix<f64>>,
}

impl Cayley {
    /// `None` when A or A - gI is singular. `factor` is F with Q = F'F, if known.
    pub(crate) fn new(
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
        factor: Option<&DMatrix<f64>>,
    ) -> Option<Self> {
        let gamma = cayley_shift(a)?;
        let n = a.nrows();
        let am_inv = inverse(&(a - DMatrix::identity(n, n) * gamma))?;
        let q_am_inv = mul(view(q), view(&am_inv));
        let f_am_inv = factor
            .filter(|f| f.nrows() <= n / LOW_RANK)
            .map(|f| mul(view(f), view(&am_inv)));
        Some(Self {
            gamma,
            am_inv,
            q_am_inv,
            f_am_inv,
        })
    }
}

/// H_k is kept as a factor V V' while its rank is at most n / LOW_RANK: a step then costs
/// about 6 n³ flops instead of 15 n³ and needs no LU.
const LOW_RANK: usize = 4;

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
    let (w_inv, mut factor) = match &cayley.f_am_inv {
        // With Q = F'F and R = F (A - gI)^-1, W = (A - gI)' (I + R'R S), so by Woodbury with
        // the small SPD M = I + R S R' = L L': W^-1 = (A - gI)^-T - R' M^-1 R S (A - gI)^-T,
        // and H0 = 2g R' M^-1 R = V V' with V = sqrt(2g) R' L^-T. No n x n inverse.
        Some(r) => {
            let rs = mul(view(r), view(s));
            let m = DMatrix::identity(r.nrows(), r.nrows()) + mul(view(&rs), view(r).transpose());
            let chol = m.cholesky()?;
            let correction = chol.solve(&mul(view(&rs), view(&cayley.am_inv).transpose()));
            let mut w_inv = cayley.am_inv.transpose();
            mul_to_scaled(&mut w_inv, view(r).transpose(), view(&correction), -1.0);
            let v = chol.l().solve_lower_triangular(r)?.transpose() * two_g.sqrt();
            (w_inv, Some(v))
        }
        None => {
            let mut w = mul(view(&cayley.q_am_inv), view(s));
            for j in 0..n {
                for i in 0..n {
                    w[(i, j)] += a[(j, i)];
                }
                w[(j, j)] -= cayley.gamma;
            }
            (inverse(&w)?, None)
        }
    };
    let mut e = w_inv.transpose() * two_g;
    for i in 0..n {
        e[(i, i)] += 1.0;
    }
    let mut g = mul(view(&mul(view(&cayley.am_inv), view(s))), view(&w_inv)) * two_g;
    let mut h = match &factor {
        Some(_) => DMatrix::zeros(n, n),
        None => mul(view(&w_inv), view(&cayley.q_am_inv)) * two_g,
    };
    let mut steps = 0;
    while let Some(v) = factor.take() {
        steps += 1;
        let (v, change) = low_rank_step(&mut e, &mut g, v)?;
        if change < TOL || v.ncols() > n / LOW_RANK {
            mul_to(&mut h, view(&v), view(&v).transpose(), false);
            if change < TOL {
                return Some((h, steps));
            }
        } else {
            factor = Some(v);
        }
        if steps == MAX_STEPS {
            return None;
        }
    }
    // Buffers reused every step: a step then allocates nothing but inside the LU.
    let zeros = || DMatrix::zeros(n, n);
    let (mut m, mut y2, mut he, mut y1, mut dh, mut t) =
        (zeros(), zeros(), zeros(), zeros(), zeros(), zeros());
    for step in steps + 1..=MAX_STEPS {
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

/// One doubling step with H = V V' (V thin), by the push-through identities with the small
/// SPD M = I + V' G V >= I:
///   (I + G H)^-1 G = G - G V M^-1 V' G,   (I + G H)^-1 E = E - G V M^-1 V' E,
///   E' H (I + G H)^-1 E = Z Z' with Z = E' V L^-T, M = L L'.
/// Updates E and G, returns the new factor [V Z] and the relative change ||ZZ'|| / ||H_new||.
fn low_rank_step(
    e: &mut DMatrix<f64>,
    g: &mut DMatrix<f64>,
    v: DMatrix<f64>,
) -> Option<(DMatrix<f64>, f64)> {
    let (n, r) = v.shape();
    let gv = mul(view(g), view(&v));
    let m = DMatrix::identity(r, r) + mul(view(&v).transpose(), view(&gv));
    let chol = m.cholesky()?;
    let vte = mul(view(&v).transpose(), view(e));
    let mut y2 = g.clone();
    mul_to_scaled(&mut y2, view(&gv), view(&chol.solve(&gv.transpose())), -1.0);
    let mut y1 = e.clone();
    mul_to_scaled(&mut y1, view(&gv), view(&chol.solve(&vte)), -1.0);
    let z = chol.l().solve_lower_triangular(&vte)?.transpose();
    let t = mul(view(e), view(&y2));
    mul_to(g, view(&t), view(e).transpose(), true);
    *e = mul(view(e), view(&y1));
    let mut next = DMatrix::zeros(n, 2 * r);
    next.view_mut((0, 0), (n, r)).copy_from(&v);
    next.view_mut((0, r), (n, r)).copy_from(&z);
    // ||V V'||_F = ||V' V||_F: the change is measured on r x r Gram matrices.
    let dz = mul(view(&z).transpose(), view(&z)).norm();
    let change = dz / mul(view(&next).transpose(), view(&next)).norm();
    change.is_finite().then_some((next, change))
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
