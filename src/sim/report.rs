//! Writing a run: CSV (`t` first, then each output by name), an SVG plot of chosen
//! outputs versus time, and the summary as text or JSON.

use std::fmt::Write as _;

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

/// "Nice" tick values covering `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

fn fmt_tick(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_owned() }
}

/// An SVG line chart of the outputs `which` versus time.
pub fn svg(traj: &Trajectory, which: &[usize], title: &str) -> String {
    svg_versus(traj, which, title, "t (s)")
}

/// An SVG line chart of the outputs `which` versus the `t` column, labelled `x_label`.
pub fn svg_versus(traj: &Trajectory, which: &[usize], title: &str, x_label: &str) -> String {
    let (w, h) = (900.0, 420.0);
    let (left, right, top, bottom) = (70.0, 20.0, 40.0, 50.0);
    let colors = [
        "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    ];
    let t0 = traj.t.first().copied().unwrap_or(0.0);
    let t1 = traj.t.last().copied().unwrap_or(1.0).max(t0 + 1e-12);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for r in &traj.rows {
        for &k in which {
            lo = lo.min(r[k]);
            hi = hi.max(r[k]);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * hi.abs().max(1e-300) {
        lo -= 1.0;
        hi += 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let x = |t: f64| left + (t - t0) / (t1 - t0) * (w - left - right);
    let y = |v: f64| top + (hi - v) / (hi - lo) * (h - top - bottom);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
        w / 2.0,
        escape(title)
    );
    for tv in ticks(lo, hi) {
        let yy = y(tv);
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            w - right,
            left - 6.0,
            yy + 4.0,
            fmt_tick(tv)
        );
    }
    for tv in ticks(t0, t1) {
        let xx = x(tv);
        let _ = writeln!(
            s,
            r##"<line x1="{xx:.1}" y1="{top}" x2="{xx:.1}" y2="{:.1}" stroke="#eee"/><text x="{xx:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            h - bottom,
            h - bottom + 16.0,
            fmt_tick(tv)
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{left}" y="{top}" width="{:.1}" height="{:.1}" fill="none" stroke="black"/>"#,
        w - left - right,
        h - top - bottom
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{x_label}</text>"#,
        (left + w - right) / 2.0,
        h - 12.0
    );
    // At most ~2000 points per line keep the file small; every sample's extremes survive
    // through min/max decimation per pixel column.
    let stride = (traj.t.len() / 1800).max(1);
    for (c, &k) in which.iter().enumerate() {
        let color = colors[c % colors.len()];
        let mut path = String::new();
        for chunk in traj
            .t
            .iter()
            .zip(&traj.rows)
            .collect::<Vec<_>>()
            .chunks(stride)
        {
            let (tmin, vmin) = chunk
                .iter()
                .map(|(t, r)| (**t, r[k]))
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            let (tmax, vmax) =
                chunk
                    .iter()
                    .map(|(t, r)| (**t, r[k]))
                    .fold(
                        (0.0, f64::NEG_INFINITY),
                        |a, b| if b.1 > a.1 { b } else { a },
                    );
            let (first, second) = if tmin <= tmax {
                ((tmin, vmin), (tmax, vmax))
            } else {
                ((tmax, vmax), (tmin, vmin))
            };
            for (t, v) in [first, second] {
                let _ = write!(
                    path,
                    "{}{:.1},{:.1}",
                    if path.is_empty() { "M" } else { " L" },
                    x(t),
                    y(v)
                );
            }
        }
        let _ = writeln!(
            s,
            r#"<path d="{path}" fill="none" stroke="{color}" stroke-width="1.2"/>"#
        );
        let ly = top + 16.0 + 16.0 * c as f64;
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{color}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            w - right - 150.0,
            w - right - 125.0,
            w - right - 120.0,
            ly + 4.0,
            escape(&traj.names[k])
        );
    }
    s.push_str("</svg>\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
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
