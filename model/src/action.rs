//! The exact ZOH step applied to one state vector, without forming a discretisation:
//! z(tau) = e^{A tau} z + Gamma(tau) f, Gamma(tau) = int_0^tau e^{As} ds, for a force f held
//! constant on every state (f = B u + w).
//!
//! The chain's A has ~14 n non-zeros against (4n)^2 entries, so a Taylor series of the action
//! (Al-Mohy and Higham's expmv idea) costs a few sparse products where a new dense discretisation
//! costs a (8n + n)-sized matrix exponential (seconds at n = 200). The plant takes this route for
//! the step lengths it has no discretisation cached for (see `Plant::advance`).

use nalgebra::{DMatrix, DVector};

/// A matrix in compressed sparse rows.
#[derive(Clone, Debug)]
pub struct Sparse {
    rows: usize,
    start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Sparse {
    pub fn from_dense(m: &DMatrix<f64>) -> Self {
        let mut s = Sparse {
            rows: m.nrows(),
            start: vec![0],
            col: Vec::new(),
            val: Vec::new(),
        };
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                if m[(i, j)] != 0.0 {
                    s.col.push(j);
                    s.val.push(m[(i, j)]);
                }
            }
            s.start.push(s.col.len());
        }
        s
    }

    pub fn nonzeros(&self) -> usize {
        self.val.len()
    }

    /// y = alpha M x.
    pub fn gemv(&self, y: &mut DVector<f64>, alpha: f64, x: &DVector<f64>) {
        let (x, y) = (x.as_slice(), y.as_mut_slice());
        for (yi, w) in y.iter_mut().zip(self.start.windows(2)) {
            let (cols, vals) = (&self.col[w[0]..w[1]], &self.val[w[0]..w[1]]);
            *yi = alpha * cols.iter().zip(vals).map(|(&j, &v)| v * x[j]).sum::<f64>();
        }
    }
}

/// Taylor terms beyond which a substep gives up converging (never reached: a substep's
/// ||A tau / s|| <= 1 makes the terms fall below rounding within ~20).
const MAX_TERMS: usize = 60;

/// The action of the exponential of one system matrix, with what it needs precomputed.
#[derive(Clone, Debug)]
pub struct Action {
    a: Sparse,
    /// rho with ||A^k|| <~ rho^k: substeps of length 1 / rho make the Taylor terms fall as 1/k!.
    rho: f64,
    // Scratch.
    term: DVector<f64>,
    next: DVector<f64>,
}

impl Action {
    pub fn new(a: &DMatrix<f64>) -> Self {
        let sparse = Sparse::from_dense(a);
        let rho = growth(&sparse, a.nrows());
        let n = a.nrows();
        Action {
            a: sparse,
            rho,
            term: DVector::zeros(n),
            next: DVector::zeros(n),
        }
    }

    /// Substeps a length `tau` takes.
    pub fn substeps(&self, tau: f64) -> usize {
        (tau.abs() * self.rho).ceil().max(1.0) as usize
    }

    /// Multiply-adds of one action over `tau`, estimated (for choosing the cheaper route).
    pub fn cost(&self, tau: f64) -> f64 {
        self.substeps(tau) as f64 * 20.0 * (self.a.nonzeros() + self.a.rows) as f64
    }

    /// z <- e^{A tau} z + Gamma(tau) f, tau of either sign.
    ///
    /// Per substep delta: z(delta) = z + sum_k t_k with t_1 = delta (A z + f) and
    /// t_k = (delta / k) A t_{k-1}, stopped once two consecutive terms are below rounding.
    pub fn apply(&mut self, z: &mut DVector<f64>, f: &DVector<f64>, tau: f64) {
        let s = self.substeps(tau);
        let delta = tau / s as f64;
        for _ in 0..s {
            self.a.gemv(&mut self.term, delta, z);
            self.term.axpy(delta, f, 1.0);
            *z += &self.term;
            // Terms below rounding of the sum: of z after the first term (the later terms
            // change its size by far less than its rounding).
            let tol = f64::EPSILON * 0.5 * z.amax();
            let mut small = 0;
            for k in 2..MAX_TERMS {
                self.a.gemv(&mut self.next, delta / k as f64, &self.term);
                std::mem::swap(&mut self.term, &mut self.next);
                *z += &self.term;
                if self.term.amax() <= tol {
                    small += 1;
                    if small == 2 {
                        break;
                    }
                } else {
                    small = 0;
                }
            }
        }
    }
}

/// min over p = 1..=8 of max(d_p, d_{p+1}), d_p = ||A^p||_1^{1/p} (Al-Mohy and Higham's alpha_p,
/// an upper bound on the growth of ||A^k|| that is far tighter than ||A|| for the chain, whose
/// 1-norm is dominated by K / m while its spectral radius is sqrt of it). Exact norms, from the
/// columns A^p e_j by sparse products (ns columns x 9 products).
fn growth(a: &Sparse, n: usize) -> f64 {
    const P: usize = 9;
    let mut norms = [0.0f64; P];
    let mut col = DVector::zeros(n);
    let mut next = DVector::zeros(n);
    for j in 0..n {
        col.fill(0.0);
        col[j] = 1.0;
        for norm in norms.iter_mut() {
            a.gemv(&mut next, 1.0, &col);
            std::mem::swap(&mut col, &mut next);
            *norm = norm.max(col.lp_norm(1));
        }
    }
    let d: Vec<f64> = (0..P)
        .map(|p| norms[p].powf(1.0 / (p + 1) as f64))
        .collect();
    (0..P - 1)
        .map(|p| d[p].max(d[p + 1]))
        .fold(f64::INFINITY, f64::min)
        .max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{discretize, Lti, Params};

    #[test]
    fn the_action_equals_the_dense_discretisation() {
        for (n, k1) in [(1, 4.0), (10, 4.0), (25, 4.0), (4, 1e4)] {
            let lti = Lti::new(&Params {
                actuators: n,
                k1,
                ..Params::default()
            });
            let ns = lti.states();
            let z0 = DVector::from_fn(ns, |i, _| ((i * 7 + 3) % 11) as f64 * 0.01 - 0.05);
            let f = DVector::from_fn(ns, |i, _| ((i * 5 + 1) % 13) as f64 * 0.02 - 0.1);
            let mut action = Action::new(&lti.a);
            for tau in [1e-3, 3.7e-4, 1e-9, 0.05, -2e-13] {
                let d = discretize(&lti, 0.0, tau);
                let dense = &d.ad * &z0 + &d.gamma * &f;
                let mut z = z0.clone();
                action.apply(&mut z, &f, tau);
                let err = (&z - &dense).amax() / dense.amax().max(1e-300);
                // Hundreds of substeps at k1 = 1e4 over 50 ms: rounding adds up to ~3e-12.
                assert!(err < 1e-11, "n = {n}, k1 = {k1}, tau = {tau}: {err}");
            }
        }
    }

    #[test]
    fn growth_bounds_the_chains_powers_far_below_its_norm() {
        let lti = Lti::new(&Params::default());
        let a = Sparse::from_dense(&lti.a);
        let rho = growth(&a, lti.states());
        let norm1 = (0..lti.states())
            .map(|j| lti.a.column(j).lp_norm(1))
            .fold(0.0, f64::max);
        let spectral = lti
            .a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        assert!(
            rho >= spectral && rho < norm1 / 5.0,
            "{spectral} <= {rho} << {norm1}"
        );
    }
}
