//! Small SVG charts for the HTML report: grouped bars, a line, a histogram and a heat map,
//! each a self-contained `<svg>` element with axes, ticks and units, and no script.

use std::fmt::Write as _;

/// Escapes text for HTML and SVG.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const W: f64 = 720.0;
const H: f64 = 260.0;
const LEFT: f64 = 64.0;
const RIGHT: f64 = 16.0;
const TOP: f64 = 28.0;
const BOTTOM: f64 = 44.0;

/// 1, 2 or 5 × 10ⁿ ticks covering `lo..hi`.
fn ticks(lo: f64, hi: f64, want: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / want.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let first = (lo / step).ceil() * step;
    let mut out = Vec::new();
    let mut t = first;
    while t <= hi + step * 1e-9 && out.len() < 50 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

fn open(s: &mut String, title: &str) {
    open_sized(s, title, H);
}

fn open_sized(s: &mut String, title: &str, h: f64) {
    let _ = write!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {W} {h}" width="{W}" height="{h}" role="img" aria-label="{t}"><rect width="{W}" height="{h}" fill="#fff"/><text x="{LEFT}" y="18" font-size="13" font-weight="bold">{t}</text>"##,
        t = esc(title)
    );
}

fn y_axis(
    s: &mut String,
    lo: f64,
    hi: f64,
    label: &str,
    map: impl Fn(f64) -> f64,
    tick_label: impl Fn(f64) -> String,
) {
    y_axis_at(s, &ticks(lo, hi, 5), label, map, tick_label);
}

/// A y axis with ticks at `at` (in the axis' coordinate), each labelled by `tick_label`.
fn y_axis_at(
    s: &mut String,
    at: &[f64],
    label: &str,
    map: impl Fn(f64) -> f64,
    tick_label: impl Fn(f64) -> String,
) {
    for &t in at {
        let y = map(t);
        let _ = write!(
            s,
            r##"<line x1="{LEFT}" x2="{x2}" y1="{y:.1}" y2="{y:.1}" stroke="#e3e3e3"/><text x="{tx}" y="{ty:.1}" font-size="11" text-anchor="end">{l}</text>"##,
            x2 = W - RIGHT,
            tx = LEFT - 6.0,
            ty = y + 4.0,
            l = tick_label(t)
        );
    }
    let _ = write!(
        s,
        r#"<text x="14" y="{y}" font-size="11" transform="rotate(-90 14 {y})" text-anchor="middle">{l}</text>"#,
        y = TOP + (H - TOP - BOTTOM) / 2.0,
        l = esc(label)
    );
}

/// Grouped bars: one group per label, one bar per series `(name, colour, values)`. With
/// `log_floor` (log₁₀ of the axis' bottom) the bars stand on a logarithmic axis from there,
/// its ticks at whole decades.
pub fn bars(
    title: &str,
    labels: &[String],
    series: &[(&str, &str, Vec<f64>)],
    y_label: &str,
    log_floor: Option<f64>,
) -> String {
    let mut s = String::new();
    open(&mut s, title);
    let top = series
        .iter()
        .flat_map(|(_, _, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let plot_h = H - TOP - BOTTOM;
    // The axis runs from lo to hi in the values' own unit, or in log₁₀ of them.
    let (lo, hi, at): (f64, f64, Box<dyn Fn(f64) -> f64>) = match log_floor {
        Some(floor) => (
            floor,
            top.log10().ceil().max(floor + 1.0),
            Box::new(|v: f64| v.max(1e-300).log10()),
        ),
        None => (0.0, top * 1.05, Box::new(|v: f64| v)),
    };
    let y = |t: f64| TOP + plot_h * (1.0 - (t - lo) / (hi - lo));
    match log_floor {
        Some(_) => {
            let decades: Vec<f64> = (lo as i32..=hi as i32).map(f64::from).collect();
            y_axis_at(&mut s, &decades, y_label, y, |t| fmt_tick(10f64.powf(t)));
        }
        None => y_axis(&mut s, lo, hi, y_label, y, fmt_tick),
    }
    let n = labels.len().max(1);
    let group = (W - LEFT - RIGHT) / n as f64;
    let bw = group * 0.8 / series.len().max(1) as f64;
    for (k, (_, color, values)) in series.iter().enumerate() {
        for (i, v) in values.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let x = LEFT + group * i as f64 + group * 0.1 + bw * k as f64;
            let y0 = y(at(*v).max(lo));
            let _ = write!(
                s,
                r#"<rect x="{x:.1}" y="{y0:.1}" width="{bw:.1}" height="{h:.1}" fill="{color}"><title>{l}: {v:.4}</title></rect>"#,
                h = (plot_h - (y0 - TOP)).max(0.0),
                l = esc(&labels[i.min(labels.len().saturating_sub(1))])
            );
        }
    }
    // Labels no closer than about 40 px.
    let every = ((n as f64 * 40.0 / (W - LEFT - RIGHT)).ceil() as usize).max(1);
    for (i, l) in labels.iter().enumerate().step_by(every) {
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{y}" font-size="10" text-anchor="middle">{l}</text>"#,
            x = LEFT + group * (i as f64 + 0.5),
            y = H - BOTTOM + 14.0,
            l = esc(l)
        );
    }
    legend(&mut s, series.iter().map(|(n, c, _)| (*n, *c)));
    s.push_str("</svg>");
    s
}

