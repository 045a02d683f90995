//! Structure-preserving doubling (SDA) for the CARE A'X + XA - XSX + Q = 0.
//!
//! The Cayley transform (H - gI)^-1 (H + gI) of the Hamiltonian maps its stable eigenvalues
//! into the unit disc; written in standard symplectic form it is a discrete Riccati problem
//! X = H0 + E0' X (I + G0 X)^-1 E0 with the same stabilising X, which doubling solves with
//! error ~ rho(T)^(2^k), T = (A_cl - gI)^-1 (A_cl + gI). Every matrix is n x n, where the sign
//! function works on 2n x 2n, so one step costs about a third as much (Chu, Fan and Lin 2005).
//! G_k and H_k start with the ranks of S and Q and at most double each step; while they are thin
//! they are kept as factors, and a step costs O(n² r) beside the one product E E.

use super::dense::{
    inverse, lu_solve_in_place, mul, mul_to, mul_to_scaled, mul_to_symmetric, view,
};
use nalgebra::DMatrix;

const MAX_STEPS: usize = 60;
/// H_k changes by about ||E_k||² per step and E_k squares, so a change of 1e-8 leaves an error of
/// about 1e-16 in the new iterate: one more step would only confirm it.
const TOL: f64 = 1e-8;

/// What the doubling needs of A and Q alone: the Cayley shift g, (A - gI)^-1 and Q's side of
/// the start. Computed once where many CAREs share A and Q (Phase 1 solves one per candidate
/// actuator set).
#[derive(Clone, Debug)]
pub(crate) struct Cayley {
    pub(crate) gamma: f64,
    am_inv: DMatrix<f64>,
    q_side: QSide,
}

/// Q as the doubling's start uses it.
#[derive(Clone, Debug)]
enum QSide {
    /// R = F (A - gI)^-1, where Q = F'F is given by a thin factor F.
    Factor(DMatrix<f64>),
    /// Q (A - gI)^-1.
    Dense(DMatrix<f64>),
}

impl Cayley {
    /// Bytes of the matrices it keeps.
    pub(crate) fn held_bytes(&self) -> usize {
        let (QSide::Factor(side) | QSide::Dense(side)) = &self.q_side;
        (self.am_inv.len() + side.len()) * std::mem::size_of::<f64>()
    }

    /// `None` when A or A - gI is singular. `factor` is F with Q = F'F, if known.
    pub(crate) fn new(
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
        factor: Option<&DMatrix<f64>>,
    ) -> Option<Self> {
        let gamma = cayley_shift(a)?;
        let n = a.nrows();
        let am_inv = inverse(&(a - DMatrix::identity(n, n) * gamma))?;
        let q_side = match factor.filter(|f| f.nrows() <= n / LOW_RANK) {
            Some(f) => QSide::Factor(mul(view(f), view(&am_inv))),
            None => QSide::Dense(mul(view(q), view(&am_inv))),
        };
        Some(Self {
            gamma,
            am_inv,
            q_side,
        })
    }
}

impl Cayley {
    /// The Cayley transform T = (A_cl - gI)^-1 (A_cl + gI) = I + 2g (A_cl - gI)^-1 of the
    /// closed loop A_cl = A - D W' (W = X D), from (A - gI)^-1 by Woodbury: with
    /// P = (A - gI)^-1 D and the k x k C = I - W' P, (A_cl - gI)^-1 = (A - gI)^-1 + P C^-1 W'
    /// (A - gI)^-1. Where A - gI is ill-conditioned (A has an eigenvalue near g) the update
    /// cancels, so Y = (A_cl - gI)^-1 is only taken when ||(A_cl - gI) Y - I||_F <= 1e-8: one
    /// product beside the LU and the two triangular solves it replaces. `None` otherwise.
    pub(crate) fn closed_loop(
        &self,
        a: &DMatrix<f64>,
        d: &DMatrix<f64>,
        w: &DMatrix<f64>,
    ) -> Option<DMatrix<f64>> {
        let n = self.am_inv.nrows();
        let p = mul(view(&self.am_inv), view(d));
        let wm = mul(view(w).transpose(), view(&self.am_inv));
        let mut c = -mul(view(w).transpose(), view(&p));
        for i in 0..c.nrows() {
            c[(i, i)] += 1.0;
        }
        let c_inv_wm = c.lu().solve(&wm)?;
        let mut y = self.am_inv.clone();
        mul_to_scaled(&mut y, view(&p), view(&c_inv_wm), 1.0);
        // (A_cl - gI) Y - I = A Y - g Y - D (W' Y) - I.
        let mut check = mul(view(a), view(&y));
        check -= &y * self.gamma;
        mul_to_scaled(
            &mut check,
            view(d),
            view(&mul(view(w).transpose(), view(&y))),
            -1.0,
        );
        for i in 0..n {
            check[(i, i)] -= 1.0;
        }
        let miss = check.norm();
        if miss.is_nan() || miss > 1e-8 {
            return None;
        }
        let mut t = y * (2.0 * self.gamma);
        for i in 0..n {
            t[(i, i)] += 1.0;
        }
        Some(t)
    }
}

