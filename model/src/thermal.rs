//! Per-actuator temperature, dT/dt = -a (T - T_amb) + b u² (paper eq. 30).

/// Thermal constants of one actuator (all actuators share them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thermal {
    pub a: f64,
    pub b: f64,
    pub t_amb: f64,
}

impl Thermal {
    /// The thermal constants of an array's parameters.
    pub fn of(params: &crate::Params) -> Self {
        Self {
            a: params.a,
            b: params.b,
            t_amb: params.t_amb,
        }
    }

    /// Exact solution over a step h with u held constant: T relaxes to T_ss = T_amb + b u² / a
    /// with factor e^{-a h}; `decay` is that factor, precomputed per step size. With a = 0 the
    /// actuator only accumulates heat, T += b u² h.
    ///
    /// Where a h is so small that T_ss = T_amb + b u² / a would overflow or cancel (down to
    /// a = 5e-324), the same solution is written T + (b u² - a (T - T_amb)) h phi(a h), with
    /// phi(x) = (1 - e^{-x}) / x = -expm1(-x) / x, which is exact and finite for every a >= 0.
    pub fn step(&self, t: f64, u: f64, h: f64, decay: f64) -> f64 {
        let heat = self.b * u * u;
        let x = self.a * h;
        if x < 1e-8 {
            let phi = if x > 0.0 { -(-x).exp_m1() / x } else { 1.0 };
            return t + (heat - self.a * (t - self.t_amb)) * h * phi;
        }
        if self.a > 0.0 {
            let steady = self.t_amb + heat / self.a;
            steady + (t - steady) * decay
        } else {
            t + heat * h
        }
    }

    /// e^{-a h}.
    pub fn decay(&self, h: f64) -> f64 {
        (-self.a * h).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_step_matches_the_closed_form_and_composes() {
        let th = Thermal {
            a: 0.1,
            b: 1.0,
            t_amb: 20.0,
        };
        // Two half steps equal one full step (the solution is exact, not an integrator).
        let full = th.step(25.0, 2.0, 1.0, th.decay(1.0));
        let half = th.step(
            th.step(25.0, 2.0, 0.5, th.decay(0.5)),
            2.0,
            0.5,
            th.decay(0.5),
        );
        assert!((full - half).abs() < 1e-12);
        // T(t) = T_ss + (T0 - T_ss) e^{-a t}, T_ss = 20 + 4 / 0.1 = 60.
        assert!((full - (60.0 + (25.0 - 60.0) * (-0.1f64).exp())).abs() < 1e-12);
        let no_decay = Thermal { a: 0.0, ..th };
        assert_eq!(no_decay.step(1.0, 2.0, 0.5, 1.0), 3.0);
    }

    #[test]
    fn a_vanishing_decay_rate_stays_finite_and_tends_to_no_decay() {
        // a = 5e-324 made T_ss = b u² / a infinite, and T NaN at the first step.
        for a in [5e-324, 1e-300, 1e-12] {
            let th = Thermal {
                a,
                b: 1.0,
                t_amb: 0.0,
            };
            let t = th.step(0.5, 2.0, 1e-3, th.decay(1e-3));
            assert!(t.is_finite(), "a = {a}: {t}");
            assert!((t - (0.5 + 4.0 * 1e-3)).abs() < 1e-12, "a = {a}: {t}");
        }
        // Either side of the switch, the same solution.
        let th = |a| Thermal {
            a,
            b: 1.0,
            t_amb: 1.0,
        };
        let (lo, hi) = (th(0.99e-5), th(1.01e-5));
        let (a, b) = (
            lo.step(3.0, 2.0, 1e-3, lo.decay(1e-3)),
            hi.step(3.0, 2.0, 1e-3, hi.decay(1e-3)),
        );
        // Their rates differ by 2e-7, which moves T by about 4e-10 over the step.
        assert!((a - b).abs() < 1e-9, "{a} {b}");
    }
}
