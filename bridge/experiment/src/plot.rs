//! PNG plots in the spirit of the paper's figures 6-13.

use esaa_cosim::run::Metric;
use esaa_cosim::trace::Trace;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

const SIZE: (u32, u32) = (1200, 520);
/// Points drawn per line at most; longer traces are decimated for drawing only.
const MAX_POINTS: usize = 3000;

fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Embedded DejaVu Sans, so plots render the same on any machine.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn stride(len: usize) -> usize {
    len.div_ceil(MAX_POINTS).max(1)
}

fn palette(i: usize) -> RGBColor {
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// Writes tracking.png, effort.png, activation.png and temperature.png into `dir`.
pub fn all(dir: &Path, title: &str, trace: &Trace) -> PlotResult {
    if trace.is_empty() {
        return Ok(());
    }
    fonts();
    tracking(&dir.join("tracking.png"), title, trace)?;
    per_actuator(
        &dir.join("effort.png"),
        title,
        "control effort u_i (cN)",
        trace,
        &trace.u,
    )?;
    per_actuator(
        &dir.join("temperature.png"),
        title,
        "temperature rise T_i",
        trace,
        &trace.temps,
    )?;
    activation(&dir.join("activation.png"), title, trace)
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn tracking(path: &Path, title: &str, tr: &Trace) -> PlotResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = *tr.t.last().unwrap();
    let (lo, hi) = bounds(tr.y.iter().chain(&tr.y_ref).chain(&tr.y_true).copied());
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: output tracking"), ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("displacement (cm)")
        .draw()?;
    let s = stride(tr.len());
    let series = |v: &[f64]| -> Vec<(f64, f64)> {
        (0..tr.len()).step_by(s).map(|k| (tr.t[k], v[k])).collect()
    };
    chart
        .draw_series(LineSeries::new(series(&tr.y), RGBColor(150, 150, 150)))?
        .label("measurement y")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RGBColor(150, 150, 150)));
    chart
        .draw_series(LineSeries::new(series(&tr.y_ref), BLUE.stroke_width(2)))?
        .label("reference y_d")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(series(&tr.y_true), RED.stroke_width(2)))?
        .label("true output y_true")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED));
    chart
        .draw_series(LineSeries::new(series(&tr.y_hat), GREEN))?
        .label("estimate y^")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], GREEN));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// One line per actuator of a row-major n-per-step column block.