/// G_k = U U' and H_k = V V' are kept as thin factors while their ranks are at most
/// n / LOW_RANK. A step with H factored costs about 6 n³ + 10 n² r flops instead of 17 n³ and
/// needs no LU; with both factored, 2 n³ + O(n² (p + r)). n / 2 measured fastest on the paper
/// chain (n = 40: ranks 1, 2, 4, 8, 16 factored, then dense).
pub(crate) const LOW_RANK: usize = 2;

/// The stabilising X and the number of doubling steps; `None` when the Cayley form is singular,
/// a value is not finite, or the steps run out. `d` is a factor of S = D D', if known. The
/// caller verifies X.
pub(crate) fn sda(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    d: Option<&DMatrix<f64>>,
    cayley: &Cayley,
) -> Option<(DMatrix<f64>, usize)> {
    let n = a.nrows();
    let limit = n / LOW_RANK;
    let two_g = 2.0 * cayley.gamma;
    // W = (A - gI)' + Q (A - gI)^-1 S;  E0 = I + 2g W^-T, G0 = 2g (A - gI)^-1 S W^-1,
    // H0 = 2g W^-1 Q (A - gI)^-1.
    let (w_inv, mut factors, h) = match &cayley.q_side {
        // With Q = F'F and R = F (A - gI)^-1, W = (A - gI)' (I + R'R S), so by Woodbury with
        // the small SPD M = I + R S R' = L L': W^-1 = (A - gI)^-T - R' M^-1 R S (A - gI)^-T,
        // and H0 = 2g R' M^-1 R = V V' with V = sqrt(2g) (L^-1 R)'. No n x n inverse.
        // With S = D D' too, G0 = 2g P N^-1 P' = U U' with P = (A - gI)^-1 D,
        // N = I + (R D)'(R D) = L_N L_N', U = sqrt(2g) P L_N^-T.
        QSide::Factor(r) => {
            let rs = mul(view(r), view(s));
            let m = DMatrix::identity(r.nrows(), r.nrows()) + mul(view(&rs), view(r).transpose());
            let l_inv = cholesky_factor_inverse(m)?;
            let lr = mul(view(&l_inv), view(r));
            let lrs = mul(view(&l_inv), view(&rs));
            let lrs_am = mul(view(&lrs), view(&cayley.am_inv).transpose());
            let mut w_inv = cayley.am_inv.transpose();
            mul_to_scaled(&mut w_inv, view(&lr).transpose(), view(&lrs_am), -1.0);
            let v = lr.transpose() * two_g.sqrt();
            match d.filter(|d| d.ncols() <= limit) {
                Some(d) => {
                    let rd = mul(view(r), view(d));
                    let nm = DMatrix::identity(d.ncols(), d.ncols())
                        + mul(view(&rd).transpose(), view(&rd));
                    let ln_inv = cholesky_factor_inverse(nm)?;
                    let p = mul(view(&cayley.am_inv), view(d));
                    let u = mul(view(&p), view(&ln_inv).transpose()) * two_g.sqrt();
                    (w_inv, Factors::Both(u, v), DMatrix::zeros(n, n))
                }
                None => (w_inv, Factors::H(v), DMatrix::zeros(n, n)),
            }
        }
        QSide::Dense(q_am_inv) => {
            let mut w = mul(view(q_am_inv), view(s));
            for j in 0..n {
                for i in 0..n {
                    w[(i, j)] += a[(j, i)];
                }
                w[(j, j)] -= cayley.gamma;
            }
            let w_inv = inverse(&w)?;
            let h = mul(view(&w_inv), view(q_am_inv)) * two_g;
            (w_inv, Factors::Dense, h)
        }
    };
    let mut e = w_inv.transpose() * two_g;
    for i in 0..n {
        e[(i, i)] += 1.0;
    }
    let g = match &factors {
        Factors::Both(..) => DMatrix::zeros(n, n),
        _ => mul(view(&mul(view(&cayley.am_inv), view(s))), view(&w_inv)) * two_g,
    };
    let mut it = Doubling::new(e, g, h);
    for step in 1..=MAX_STEPS {
        let change;
        (factors, change) = match factors {
            Factors::Both(u, v) => {
                let (u, v, change) = it.factored_step(&u, &v)?;
                if u.ncols() > limit || v.ncols() > limit {
                    mul_to_symmetric(&mut it.g, view(&u), view(&u).transpose(), false);
                    (Factors::H(v), change)
                } else {
                    (Factors::Both(u, v), change)
                }
            }
            Factors::H(v) => {
                let (v, change) = it.low_rank_step(&v)?;
                (Factors::H(v), change)
            }
            Factors::Dense => (Factors::Dense, it.step()?),
        };
        if let Factors::H(v) = &factors {
            if change < TOL || v.ncols() > limit {
                mul_to_symmetric(&mut it.h, view(v), view(v).transpose(), false);
                factors = Factors::Dense;
            }
        }
        if change < TOL {
            if let Factors::Both(_, v) = &factors {
                mul_to_symmetric(&mut it.h, view(v), view(v).transpose(), false);
            }
            return Some((it.h, step));
        }
    }
    None
}

