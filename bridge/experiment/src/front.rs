//! The trade-off of a sweep between heating and tracking: each group of seeds as one point,
//! peak temperature against true MSE, with the groups that dominate it. Written by every
//! sweep as front.md (a table) and plots/front.png (means with 95% CIs, one colour per family).
//!
//! Every group of a sweep runs on the same seeds, so groups are compared seed by seed: the
//! paired differences of the two figures, with their 95% intervals, never the groups' own
//! intervals side by side (which cannot see a difference smaller than the noise the seeds share).

use crate::stats::Stats;
use std::collections::BTreeMap;
use std::fmt::Write;

/// One group of seeds: what it is, its family (the value of the `selection.mode` axis, if
/// any), the two figures over its seeds, and each seed's pair (peak, MSE) by the seed's value.
pub struct Group {
    pub name: String,
    pub family: String,
    pub peak: Stats,
    pub mse: Stats,
    pub seeds: BTreeMap<String, (f64, f64)>,
}

impl Group {
    /// "family: name", the name a group goes by in another group's row.
    pub fn label(&self) -> String {
        format!("{}: {}", self.family, self.name)
    }
}

/// `a` against `b` over the seeds both ran: the paired differences a - b of peak temperature
/// and of true MSE, each as a percentage of b's mean over those seeds (mean and 95% CI).
#[derive(Clone, Debug)]
pub struct Comparison {
    pub pairs: usize,
    pub peak: Stats,
    pub mse: Stats,
}

pub fn compare(a: &Group, b: &Group) -> Comparison {
    let pairs: Vec<((f64, f64), (f64, f64))> = (a.seeds.iter())
        .filter_map(|(seed, x)| Some((*x, *b.seeds.get(seed)?)))
        .filter(|((p, m), (q, n))| [p, m, q, n].iter().all(|v| v.is_finite()))
        .collect();
    let relative = |pick: fn(&(f64, f64)) -> f64| {
        let base = pairs.iter().map(|(_, y)| pick(y)).sum::<f64>() / pairs.len().max(1) as f64;
        let d: Vec<f64> = pairs
            .iter()
            .map(|(x, y)| 100.0 * (pick(x) - pick(y)) / base)
            .collect();
        Stats::of(&d)
    };
    Comparison {
        pairs: pairs.len(),
        peak: relative(|x| x.0),
        mse: relative(|x| x.1),
    }
}

/// Whether paired differences are shown below zero (their 95% CI entirely below), or shown
/// above it; with no interval (fewer than two pairs) nothing is shown.
fn below(s: &Stats) -> bool {
    s.ci95.is_some_and(|[_, hi]| hi < 0.0)
}

fn above(s: &Stats) -> bool {
    s.ci95.is_some_and(|[lo, _]| lo > 0.0)
}

