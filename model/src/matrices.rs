//! Continuous-time state-space model z' = A z + B u, y = C z of the actuator chain.
//!
//! Masses are numbered 1..2n from the wall; actuator i owns masses 2i-1 and 2i:
//! wall -(k1,c1)- m1 =(k2,c2)= m2 -(k1,c1)- m3 =(k2,c2)= m4 ... m_2n (free end).
//! x_j is the displacement of mass j towards the wall, so a contraction gives y = x_2n > 0.

use crate::Params;
use nalgebra::{DMatrix, DVector};

/// The linear model: A (4n x 4n), B (4n x n), C (1 x 4n) picking x_2n.
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
}

/// Assembles the 2n x 2n stiffness (or damping) matrix of the chain from the external and
/// internal link coefficients: mass 1 hangs on the wall through an external link, masses 2i-1 and
/// 2i are joined by an internal link, masses 2i and 2i+1 by an external one; mass 2n is free.
pub fn chain_matrix(n: usize, external: f64, internal: f64) -> DMatrix<f64> {
    let masses = 2 * n;
    let mut k = DMatrix::zeros(masses, masses);
    k[(0, 0)] = external; // the wall link
    for j in 1..masses {
        // Link between masses j-1 and j (0-based): internal when j is odd.
        let c = if j % 2 == 1 { internal } else { external };
        k[(j - 1, j - 1)] += c;
        k[(j, j)] += c;
        k[(j - 1, j)] -= c;
        k[(j, j - 1)] -= c;
    }
    k
}

/// Force incidence E (2n x n): u_i > 0 contracts actuator i, pushing mass 2i-1 away from the wall
/// (-u_i) and mass 2i towards it (+u_i).
pub fn incidence(n: usize) -> DMatrix<f64> {
    let mut e = DMatrix::zeros(2 * n, n);
    for i in 0..n {
        e[(2 * i, i)] = -1.0;
        e[(2 * i + 1, i)] = 1.0;
    }
    e
}

impl Lti {
    /// `A = [[0, I], [-K/m~, -D/m~]]`, `B = [[0], [E/m~]]`, `C = e_2n'`, with the alpha-scaled
    /// coefficients of the equivalent single strand.
    ///
    /// Panics when `p.actuators` exceeds [`MAX_ACTUATORS`](crate::MAX_ACTUATORS) (validated
    /// parameters never do): the sizes below must not overflow.
    pub fn new(p: &Params) -> Self {
        let n = p.actuators;
        assert!(
            n <= crate::MAX_ACTUATORS,
            "Lti::new: {n} actuators, at most {} (validate the parameters first)",
            crate::MAX_ACTUATORS
        );
        let masses = 2 * n;
        let mass = p.alpha * p.m;
        let k = chain_matrix(n, p.alpha * p.k1, p.alpha * p.k2) / mass;
        let d = chain_matrix(n, p.alpha * p.c1, p.alpha * p.c2) / mass;
        let mut a = DMatrix::zeros(2 * masses, 2 * masses);
        a.view_mut((0, masses), (masses, masses))
            .fill_with_identity();
        a.view_mut((masses, 0), (masses, masses)).copy_from(&(-k));
        a.view_mut((masses, masses), (masses, masses))
            .copy_from(&(-d));
        let mut b = DMatrix::zeros(2 * masses, n);
        b.view_mut((masses, 0), (masses, n))
            .copy_from(&(incidence(n) / mass));
        let mut c = DMatrix::zeros(1, 2 * masses);
        c[(0, masses - 1)] = 1.0;
        Self { a, b, c }
    }

    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Static output per unit input, -C A^-1 B (A is Hurwitz, so invertible).
    pub fn dc_gain(&self) -> Option<DVector<f64>> {
        let x = self.a.clone().lu().solve(&self.b)?;
        Some(-(&self.c * x).row(0).transpose())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_is_hurwitz_for_the_papers_parameters() {
        let lti = Lti::new(&Params::default());
        let max_re = lti
            .a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(max_re < 0.0, "max real part {max_re}");
    }

    #[test]
    fn static_contraction_per_unit_force_is_one_over_k2() {
        // A force pair on actuator i stretches only its internal link (the free end carries no
        // load), so every mass from 2i on shifts by u / k~2: y = u / (alpha k2) for every i.
        for (n, alpha) in [(1, 1.0), (3, 2.0), (10, 1.0)] {
            let p = Params {
                actuators: n,
                alpha,
                ..Params::default()
            };
            let gain = Lti::new(&p).dc_gain().unwrap();
            for g in gain.iter() {
                assert_relative_eq!(*g, 1.0 / (alpha * p.k2), max_relative = 1e-9);
            }
        }
    }

    #[test]
    fn stiffness_matrix_is_the_chain() {
        let k = chain_matrix(2, 4.0, 1.0);
        let expected = DMatrix::from_row_slice(
            4,
            4,
            &[
                5.0, -1.0, 0.0, 0.0, //
                -1.0, 5.0, -4.0, 0.0, //
                0.0, -4.0, 5.0, -1.0, //
                0.0, 0.0, -1.0, 1.0,
            ],
        );
        assert_eq!(k, expected);
    }
}