fn legend<'a>(s: &mut String, items: impl Iterator<Item = (&'a str, &'a str)>) {
    let mut x = W - RIGHT - 10.0;
    let items: Vec<_> = items.collect();
    for (name, color) in items.iter().rev() {
        x -= 8.0 * name.chars().count() as f64 + 22.0;
        let _ = write!(
            s,
            r#"<rect x="{x:.1}" y="8" width="10" height="10" fill="{color}"/><text x="{tx:.1}" y="17" font-size="11">{n}</text>"#,
            tx = x + 14.0,
            n = esc(name)
        );
    }
}

/// A line through `points` (x, y); `log_y` plots log₁₀ of y.
pub fn line(
    title: &str,
    points: &[(f64, f64)],
    x_label: &str,
    y_label: &str,
    log_y: bool,
) -> String {
    let mut s = String::new();
    open(&mut s, title);
    let ys: Vec<f64> = points
        .iter()
        .map(|(_, y)| if log_y { y.max(1e-300).log10() } else { *y })
        .collect();
    let (xlo, xhi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (x, _)| {
            (l.min(*x), h.max(*x))
        });
    let (ylo, yhi) = ys
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
            (l.min(*y), h.max(*y))
        });
    if !(xlo.is_finite() && ylo.is_finite()) {
        s.push_str("</svg>");
        return s;
    }
    let (ylo, yhi) = if yhi - ylo < 1e-12 {
        (ylo - 1.0, yhi + 1.0)
    } else {
        (ylo, yhi)
    };
    let xspan = (xhi - xlo).max(1e-12);
    let plot_h = H - TOP - BOTTOM;
    let px = |x: f64| LEFT + (W - LEFT - RIGHT) * (x - xlo) / xspan;
    let py = |y: f64| TOP + plot_h * (1.0 - (y - ylo) / (yhi - ylo));
    let label = |t: f64| {
        if log_y {
            format!("1e{t:.0}")
        } else {
            fmt_tick(t)
        }
    };
    y_axis(&mut s, ylo, yhi, y_label, py, label);
    for t in ticks(xlo, xhi, 8) {
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{y}" font-size="10" text-anchor="middle">{l}</text>"#,
            x = px(t),
            y = H - BOTTOM + 14.0,
            l = fmt_tick(t)
        );
    }
    let path: Vec<String> = points
        .iter()
        .zip(&ys)
        .map(|((x, _), y)| format!("{:.1},{:.1}", px(*x), py(*y)))
        .collect();
    let _ = write!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#3a7bd5" stroke-width="2"/><text x="{cx}" y="{cy}" font-size="11" text-anchor="middle">{xl}</text></svg>"##,
        path.join(" "),
        cx = LEFT + (W - LEFT - RIGHT) / 2.0,
        cy = H - 8.0,
        xl = esc(x_label)
    );
    s
}

