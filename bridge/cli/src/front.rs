//! The trade-off of a sweep between heating and tracking: each group of seeds as one point,
//! peak temperature against true MSE, with the groups that dominate it. Written by every
//! sweep as front.md (a table) and plots/front.png (means with 95% CIs, one colour per family).

use crate::stats::Stats;
use std::fmt::Write;

/// One group of seeds: what it is, its family (the value of the `selection.mode` axis, if
/// any), and the two figures.
pub struct Group {
    pub name: String,
    pub family: String,
    pub peak: Stats,
    pub mse: Stats,
}

/// Whether `a` dominates `b`: a lower mean peak temperature and a true MSE no higher, with
/// the 95% confidence intervals apart on at least one of the two (the test; without
/// intervals, n = 1, nothing is apart and nothing dominates).
pub fn dominates(a: &Group, b: &Group) -> bool {
    let apart = |x: &Stats, y: &Stats| match (x.ci95, y.ci95) {
        (Some(x), Some(y)) => x[1] < y[0],
        _ => false,
    };
    a.peak.mean < b.peak.mean
        && a.mse.mean <= b.mse.mean
        && (apart(&a.peak, &b.peak) || apart(&a.mse, &b.mse))
}

/// The groups that dominate `groups[i]`, coolest first.
pub fn dominators(groups: &[Group], i: usize) -> Vec<usize> {
    let mut d: Vec<usize> = (0..groups.len())
        .filter(|&j| j != i && dominates(&groups[j], &groups[i]))
        .collect();
    d.sort_by(|&a, &b| groups[a].peak.mean.total_cmp(&groups[b].peak.mean));
    d
}

fn with_ci(s: &Stats, digits: usize) -> String {
    match s.ci95 {
        Some([lo, hi]) => format!("{:.digits$e} [{lo:.digits$e}, {hi:.digits$e}]", s.mean),
        None => format!("{:.digits$e}", s.mean),
    }
}

/// front.md: one row per group, by family then peak temperature; "dominated by" names the
/// dominating group of another family with the least true MSE (any family if none other).
pub fn table(groups: &[Group]) -> String {
    let mut order: Vec<usize> = (0..groups.len()).collect();
    order.sort_by(|&a, &b| {
        (groups[a].family.as_str(), groups[a].peak.mean)
            .partial_cmp(&(groups[b].family.as_str(), groups[b].peak.mean))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut s = String::from(
        "Each group of seeds: mean and 95% CI. \"Dominated by\": a group with a lower mean peak \
         temperature and a true MSE no higher, the CIs apart on at least one of the two.\n\n\
         | family | group | runs | peak temperature [95% CI] | MSE true, cm² [95% CI] | dominated by |\n\
         |---|---|---|---|---|---|\n",
    );
    for i in order {
        let g = &groups[i];
        let d = dominators(groups, i);
        let best = d
            .iter()
            .filter(|&&j| groups[j].family != g.family)
            .chain(&d)
            .min_by(|&&a, &&b| groups[a].mse.mean.total_cmp(&groups[b].mse.mean));
        let by = best.map_or("-".to_string(), |&j| groups[j].name.clone());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {by} |",
            g.family,
            g.name,
            g.peak.n,
            with_ci(&g.peak, 3),
            with_ci(&g.mse, 4)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(name: &str, family: &str, peak: &[f64], mse: &[f64]) -> Group {
        Group {
            name: name.into(),
            family: family.into(),
            peak: Stats::of(peak),
            mse: Stats::of(mse),
        }
    }

    #[test]
    fn a_group_dominates_only_cooler_no_worse_and_apart_on_one() {
        let hot = group("hot", "full", &[1.0, 1.1, 0.9], &[2.0, 2.1, 1.9]);
        let cool = group("cool", "thermal", &[0.5, 0.6, 0.4], &[2.0, 2.1, 1.9]);
        let close = group("close", "thermal", &[0.95, 1.05, 0.85], &[1.9, 2.0, 1.8]);
        let worse = group("worse", "thermal", &[0.1, 0.2, 0.15], &[2.1, 2.2, 2.0]);
        assert!(dominates(&cool, &hot));
        assert!(!dominates(&hot, &cool));
        // Cooler and better on average, but every interval overlaps: not apart.
        assert!(!dominates(&close, &hot));
        // Much cooler but tracks worse.
        assert!(!dominates(&worse, &hot));
        let one = group("one", "thermal", &[0.1], &[1.0]);
        assert!(!dominates(&one, &hot), "a single run has no interval");
        let groups = [hot, cool, close, worse];
        assert_eq!(dominators(&groups, 0), vec![1]);
        let t = table(&groups);
        assert!(t
            .lines()
            .any(|l| l.contains("| hot |") && l.ends_with("| cool |")));
        assert!(t
            .lines()
            .any(|l| l.contains("| cool |") && l.ends_with("| - |")));
    }
}
