//! Small SVG line and bar charts with error bars: enough for the paper's figures without a
//! plotting stack.

use std::fmt::Write;

/// One curve: label, colour, and (x, mean, low, high) points: the error bar runs from low to
/// high (± 1 sd, or an interval that need not be symmetric, such as a binomial one). The
/// series label says which.
pub struct Series {
    pub label: String,
    pub colour: &'static str,
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// A point with a symmetric error bar of half-width `e`.
pub fn sym(x: f64, m: f64, e: f64) -> (f64, f64, f64, f64) {
    (x, m, m - e, m + e)
}

/// Chart size and margins (px).
const W: f64 = 720.0;
const H: f64 = 440.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 180.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

/// A y axis from 0 to a whole number of 1, 2 or 5 x 10^k steps covering `max`, so tick labels
/// are exact: (step, ticks, top value).
fn nice_axis(max: f64) -> (f64, usize, f64) {
    let raw = if max > 0.0 { max / 5.0 } else { 0.2 };
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&v| v >= raw)
        .unwrap_or(10.0 * mag);
    let ticks = (max / step - 1e-9).ceil().max(1.0) as usize;
    (step, ticks, step * ticks as f64)
}

/// Open the SVG: background, title, axes, y ticks with grid lines, and the axis labels.
fn frame(title: &str, x_label: &str, y_label: &str, y_max: f64) -> (String, f64) {
    let (step, ticks, y1) = nice_axis(y_max);
    let py = |y: f64| H - BOTTOM - y / y1 * (H - TOP - BOTTOM);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{LEFT}" y="22" font-size="15">{title}</text>"#);
    let _ = writeln!(
        s,
        r#"<line x1="{LEFT}" y1="{}" x2="{}" y2="{}" stroke="black"/>"#,
        H - BOTTOM,
        W - RIGHT,
        H - BOTTOM
    );
    let _ = writeln!(
        s,
        r#"<line x1="{LEFT}" y1="{TOP}" x2="{LEFT}" y2="{}" stroke="black"/>"#,
        H - BOTTOM
    );
    let digits = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    for k in 0..=ticks {
        let yv = step * k as f64;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{:.1}" text-anchor="end">{yv:.digits$}</text>"#,
            LEFT - 6.0,
            py(yv) + 4.0
        );
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="#ddd"/>"##,
            py(yv),
            W - RIGHT,
            py(yv)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{}" text-anchor="middle">{x_label}</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        H - 15.0
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{:.1}" transform="rotate(-90 18 {:.1})" text-anchor="middle">{y_label}</text>"#,
        (TOP + H - BOTTOM) / 2.0,
        (TOP + H - BOTTOM) / 2.0
    );
    (s, y1)
}

/// A legend entry at row `i`: a swatch (line or box) and the label.
fn legend(s: &mut String, i: usize, colour: &str, label: &str, bar: bool) {
    let ly = TOP + 20.0 + 20.0 * i as f64;
    if bar {
        let _ = writeln!(
            s,
            r#"<rect x="{}" y="{}" width="25" height="10" fill="{colour}"/>"#,
            W - RIGHT + 10.0,
            ly - 5.0
        );
    } else {
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2"/>"#,
            W - RIGHT + 10.0,
            W - RIGHT + 35.0
        );
    }
    let _ = writeln!(s, r#"<text x="{}" y="{}">{label}</text>"#, W - RIGHT + 40.0, ly + 4.0);
}

/// Render `series` on shared axes.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for &(x, m, _, hi) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y_max = y_max.max(m.max(hi));
    }
    if !x0.is_finite() || x1 <= x0 {
        x0 = 0.0;
        x1 = 1.0;
    }
    let (mut s, y1) = frame(title, x_label, y_label, y_max);
    let px = |x: f64| LEFT + (x - x0) / (x1 - x0) * (W - LEFT - RIGHT);
    let py = |y: f64| H - BOTTOM - y / y1 * (H - TOP - BOTTOM);
    // Ticks at the data's x values when there are few (the frictions a sweep ran at), else
    // evenly spaced.
    let mut xs: Vec<f64> = series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * (x1 - x0));
    if xs.len() > 12 {
        xs = (0..=5).map(|k| x0 + (x1 - x0) * k as f64 / 5.0).collect();
    }
    for xv in xs {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{xv:.2}</text>"#,
            px(xv),
            H - BOTTOM + 18.0
        );
    }
    for (i, se) in series.iter().enumerate() {
        let path: Vec<String> = se
            .points
            .iter()
            .map(|&(x, m, _, _)| format!("{:.1},{:.1}", px(x), py(m)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{}" stroke-width="2" points="{}"/>"#,
            se.colour,
            path.join(" ")
        );
        for &(x, m, lo, hi) in &se.points {
            let _ = writeln!(
                s,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}"/>"#,
                px(x),
                py(lo.max(0.0)),
                px(x),
                py(hi),
                se.colour
            );
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{}"/>"#,
                px(x),
                py(m),
                se.colour
            );
        }
        legend(&mut s, i, se.colour, &se.label, false);
    }
    s.push_str("</svg>\n");
    s
}

/// Grouped bars with error bars: `groups` along x (e.g. the cases), one bar per series in each
/// group; series points are (group index, mean, low, high).
pub fn bar_chart(title: &str, groups: &[String], y_label: &str, series: &[Series]) -> String {
    let y_max = series
        .iter()
        .flat_map(|s| s.points.iter())
        .map(|&(_, m, _, hi)| m.max(hi))
        .fold(0.0f64, f64::max);
    let (mut s, y1) = frame(title, "", y_label, y_max);
    let py = |y: f64| H - BOTTOM - y / y1 * (H - TOP - BOTTOM);
    let slot = (W - LEFT - RIGHT) / groups.len().max(1) as f64;
    let bar = slot * 0.8 / series.len().max(1) as f64;
    for (g, name) in groups.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{name}</text>"#,
            LEFT + slot * (g as f64 + 0.5),
            H - BOTTOM + 18.0
        );
    }
    for (i, se) in series.iter().enumerate() {
        for &(g, m, lo, hi) in &se.points {
            let x = LEFT + slot * (g + 0.1) + bar * i as f64;
            let _ = writeln!(
                s,
                r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/>"#,
                py(m),
                bar * 0.9,
                (py(0.0) - py(m)).max(0.0),
                se.colour
            );
            let cx = x + bar * 0.45;
            let _ = writeln!(
                s,
                r#"<line x1="{cx:.1}" y1="{:.1}" x2="{cx:.1}" y2="{:.1}" stroke="black"/>"#,
                py(lo.max(0.0)),
                py(hi)
            );
        }
        legend(&mut s, i, se.colour, &se.label, true);
    }
    s.push_str("</svg>\n");
    s
}