/// Which doubling iterates are held as thin factors (G = U U', H = V V').
enum Factors {
    Both(DMatrix<f64>, DMatrix<f64>),
    H(DMatrix<f64>),
    Dense,
}

/// The doubling iterates E, G, H and the buffers a step works in (a dense step allocates
/// nothing but inside the LU).
struct Doubling {
    e: DMatrix<f64>,
    g: DMatrix<f64>,
    h: DMatrix<f64>,
    m: DMatrix<f64>,
    y1: DMatrix<f64>,
    y2: DMatrix<f64>,
    he: DMatrix<f64>,
    t: DMatrix<f64>,
}

impl Doubling {
    fn new(e: DMatrix<f64>, g: DMatrix<f64>, h: DMatrix<f64>) -> Self {
        let zeros = || DMatrix::zeros(e.nrows(), e.nrows());
        Self {
            m: zeros(),
            y1: zeros(),
            y2: zeros(),
            he: zeros(),
            t: zeros(),
            e,
            g,
            h,
        }
    }

    /// One step; returns the relative change of H.
    ///   Y2 = (I + G H)^-1 G, and Y1 = (I + G H)^-1 E = E - Y2 H E (as (I + GH)^-1 = I -
    ///   (I + GH)^-1 G H): one solve with n right-hand sides instead of 2n.
    ///   H += E' H Y1 = (H E)' Y1;  G += E Y2 E';  E <- E Y1.
    fn step(&mut self) -> Option<f64> {
        let n = self.e.nrows();
        mul_to(&mut self.m, view(&self.g), view(&self.h), false);
        for i in 0..n {
            self.m[(i, i)] += 1.0;
        }
        self.y2.copy_from(&self.g);
        if !lu_solve_in_place(&self.m, &mut self.y2) {
            return None;
        }
        mul_to(&mut self.he, view(&self.h), view(&self.e), false);
        self.y1.copy_from(&self.e);
        mul_to_scaled(&mut self.y1, view(&self.y2), view(&self.he), -1.0);
        // m is free again: it takes the change of H, E' H (I + G H)^-1 E, which is symmetric.
        mul_to_symmetric(
            &mut self.m,
            view(&self.he).transpose(),
            view(&self.y1),
            false,
        );
        self.h += &self.m;
        let change = self.m.norm() / self.h.norm();
        if change >= TOL {
            self.update_e_and_g(); // not needed after the last step
        }
        change.is_finite().then_some(change)
    }