/// Histograms of several series over common bins.
pub fn histogram(
    title: &str,
    series: &[(&str, &str, Vec<f64>)],
    bins: usize,
    x_label: &str,
) -> String {
    let (lo, hi) = series
        .iter()
        .flat_map(|(_, _, v)| v.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    let mut s = String::new();
    open(&mut s, title);
    if !(lo.is_finite() && hi.is_finite()) || bins == 0 {
        s.push_str("</svg>");
        return s;
    }
    let width = ((hi - lo) / bins as f64).max(1e-300);
    let counts: Vec<Vec<usize>> = series
        .iter()
        .map(|(_, _, v)| {
            let mut c = vec![0; bins];
            for x in v {
                c[(((x - lo) / width) as usize).min(bins - 1)] += 1;
            }
            c
        })
        .collect();
    let top = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64 * 1.05;
    let plot_h = H - TOP - BOTTOM;
    let py = |c: f64| TOP + plot_h * (1.0 - c / top);
    y_axis(&mut s, 0.0, top, "count", py, |t| format!("{t:.0}"));
    let px = |x: f64| LEFT + (W - LEFT - RIGHT) * (x - lo) / (hi - lo).max(1e-300);
    for ((_, color, _), c) in series.iter().zip(&counts) {
        for (i, n) in c.iter().enumerate() {
            let x0 = px(lo + i as f64 * width);
            let x1 = px(lo + (i + 1) as f64 * width);
            let _ = write!(
                s,
                r#"<rect x="{x0:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{color}" fill-opacity="0.55"/>"#,
                y = py(*n as f64),
                w = (x1 - x0).max(0.5),
                h = plot_h - (py(*n as f64) - TOP)
            );
        }
    }
    for t in ticks(lo, hi, 8) {
        let _ = write!(
            s,
            r#"<text x="{x:.1}" y="{y}" font-size="10" text-anchor="middle">{l}</text>"#,
            x = px(t),
            y = H - BOTTOM + 14.0,
            l = fmt_tick(t)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{cx}" y="{cy}" font-size="11" text-anchor="middle">{xl}</text>"#,
        cx = LEFT + (W - LEFT - RIGHT) / 2.0,
        cy = H - 8.0,
        xl = esc(x_label)
    );
    legend(&mut s, series.iter().map(|(n, c, _)| (*n, *c)));
    s.push_str("</svg>");
    s
}

/// The error colour scale's colour for `t` in 0..1 (`present::ERROR_SCALE_SRGB`), as
/// `#rrggbb`.
pub fn scale_color(t: f64) -> String {
    const STOPS: [[u8; 3]; 5] = crate::present::ERROR_SCALE_SRGB;
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let c: Vec<u8> = (0..3)
        .map(|k| (f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * f).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A heat map of `values[row * n + col]` (row 0 at the bottom), NaN cells grey, with a
/// colour bar in `unit` (values multiplied by `scale` for the labels).
pub struct HeatMap<'a> {
    pub title: &'a str,
    pub n: usize,
    pub values: &'a [f64],
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub axis_labels: (&'a str, &'a str),
    /// Factor from the values to the colour bar's labels, and their unit.
    pub scale: f64,
    pub unit: &'a str,
}

pub fn heat_map(m: &HeatMap<'_>) -> String {
    let HeatMap {
        title,
        n,
        values,
        x_range,
        y_range,
        axis_labels,
        scale,
        unit,
    } = *m;
    let size = 220.0;
    let (x0, y0) = (LEFT, TOP + 4.0);
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    let mut s = String::new();
    open_sized(&mut s, title, size + 80.0);
    if n == 0 {
        s.push_str("</svg>");
        return s;
    }
    s.push_str(r#"<g shape-rendering="crispEdges">"#);
    let cell = size / n as f64;
    let close_cells = |s: &mut String| s.push_str("</g>");
    for row in 0..n {
        for col in 0..n {
            let v = values.get(row * n + col).copied().unwrap_or(f64::NAN);
            let color = if v.is_finite() && hi > lo {
                scale_color((v - lo) / (hi - lo))
            } else if v.is_finite() {
                scale_color(0.0)
            } else {
                "#bbbbbb".to_string()
            };
            let _ = write!(
                s,
                r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{w:.2}" fill="{color}"/>"#,
                x = x0 + col as f64 * cell,
                y = y0 + (n - 1 - row) as f64 * cell,
                w = cell + 0.05
            );
        }
    }
    close_cells(&mut s);
    let _ = write!(
        s,
        r#"<text x="{cx}" y="{by}" font-size="11" text-anchor="middle">{xl}: {a:.1} … {b:.1}</text><text x="12" y="{cy}" font-size="11" transform="rotate(-90 12 {cy})" text-anchor="middle">{yl}: {c:.1} … {d:.1}</text>"#,
        cx = x0 + size / 2.0,
        by = y0 + size + 16.0,
        cy = y0 + size / 2.0,
        xl = esc(axis_labels.0),
        yl = esc(axis_labels.1),
        a = x_range.0,
        b = x_range.1,
        c = y_range.0,
        d = y_range.1
    );
    // Colour bar.
    let bx = x0 + size + 40.0;
    for k in 0..40 {
        let t = k as f64 / 39.0;
        let _ = write!(
            s,
            r#"<rect x="{bx}" y="{y:.1}" width="16" height="{h:.1}" fill="{c}"/>"#,
            y = y0 + size * (1.0 - t) - size / 40.0,
            h = size / 40.0 + 0.3,
            c = scale_color(t)
        );
    }
    if lo.is_finite() {
        let _ = write!(
            s,
            r##"<text x="{tx}" y="{y1}" font-size="11">{h:.3} {unit}</text><text x="{tx}" y="{y2}" font-size="11">{l:.3} {unit}</text><rect x="{tx}" y="{y3}" width="10" height="10" fill="#bbbbbb"/><text x="{tx2}" y="{y4}" font-size="11">out of the stroke or singular</text>"##,
            tx = bx + 22.0,
            y1 = y0 + 10.0,
            y2 = y0 + size,
            h = hi * scale,
            l = lo * scale,
            unit = esc(unit),
            y3 = y0 + size + 6.0,
            tx2 = bx + 36.0,
            y4 = y0 + size + 15.0
        );
    }
    s.push_str("</svg>");
    s
}
