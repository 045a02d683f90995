//! Statistics over seeds: mean, standard deviation and the 95% confidence interval of a metric
//! (Student's t), and the paired one-sided t-test of a claim.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A metric over runs. `sd` and the interval need two runs or more (`None` otherwise).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub n: usize,
    pub mean: f64,
    pub sd: Option<f64>,
    /// mean ± t(0.975, n - 1) sd / sqrt(n).
    pub ci95: Option<[f64; 2]>,
}

fn t_quantile(p: f64, df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df).expect("df > 0").inverse_cdf(p)
}

impl Stats {
    /// Over the finite values of `xs` (a failed metric is NaN and left out).
    pub fn of(xs: &[f64]) -> Self {
        let xs: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
        let n = xs.len();
        let mean = xs.iter().sum::<f64>() / n.max(1) as f64;
        if n < 2 {
            return Self {
                n,
                mean: if n == 0 { f64::NAN } else { mean },
                sd: None,
                ci95: None,
            };
        }
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let half = t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt();
        Self {
            n,
            mean,
            sd: Some(sd),
            ci95: Some([mean - half, mean + half]),
        }
    }

    /// "mean ± half-width" (or the mean alone for one run).
    pub fn show(&self, digits: usize) -> String {
        match self.ci95 {
            Some([lo, hi]) => format!("{:.*} ± {:.*}", digits, self.mean, digits, (hi - lo) / 2.0),
            None => format!("{:.*}", digits, self.mean),
        }
    }
}

/// The paired test of "a > b" over seeds: in how many pairs it holds, and the one-sided p-value
/// of the paired t-test (H0: mean(a - b) <= 0); `None` below two pairs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Paired {
    pub pairs: usize,
    pub holds: usize,
    pub mean_difference: f64,
    pub p_value: Option<f64>,
}

pub fn paired_greater(a: &[f64], b: &[f64]) -> Paired {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x - y)
        .filter(|d| d.is_finite())
        .collect();
    let s = Stats::of(&d);
    let holds = d.iter().filter(|&&x| x > 0.0).count();
    let p_value = s.sd.map(|sd| {
        if sd == 0.0 {
            return if s.mean > 0.0 { 0.0 } else { 1.0 };
        }
        let t = s.mean / (sd / (s.n as f64).sqrt());
        let dist = StudentsT::new(0.0, 1.0, (s.n - 1) as f64).expect("df > 0");
        1.0 - dist.cdf(t)
    });
    Paired {
        pairs: d.len(),
        holds,
        mean_difference: s.mean,
        p_value,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_and_test_match_known_values() {
        // t(0.975, 4) = 2.776445; the sample 1..5 has mean 3, sd sqrt(2.5).
        let s = Stats::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let half = 2.776445 * 2.5f64.sqrt() / 5f64.sqrt();
        assert!((s.mean - 3.0).abs() < 1e-15);
        assert!((s.sd.unwrap() - 2.5f64.sqrt()).abs() < 1e-12);
        assert!((s.ci95.unwrap()[1] - (3.0 + half)).abs() < 1e-5);
        assert_eq!(Stats::of(&[2.0]).ci95, None);
        // Differences 1, 2, 3: t = 2 / (1 / sqrt 3) = 3.4641, df 2: one-sided p = 0.03709.
        let p = paired_greater(&[2.0, 4.0, 6.0], &[1.0, 2.0, 3.0]);
        assert_eq!((p.pairs, p.holds), (3, 3));
        assert!((p.p_value.unwrap() - 0.037_089).abs() < 1e-5, "{p:?}");
        // The other direction is not supported.
        assert!(
            paired_greater(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0])
                .p_value
                .unwrap()
                > 0.9
        );
    }
}