/// Whether `a` dominates `b`, by their paired differences over common seeds: cooler and no
/// worse, the paired 95% CI of one figure entirely below zero and that of the other not
/// entirely above it (a difference the seeds cannot tell from zero counts as equal).
pub fn dominates(a: &Group, b: &Group) -> bool {
    let c = compare(a, b);
    let (peak, mse) = (&c.peak, &c.mse);
    (below(peak) && !above(mse)) || (below(mse) && !above(peak))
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

/// "-1.16% [-1.47, -0.86]": a paired difference in percent.
fn percent(s: &Stats) -> String {
    match s.ci95 {
        Some([lo, hi]) => format!("{:+.2}% [{lo:+.2}, {hi:+.2}]", s.mean),
        None => format!("{:+.2}%", s.mean),
    }
}

/// front.md: one row per group, by family then peak temperature; "dominated by" names, of each
/// other family, its dominating group with the least true MSE (of the group's own family when
/// no other dominates it), with its paired differences from the row's group.
pub fn table(groups: &[Group]) -> String {
    let mut order: Vec<usize> = (0..groups.len()).collect();
    order.sort_by(|&a, &b| {
        (groups[a].family.as_str(), groups[a].peak.mean)
            .partial_cmp(&(groups[b].family.as_str(), groups[b].peak.mean))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut s = String::from(
        "Each group of seeds: mean and 95% CI. Groups are compared seed by seed: \"dominated \
         by\" names (family: group) one whose paired differences from this group over the seeds \
         both ran, in percent of this group's mean with their 95% CI, show it cooler or \
         tracking better (the CI below zero) and not worse on the other figure (that CI not \
         above zero); of each other family that has one, the one with the least true MSE.\n\n\
         | family | group | runs | peak temperature [95% CI] | MSE true, cm² [95% CI] | dominated by | its peak, paired | its MSE, paired |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for i in order {
        let g = &groups[i];
        let d = dominators(groups, i);
        // Of each other family, its dominator with the least MSE (of the group's own family
        // when no other family dominates it).
        let mut families: Vec<&str> = d
            .iter()
            .map(|&j| groups[j].family.as_str())
            .filter(|&f| f != g.family)
            .collect();
        families.sort();
        families.dedup();
        if families.is_empty() && !d.is_empty() {
            families.push(g.family.as_str());
        }
        let best: Vec<usize> = families
            .iter()
            .filter_map(|&f| {
                (d.iter().copied())
                    .filter(|&j| groups[j].family == f)
                    .min_by(|&a, &b| groups[a].mse.mean.total_cmp(&groups[b].mse.mean))
            })
            .collect();
        let column = |cell: &dyn Fn(usize, &Comparison) -> String| {
            best.iter()
                .map(|&j| cell(j, &compare(&groups[j], g)))
                .collect::<Vec<_>>()
                .join("<br>")
        };
        let by = if best.is_empty() {
            "-".to_string()
        } else {
            column(&|j, c| format!("{} ({} seeds)", groups[j].label(), c.pairs))
        };
        let peak = column(&|_, c| percent(&c.peak));
        let mse = column(&|_, c| percent(&c.mse));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {by} | {peak} | {mse} |",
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
            seeds: (peak.iter().zip(mse))
                .enumerate()
                .map(|(i, (&p, &m))| ((i + 1).to_string(), (p, m)))
                .collect(),
        }
    }

    #[test]
    fn a_group_dominates_only_cooler_no_worse_and_apart_on_one() {
        let hot = group("hot", "full", &[1.0, 1.1, 0.9], &[2.0, 2.1, 1.9]);
        let cool = group("cool", "thermal", &[0.5, 0.6, 0.4], &[2.0, 2.1, 1.9]);
        // Cooler on average but not seed by seed (0.05 cooler, 0.1 hotter, 0.05 cooler).
        let close = group("close", "thermal", &[0.95, 1.2, 0.85], &[1.9, 2.0, 1.8]);
        let worse = group("worse", "thermal", &[0.1, 0.2, 0.15], &[2.1, 2.2, 2.0]);
        assert!(dominates(&cool, &hot));
        assert!(!dominates(&hot, &cool));
        // Cooler and better on average, but the paired peak differences straddle zero; the
        // MSE is 0.1 better on every seed, and the peak is not shown worse: it dominates.
        assert!(dominates(&close, &hot));
        let noisy = group("noisy", "thermal", &[0.95, 1.2, 0.85], &[1.9, 2.3, 1.8]);
        assert!(!dominates(&noisy, &hot), "neither paired CI excludes zero");
        // Much cooler but tracks worse.
        assert!(!dominates(&worse, &hot));
        let one = group("one", "thermal", &[0.1], &[1.0]);
        assert!(!dominates(&one, &hot), "a single run has no interval");
        let groups = [hot, cool, close, worse];
        assert_eq!(dominators(&groups, 0), vec![1, 2]);
        let t = table(&groups);
        // Named with its family: the thermal group with the least MSE, "close".
        assert!(
            t.lines()
                .any(|l| l.contains("| hot |") && l.contains("| thermal: close (3 seeds) |")),
            "{t}"
        );
        assert!(
            t.lines()
                .any(|l| l.contains("| cool |") && l.ends_with("| - |  |  |")),
            "{t}"
        );
    }

    #[test]
    fn a_difference_within_the_groups_noise_is_seen_seed_by_seed() {
        // Seeds shared: peaks vary by 10% across seeds, and b runs 1% cooler on every seed at
        // the same MSE. The groups' own CIs overlap widely; the paired CI is far from zero.
        let seeds = [1.0, 1.1, 0.9, 1.05, 0.95, 1.02];
        let mse = [2.0, 2.2, 1.8, 2.1, 1.9, 2.05];
        let a = group("full", "full", &seeds, &mse);
        let cooler: Vec<f64> = seeds.iter().map(|p| p * 0.99).collect();
        let b = group("thermal", "thermal", &cooler, &mse);
        let (ga, gb) = (a.peak.ci95.unwrap(), b.peak.ci95.unwrap());
        assert!(gb[1] > ga[0], "the unpaired intervals overlap");
        let c = compare(&b, &a);
        assert_eq!(c.pairs, 6);
        assert!((c.peak.mean + 1.0).abs() < 1e-9, "{:?}", c.peak);
        assert!(dominates(&b, &a));
        assert!(!dominates(&a, &b));
    }
}
