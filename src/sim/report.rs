//! Writing a run: CSV (`t` first, then each output by name), an SVG plot of chosen
//! outputs versus time (drawn with plotters' SVG backend), and the summary as text or JSON.

use std::fmt::Write as _;

use plotters::prelude::*;

use super::run::{SummaryValue, Trajectory};

/// The CSV text of a trajectory.
pub fn csv(traj: &Trajectory) -> String {
    csv_versus(traj, "t")
}

/// The CSV text of a trajectory whose `t` column is named `x_label` (an iteration count).
pub fn csv_versus(traj: &Trajectory, x_label: &str) -> String {
    let mut out = String::with_capacity(traj.rows.len() * 16 * (traj.names.len() + 1));
    out.push_str(x_label);
    for n in &traj.names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for (t, row) in traj.t.iter().zip(&traj.rows) {
        let _ = write!(out, "{t}");
        for v in row {
            let _ = write!(out, ",{v:e}");
        }
        out.push('\n');
    }
    out
}

fn fmt_tick(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_owned() }
}

/// The line colours, in series order.
const COLORS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// plotters writes font sizes divided by 1.24: these give 15 and 12 px in the SVG.
const TITLE_FONT: f64 = 15.0 * 1.24;
const LABEL_FONT: f64 = 12.0 * 1.24;

/// An SVG line chart of the outputs `which` versus time.
pub fn svg(traj: &Trajectory, which: &[usize], title: &str) -> String {
    svg_versus(traj, which, title, "t (s)")
}

/// The points of output `k` to draw: at most ~1800 chunks of samples, each reduced to its
/// minimum and maximum (in time order), so every sample's extremes survive while the file
/// stays small. Non-finite values (NaN, ±inf) are left out.
fn decimated(traj: &Trajectory, k: usize) -> Vec<(f64, f64)> {
    let stride = (traj.t.len() / 1800).max(1);
    let mut out = Vec::with_capacity(2 * traj.t.len() / stride + 2);
    let pts: Vec<(f64, f64)> = traj
        .t
        .iter()
        .zip(&traj.rows)
        .map(|(t, r)| (*t, r[k]))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    for chunk in pts.chunks(stride) {
        let mut mn = chunk[0];
        let mut mx = chunk[0];
        for &p in &chunk[1..] {
            if p.1 < mn.1 {
                mn = p;
            }
            if p.1 > mx.1 {
                mx = p;
            }
        }
        let (a, b) = if mn.0 <= mx.0 { (mn, mx) } else { (mx, mn) };
        out.push(a);
        if b != a {
            out.push(b);
        }
    }
    out
}

/// An SVG line chart of the outputs `which` versus the `t` column, labelled `x_label`:
/// 900×420 px, drawn with plotters' SVG backend. The y range covers the finite values only.
pub fn svg_versus(traj: &Trajectory, which: &[usize], title: &str, x_label: &str) -> String {
    let series: Vec<(&str, Vec<(f64, f64)>)> = which
        .iter()
        .map(|&k| (traj.names[k].as_str(), decimated(traj, k)))
        .collect();
    let finite_t = || traj.t.iter().copied().filter(|t| t.is_finite());
    let t0 = finite_t().next().unwrap_or(0.0);
    let t1 = finite_t().next_back().unwrap_or(1.0).max(t0 + 1e-12);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts) in &series {
        for &(_, v) in pts {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * hi.abs().max(1e-300) {
        lo -= 1.0;
        hi += 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let mut s = String::new();
    draw(
        &mut s,
        &series,
        (t0, t1),
        (lo - pad, hi + pad),
        title,
        x_label,
    )
    .expect("drawing into a String does not fail");
    s
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn draw(
    out: &mut String,
    series: &[(&str, Vec<(f64, f64)>)],
    (t0, t1): (f64, f64),
    (lo, hi): (f64, f64),
    title: &str,
    x_label: &str,
) -> DrawResult {
    let root = SVGBackend::with_string(out, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", TITLE_FONT))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    let fmt = |v: &f64| fmt_tick(*v);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .x_labels(7)
        .y_labels(7)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
        .label_style(("sans-serif", LABEL_FONT))
        .draw()?;
    // plotters draws only the left and bottom axes: frame the plotting area.
    chart
        .plotting_area()
        .draw(&Rectangle::new([(t0, lo), (t1, hi)], BLACK.stroke_width(1)))?;
    for (c, (name, pts)) in series.iter().enumerate() {
        let color = COLORS[c % COLORS.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 25, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", LABEL_FONT))
        .draw()?;
    root.present()?;
    Ok(())
}

/// The summary as aligned text.
pub fn summary_text(values: &[SummaryValue]) -> String {
    let mut out = String::new();
    for v in values {
        let value = v.value.map_or("never".to_owned(), |x| format!("{x:.6}"));
        let _ = match v.at {
            // Sample times are sums of steps: print them without the last bits' noise.
            Some(at) => writeln!(
                out,
                "  {:<24} {value} (at t = {})",
                v.name,
                (at * 1e9).round() / 1e9
            ),
            None => writeln!(out, "  {:<24} {value}", v.name),
        };
    }
    out
}
