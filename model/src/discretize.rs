//! Exact zero-order-hold discretisation with the Van Loan process-noise covariance.

use crate::Lti;
use nalgebra::DMatrix;

/// `z[k+1] = Ad z[k] + Bd u[k] + w[k]`, `w[k] ~ N(0, Qd)`, for one step h with u held constant.
#[derive(Clone, Debug)]
pub struct Discrete {
    pub h: f64,
    pub ad: DMatrix<f64>,
    pub bd: DMatrix<f64>,
    /// Gamma = int_0^h e^{As} ds: the effect of a constant force on every state (Bd = Gamma B).
    pub gamma: DMatrix<f64>,
    /// Covariance of the noise accumulated over one step, int_0^h e^{As} V e^{A's} ds.
    pub qd: DMatrix<f64>,
    /// A factor L with L L' = Qd, used to draw w = L xi with xi ~ N(0, I).
    pub qd_factor: DMatrix<f64>,
}

/// Discretises `lti` for step `h` with process-noise intensity `v` I on every state.
///
/// Ad, Bd, Gamma come from exp([[A, B, I], [0, 0, 0]] h); Qd from Van Loan's exp([[-A, V], [0, A']] h) =
/// [[., F12], [0, F22]] with Ad = F22' and Qd = F22' F12.
pub fn discretize(lti: &Lti, v: f64, h: f64) -> Discrete {
    let (ns, ni) = (lti.states(), lti.inputs());
    let size = 2 * ns + ni;
    let mut m = DMatrix::zeros(size, size);
    m.view_mut((0, 0), (ns, ns)).copy_from(&lti.a);
    m.view_mut((0, ns), (ns, ni)).copy_from(&lti.b);
    m.view_mut((0, ns + ni), (ns, ns)).fill_diagonal(1.0);
    // The two exponentials are independent: the Van Loan one on a thread of its own (at
    // n = 100 each is half a second of one core, a tenth of the whole plan).
    let (e, qd) = std::thread::scope(|scope| {
        let qd = (v > 0.0).then(|| scope.spawn(|| van_loan(&lti.a, v, h)));
        let e = (m * h).exp();
        let qd = qd.map(|t| t.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        (e, qd)
    });
    let ad = e.view((0, 0), (ns, ns)).into_owned();
    let bd = e.view((0, ns), (ns, ni)).into_owned();
    let gamma = e.view((0, ns + ni), (ns, ns)).into_owned();
    let (qd, qd_factor) = qd.unwrap_or_else(|| (DMatrix::zeros(ns, ns), DMatrix::zeros(ns, ns)));
    Discrete {
        h,
        ad,
        bd,
        gamma,
        qd,
        qd_factor,
    }
}

/// Qd of intensity `v` I over `h` and its factor ([`psd_factor`]).
fn van_loan(a: &DMatrix<f64>, v: f64, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let ns = a.nrows();
    let mut vl = DMatrix::zeros(2 * ns, 2 * ns);
    vl.view_mut((0, 0), (ns, ns)).copy_from(&(-a));
    vl.view_mut((0, ns), (ns, ns)).fill_diagonal(v);
    vl.view_mut((ns, ns), (ns, ns)).copy_from(&a.transpose());
    let f = (vl * h).exp();
    let f22t = f.view((ns, ns), (ns, ns)).transpose();
    let q = &f22t * f.view((0, ns), (ns, ns));
    let q = (&q + q.transpose()) * 0.5;
    let factor = psd_factor(&q);
    (q, factor)
}

/// L with L L' = Q for a symmetric positive semi-definite Q: Cholesky when it succeeds, else the
/// eigen-factor U sqrt(max(lambda, 0)) (Qd is positive definite in exact arithmetic but can lose
/// definiteness to rounding for very short steps).
fn psd_factor(q: &DMatrix<f64>) -> DMatrix<f64> {
    if let Some(ch) = q.clone().cholesky() {
        return ch.l();
    }
    let eig = q.clone().symmetric_eigen();
    let mut u = eig.eigenvectors;
    for (j, lambda) in eig.eigenvalues.iter().enumerate() {
        u.column_mut(j).scale_mut(lambda.max(0.0).sqrt());
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;
    use nalgebra::DVector;

    /// Classical RK4 on z' = A z + B u with a fine step, as an independent reference.
    fn rk4(
        lti: &Lti,
        z0: &DVector<f64>,
        u: &DVector<f64>,
        h: f64,
        substeps: usize,
    ) -> DVector<f64> {
        let f = |z: &DVector<f64>| &lti.a * z + &lti.b * u;
        let dt = h / substeps as f64;
        let mut z = z0.clone();
        for _ in 0..substeps {
            let k1 = f(&z);
            let k2 = f(&(&z + &k1 * (dt / 2.0)));
            let k3 = f(&(&z + &k2 * (dt / 2.0)));
            let k4 = f(&(&z + &k3 * dt));
            z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        z
    }

    #[test]
    fn zoh_step_matches_fine_integration() {
        let lti = Lti::new(&Params {
            actuators: 4,
            ..Params::default()
        });
        let z0 = DVector::from_fn(16, |i, _| 0.01 * (i as f64 - 7.0));
        let u = DVector::from_vec(vec![0.3, -0.1, 0.2, 0.05]);
        for h in [1e-3, 0.01, 0.05] {
            let d = discretize(&lti, 0.0, h);
            let exact = &d.ad * &z0 + &d.bd * &u;
            let fine = rk4(&lti, &z0, &u, h, 20_000);
            let err = (&exact - &fine).amax() / fine.amax();
            assert!(err < 1e-9, "h = {h}: relative error {err}");
        }
    }

    #[test]
    fn gamma_is_the_integral_of_the_transition() {
        // A Gamma = Ad - I and Gamma B = Bd, both exact identities of int_0^h e^{As} ds.
        let lti = Lti::new(&Params {
            actuators: 3,
            ..Params::default()
        });
        let d = discretize(&lti, 0.0, 2e-3);
        let id = DMatrix::<f64>::identity(12, 12);
        assert!((&lti.a * &d.gamma - (&d.ad - id)).amax() < 1e-12);
        assert!((&d.gamma * &lti.b - &d.bd).amax() < 1e-15);
    }

    #[test]
    fn van_loan_covariance_matches_quadrature() {
        // Qd = int_0^h e^{As} V e^{A's} ds by the composite Simpson rule on a fine grid.
        let lti = Lti::new(&Params {
            actuators: 2,
            ..Params::default()
        });
        let (v, h) = (0.002, 0.01);
        let d = discretize(&lti, v, h);
        let steps = 400;
        let ds = h / steps as f64;
        let mut q = DMatrix::zeros(8, 8);
        for j in 0..=steps {
            let w = if j == 0 || j == steps {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let e = (&lti.a * (j as f64 * ds)).exp();
            q += (&e * e.transpose()) * (v * w * ds / 3.0);
        }
        let err = (&d.qd - &q).amax() / q.amax();
        assert!(err < 1e-9, "relative error {err}");
        let lt = &d.qd_factor * d.qd_factor.transpose();
        assert!((lt - &d.qd).amax() < 1e-12 * d.qd.amax().max(1e-300));
    }
}
