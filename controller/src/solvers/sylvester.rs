//! Sylvester equation A X + X B = C.

use super::dense::{lu_solve, shifted_complex_solve};
use super::{accepted, check_shape, relative, SolveError};
use faer::c64;
use nalgebra::DMatrix;

/// Largest N p handled by the direct Kronecker solve (an LU of size N p), the fallback route.
pub const SYLVESTER_LIMIT: usize = 4096;

/// Solves A X + X B = C for X (N x p), scipy's `solve_sylvester` convention.
///
/// Meant for a small second dimension p, as in the reference block of the tracking problem
/// (p = 1 or 2): the real Schur form B = U T U' turns it into p shifted N x N solves, one per
/// 1x1 block of T and one complex one per 2x2 block (Bartels-Stewart with the small side only).
/// Where B's Schur iteration fails, the Kronecker system (I_p ⊗ A + B' ⊗ I_N) vec X = vec C is
/// solved directly. Solvable whenever A and -B share no eigenvalue, otherwise the system is
/// singular and a typed error is returned.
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
    let x = match SmallSide::new(b) {
        Some(side) => side
            .solve(c, |_, s, r| shifted_solve(a, s, r))
            .ok_or(SolveError::Singular { stage })?,
        None => {
            let size = n * p;
            if size > SYLVESTER_LIMIT {
                return Err(SolveError::TooLarge {
                    stage,
                    size,
                    limit: SYLVESTER_LIMIT,
                });
            }
            kronecker(a, b, c).ok_or(SolveError::Singular { stage })?
        }
    };
    sylvester_verified(a, b, c, x)
}

/// X if its relative residual in A X + X B = C passes, else the typed failure.
pub(crate) fn sylvester_verified(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    x: DMatrix<f64>,
) -> Result<DMatrix<f64>, SolveError> {
    let (ax, xb) = (a * &x, &x * b);
    let residual = relative(&(&ax + &xb - c), ax.norm() + xb.norm() + c.norm());
    if !accepted(residual) {
        return Err(SolveError::Unverified {
            stage: "sylvester",
            residual,
            asymmetry: 0.0,
            stable: true,
        });
    }
    Ok(x)
}

/// (A + s I) z = r by LU: real when s and r are, complex otherwise.
fn shifted_solve(a: &DMatrix<f64>, s: c64, r: &[c64]) -> Option<Vec<c64>> {
    if s.im != 0.0 || r.iter().any(|v| v.im != 0.0) {
        return shifted_complex_solve(a, s, r);
    }
    let mut shifted = a.clone();
    for i in 0..a.nrows() {
        shifted[(i, i)] += s.re;
    }
    let rhs = DMatrix::from_iterator(r.len(), 1, r.iter().map(|v| v.re));
    let z = lu_solve(&shifted, &rhs)?;
    Some(z.iter().map(|&v| c64::new(v, 0.0)).collect())
}

/// The small side B of A X + X B = C in real Schur form B = U T U', with one shift per
/// diagonal block of T: the equation then splits into shifted solves (A + s I) z = r.
#[derive(Clone, Debug)]
pub(crate) struct SmallSide {
    u: DMatrix<f64>,
    t: DMatrix<f64>,
    blocks: Vec<Block>,
}

/// A diagonal block of T at `start`: 1x1 with real shift t_jj, or 2x2 T_b whose `pair` (v, w)
/// has T_b [v v̄] = [v v̄] diag(s, s̄) and w the first row of [v v̄]^-1.
#[derive(Clone, Debug)]
struct Block {
    start: usize,
    shift: c64,
    pair: Option<([c64; 2], [c64; 2])>,
}

impl SmallSide {
    /// Bytes of what it keeps.
    pub(crate) fn held_bytes(&self) -> usize {
        (self.u.len() + self.t.len()) * std::mem::size_of::<f64>()
            + self.blocks.len() * std::mem::size_of::<Block>()
    }