fn per_actuator(path: &Path, title: &str, what: &str, tr: &Trace, values: &[f64]) -> PlotResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = *tr.t.last().unwrap();
    let (lo, hi) = bounds(values.iter().copied());
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: {what}"), ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart.configure_mesh().x_desc("t (s)").y_desc(what).draw()?;
    let s = stride(tr.len());
    for i in 0..tr.n {
        let color = palette(i);
        let pts: Vec<(f64, f64)> = (0..tr.len())
            .step_by(s)
            .map(|k| (tr.t[k], values[k * tr.n + i]))
            .collect();
        chart
            .draw_series(LineSeries::new(pts, color))?
            .label(format!("{}", i + 1))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Actuator activation timeline: a bar where g_i = 1.
fn activation(path: &Path, title: &str, tr: &Trace) -> PlotResult {
    let root = BitMapBackend::new(path, (SIZE.0, 80 + 30 * tr.n as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = *tr.t.last().unwrap();
    let h = if tr.len() > 1 { tr.t[1] - tr.t[0] } else { 1.0 };
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: actuator activation"), ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end + h, 0.5..tr.n as f64 + 0.5)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("actuator")
        .y_labels(tr.n)
        .y_label_formatter(&|v| format!("{}", v.round() as i64))
        .draw()?;
    for i in 0..tr.n {
        let color = palette(i);
        let mut k = 0;
        while k < tr.len() {
            if tr.g[k * tr.n + i] {
                let start = k;
                while k < tr.len() && tr.g[k * tr.n + i] {
                    k += 1;
                }
                let y = (i + 1) as f64;
                let t1 = tr.t[k - 1] + h;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(tr.t[start], y - 0.35), (t1, y + 0.35)],
                    color.filled(),
                )))?;
            } else {
                k += 1;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// A sweep's value of an axis as a number: numbers as they are, booleans 0/1, anything else by
/// its position among the axis's distinct values.
fn axis_number(v: &toml::Value, distinct: &[String]) -> f64 {
    match v {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(x) => *x,
        toml::Value::Boolean(b) => f64::from(u8::from(*b)),
        other => distinct
            .iter()
            .position(|d| *d == other.to_string())
            .unwrap_or(0) as f64,
    }
}

/// The metrics a sweep plots against each axis.
const SWEEP_PLOTS: [(Metric, &str); 5] = [
    (Metric::MseTrue, "MSE, true output (cm²)"),
    (Metric::MseEst, "MSE, estimate (cm²)"),
    (Metric::PeakTemperature, "peak temperature rise"),
    (Metric::MeanTemperature, "mean temperature rise"),
    (Metric::URms, "u rms (cN)"),
];

/// One finished run of a sweep as its plots need it: its value of each axis (in the axes'
/// order) and its metrics.
pub type SweepRun<'a> = (
    &'a [(String, toml::Value)],
    std::collections::BTreeMap<&'static str, f64>,
);

/// Writes {metric}_vs_{axis}.png for every plotted metric and axis, and
/// mse_vs_peak_temperature.png, from the finished runs.
pub fn sweep(dir: &Path, axes: &[String], runs: &[SweepRun]) -> PlotResult {
    if runs.is_empty() {
        return Ok(());
    }
    fonts();
    for (a, axis) in axes.iter().enumerate() {
        let mut distinct: Vec<String> = runs.iter().map(|(p, _)| p[a].1.to_string()).collect();
        distinct.sort();
        distinct.dedup();
        for (metric, label) in SWEEP_PLOTS {
            let pts: Vec<(f64, f64)> = runs
                .iter()
                .map(|(p, m)| (axis_number(&p[a].1, &distinct), m[metric.key()]))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let name = metric.key();
            let file = dir.join(format!("{name}_vs_{}.png", axis.replace('.', "_")));
            scatter(&file, &format!("{label} against {axis}"), axis, label, &pts)?;
        }
    }
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .map(|(_, m)| (m[Metric::PeakTemperature.key()], m[Metric::MseTrue.key()]))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    scatter(
        &dir.join("mse_vs_peak_temperature.png"),
        "tracking against heating, one point per run",
        "peak temperature rise",
        "MSE, true output (cm²)",
        &pts,
    )
}

fn scatter(path: &Path, title: &str, x: &str, y: &str, pts: &[(f64, f64)]) -> PlotResult {
    if pts.is_empty() {
        return Ok(());
    }
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1) = bounds(pts.iter().map(|p| p.0));
    let (y0, y1) = bounds(pts.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc(x).y_desc(y).draw()?;
    chart.draw_series(
        pts.iter()
            .map(|&p| Circle::new(p, 4, BLUE.mix(0.6).filled())),
    )?;
    root.present()?;
    Ok(())
}

/// front.png: each group of seeds at its mean peak temperature (log scale) and true MSE, with
/// its 95% confidence intervals as bars, one colour per family.
pub fn front(path: &Path, groups: &[crate::front::Group]) -> PlotResult {
    let ok = |g: &&crate::front::Group| g.peak.mean > 0.0 && g.mse.mean.is_finite();
    let shown: Vec<&crate::front::Group> = groups.iter().filter(ok).collect();
    if shown.is_empty() {
        return Ok(());
    }
    fonts();
    let ci = |s: &crate::stats::Stats| s.ci95.unwrap_or([s.mean, s.mean]);
    let (x0, x1) = shown.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), g| {
        let [a, b] = ci(&g.peak);
        (lo.min(a.max(g.peak.mean * 0.5)), hi.max(b))
    });
    let (y0, y1) = bounds(shown.iter().flat_map(|g| ci(&g.mse)));
    let mut families: Vec<&str> = shown.iter().map(|g| g.family.as_str()).collect();
    families.sort();
    families.dedup();
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "tracking against heating: mean over seeds, 95% CI",
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d((x0 * 0.9..x1 * 1.1).log_scale(), y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("peak temperature rise")
        .y_desc("MSE, true output (cm²)")
        .y_label_formatter(&|y| format!("{y:.2e}"))
        .draw()?;
    // The last family drawn lies on top: the first in name order (the paper's "full").
    for (f, family) in families.iter().enumerate().rev() {
        let colour = palette(f);
        let mine: Vec<&&crate::front::Group> =
            shown.iter().filter(|g| g.family == *family).collect();
        chart.draw_series(mine.iter().map(|g| {
            let [lo, hi] = ci(&g.mse);
            let (x, y) = (g.peak.mean, g.mse.mean);
            ErrorBar::new_vertical(x, lo, y, hi, colour.stroke_width(1), 6)
        }))?;
        chart.draw_series(mine.iter().map(|g| {
            let [lo, hi] = ci(&g.peak);
            let (x, y) = (g.peak.mean, g.mse.mean);
            ErrorBar::new_horizontal(y, lo, x, hi, colour.stroke_width(1), 6)
        }))?;
        chart
            .draw_series(
                mine.iter()
                    .map(|g| Circle::new((g.peak.mean, g.mse.mean), 4, colour.filled())),
            )?
            .label(*family)
            .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