    /// The step with H = V V' (V thin), by the push-through identities with the small SPD
    /// M = I + V' G V = L L' (M >= I), G^ = G V L^-T and Z^ = L^-1 V' E:
    ///   (I + G H)^-1 G = G - G^ G^',   (I + G H)^-1 E = E - G^ Z^,   E' H (I + G H)^-1 E = Z^' Z^.
    /// Returns the new factor [V Z^'] and the relative change ||Z^' Z^|| / ||H_new||.
    fn low_rank_step(&mut self, v: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
        let (n, r) = v.shape();
        let gv = mul(view(&self.g), view(v));
        let m = DMatrix::identity(r, r) + mul(view(v).transpose(), view(&gv));
        let l_inv = cholesky_factor_inverse(m)?;
        let g_hat = mul(view(&gv), view(&l_inv).transpose());
        let vte = mul(view(v).transpose(), view(&self.e));
        let z_hat = mul(view(&l_inv), view(&vte));
        self.y2.copy_from(&self.g);
        mul_to_scaled(&mut self.y2, view(&g_hat), view(&g_hat).transpose(), -1.0);
        self.y1.copy_from(&self.e);
        mul_to_scaled(&mut self.y1, view(&g_hat), view(&z_hat), -1.0);
        self.update_e_and_g();
        let mut next = DMatrix::zeros(n, 2 * r);
        next.view_mut((0, 0), (n, r)).copy_from(v);
        next.view_mut((0, r), (n, r)).copy_from(&z_hat.transpose());
        // ||V V'||_F = ||V' V||_F: the change is measured on the small Gram matrices.
        let change = mul(view(&z_hat), view(&z_hat).transpose()).norm()
            / mul(view(&next).transpose(), view(&next)).norm();
        change.is_finite().then_some((next, change))
    }

    /// The step with G = U U' and H = V V' both thin (ranks p, r): with C = U'V,
    /// M = I + C'C = L L' and Z^ = L^-1 V'E as in [`Self::low_rank_step`],
    ///   G_new = U U' + (E U) (I + C C')^-1 (E U)'  (Woodbury: I - C M^-1 C' = (I + C C')^-1),
    ///   E_new = E (E - G V M^-1 V' E) = E E - (E U C L^-T) Z^,   H_new = V V' + Z^' Z^.
    /// Only E E is an n x n product. Returns the new factors and the relative change of H.
    fn factored_step(
        &mut self,
        u: &DMatrix<f64>,
        v: &DMatrix<f64>,
    ) -> Option<(DMatrix<f64>, DMatrix<f64>, f64)> {
        let ((n, p), r) = (u.shape(), v.ncols());
        let c = mul(view(u).transpose(), view(v));
        let l_inv =
            cholesky_factor_inverse(DMatrix::identity(r, r) + mul(view(&c).transpose(), view(&c)))?;
        let l2_inv =
            cholesky_factor_inverse(DMatrix::identity(p, p) + mul(view(&c), view(&c).transpose()))?;
        let z_hat = mul(view(&l_inv), view(&mul(view(v).transpose(), view(&self.e))));
        let eu = mul(view(&self.e), view(u));
        let euc = mul(view(&eu), view(&mul(view(&c), view(&l_inv).transpose())));
        mul_to(&mut self.t, view(&self.e), view(&self.e), false);
        mul_to_scaled(&mut self.t, view(&euc), view(&z_hat), -1.0);
        std::mem::swap(&mut self.e, &mut self.t);
        let mut next_u = DMatrix::zeros(n, 2 * p);
        next_u.view_mut((0, 0), (n, p)).copy_from(u);
        next_u
            .view_mut((0, p), (n, p))
            .copy_from(&mul(view(&eu), view(&l2_inv).transpose()));
        let mut next_v = DMatrix::zeros(n, 2 * r);
        next_v.view_mut((0, 0), (n, r)).copy_from(v);
        next_v
            .view_mut((0, r), (n, r))
            .copy_from(&z_hat.transpose());
        let change = mul(view(&z_hat), view(&z_hat).transpose()).norm()
            / mul(view(&next_v).transpose(), view(&next_v)).norm();
        change.is_finite().then_some((next_u, next_v, change))
    }

    /// G += E Y2 E' (symmetric: Y2 = (I + G H)^-1 G is);  E <- E Y1.
    fn update_e_and_g(&mut self) {
        mul_to(&mut self.t, view(&self.e), view(&self.y2), false);
        mul_to_symmetric(&mut self.g, view(&self.t), view(&self.e).transpose(), true);
        mul_to(&mut self.t, view(&self.e), view(&self.y1), false);
        std::mem::swap(&mut self.e, &mut self.t);
    }
}

/// L^-1 for the Cholesky factor L of a small SPD matrix (then applied by products).
fn cholesky_factor_inverse(m: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let r = m.nrows();
    m.cholesky()?
        .l()
        .solve_lower_triangular(&DMatrix::identity(r, r))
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