    /// `None` when B's Schur iteration fails or a 2x2 block is not a complex pair.
    pub(crate) fn new(b: &DMatrix<f64>) -> Option<Self> {
        let p = b.nrows();
        let (u, t) = b.clone().try_schur(f64::EPSILON, 100 * p.max(10))?.unpack();
        let mut blocks = Vec::new();
        let mut j = 0;
        while j < p {
            if j + 1 < p && t[(j + 1, j)] != 0.0 {
                let (t11, t12, t21, t22) =
                    (t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
                let disc = 0.25 * (t11 - t22).powi(2) + t12 * t21;
                if disc >= 0.0 || t12 == 0.0 {
                    return None; // a standardised 2x2 Schur block has a complex pair
                }
                let s = c64::new(0.5 * (t11 + t22), (-disc).sqrt());
                // T_b v = s v with v = [t12, s - t11]; [v v̄]^-1 has first row [v̄1, -v̄0] / det,
                // det = v0 v̄1 - v̄0 v1.
                let v = [c64::new(t12, 0.0), s - t11];
                let det = v[0] * v[1].conj() - v[0].conj() * v[1];
                let w = [v[1].conj() / det, -v[0].conj() / det];
                blocks.push(Block {
                    start: j,
                    shift: s,
                    pair: Some((v, w)),
                });
                j += 2;
            } else {
                blocks.push(Block {
                    start: j,
                    shift: c64::new(t[(j, j)], 0.0),
                    pair: None,
                });
                j += 1;
            }
        }
        Some(Self { u, t, blocks })
    }

    /// The shift of each block, in the order `solve` asks for them.
    pub(crate) fn shifts(&self) -> impl Iterator<Item = c64> + '_ {
        self.blocks.iter().map(|b| b.shift)
    }

    /// X from A Y + Y T = C U, Y = X U, block column by block column from the left:
    /// (A + t I) y_j = r_j, r_j = (C U)_j - sum_{i<j} y_i t_ij, for a 1x1 block; for a 2x2
    /// block [y_j y_j+1] = 2 Re(z w') with (A + s I) z = [r_j r_j+1] v. `solve(block, s, r)`
    /// does the shifted solves; `None` when one fails.
    pub(crate) fn solve(
        &self,
        c: &DMatrix<f64>,
        mut solve: impl FnMut(usize, c64, &[c64]) -> Option<Vec<c64>>,
    ) -> Option<DMatrix<f64>> {
        let (n, p) = c.shape();
        let cu = c * &self.u;
        let mut y = DMatrix::<f64>::zeros(n, p);
        for (index, block) in self.blocks.iter().enumerate() {
            let (j, width) = (block.start, if block.pair.is_some() { 2 } else { 1 });
            let mut r = cu.columns(j, width).into_owned();
            if j > 0 {
                r -= y.columns(0, j) * self.t.view((0, j), (j, width));
            }
            match &block.pair {
                Some((v, w)) => {
                    let rhs: Vec<c64> = (0..n)
                        .map(|i| r[(i, 0)] * v[0] + r[(i, 1)] * v[1])
                        .collect();
                    let z = solve(index, block.shift, &rhs)?;
                    for i in 0..n {
                        y[(i, j)] = 2.0 * (z[i] * w[0]).re;
                        y[(i, j + 1)] = 2.0 * (z[i] * w[1]).re;
                    }
                }
                None => {
                    let rhs: Vec<c64> = r.iter().map(|&v| c64::new(v, 0.0)).collect();
                    let z = solve(index, block.shift, &rhs)?;
                    for i in 0..n {
                        y[(i, j)] = z[i].re;
                    }
                }
            }
        }
        Some(y * self.u.transpose())
    }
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
    fn schur_blocks_of_both_sizes_agree_with_the_kronecker_solve() {
        // B has a real eigenvalue and a complex pair, in a non-normal basis.
        let a = DMatrix::from_fn(6, 6, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 / 7.0 - if i == j { 4.0 } else { 0.0 }
        });
        let b = DMatrix::from_row_slice(3, 3, &[-0.5, 2.0, 0.3, -1.5, -0.1, 0.7, 0.2, 0.4, -2.0]);
        let c = DMatrix::from_fn(6, 3, |i, j| (i as f64 - j as f64).sin());
        let x = sylvester(&a, &b, &c).unwrap();
        let k = kronecker(&a, &b, &c).unwrap();
        assert!(
            (&x - &k).amax() < 1e-12 * k.amax(),
            "{:e}",
            (&x - &k).amax()
        );
    }

    #[test]
    fn shared_eigenvalue_is_singular() {
        let a = DMatrix::from_element(1, 1, 1.0);
        let b = DMatrix::from_element(1, 1, -1.0);
        let err = sylvester(&a, &b, &DMatrix::from_element(1, 1, 1.0)).unwrap_err();
        assert_eq!(err, SolveError::Singular { stage: "sylvester" });
    }
}
