//! Bar, stacked-bar and spread charts as inline SVG: axes, ticks, labels and a legend, with
//! text left to the browser's fonts.

use std::fmt::Write;

const W: f64 = 640.0;
const H: f64 = 300.0;
const LEFT: f64 = 64.0;
const RIGHT: f64 = 16.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 48.0;

/// A named series with its colour.
pub struct Series<'a> {
    pub name: &'a str,
    pub color: &'a str,
}

/// Five numbers of a distribution: 5th, 25th, 50th, 75th and 95th percentiles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub p05: f64,
    pub p25: f64,
    pub p50: f64,
    pub p75: f64,
    pub p95: f64,
}

impl Spread {
    /// Percentiles by linear interpolation between order statistics; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            if i + 1 < v.len() { v[i] * (1.0 - f) + v[i + 1] * f } else { v[i] }
        };
        Some(Spread { p05: at(0.05), p25: at(0.25), p50: at(0.5), p75: at(0.75), p95: at(0.95) })
    }
}

/// Text for SVG and HTML: `&`, `<`, `>` and `"` escaped.
pub(super) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Ticks at 1, 2 or 5 × 10^k covering [0, max].
fn linear_ticks(max: f64) -> (f64, Vec<f64>) {
    let max = if max > 0.0 && max.is_finite() { max } else { 1.0 };
    let raw = max / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|s| *s >= raw).unwrap_or(10.0 * magnitude);
    let top = (max / step).ceil() * step;
    let count = (top / step).round() as usize;
    (top, (0..=count).map(|i| i as f64 * step).collect())
}

fn tick_label(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

struct Frame {
    svg: String,
}

impl Frame {
    fn new(title: &str, figure: &str) -> Frame {
        let mut svg = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\" data-figure=\"{}\" viewBox=\"0 0 {W} {H}\" width=\"{W}\" height=\"{H}\" font-family=\"sans-serif\" font-size=\"11\">",
            escape(figure)
        );
        let _ = write!(svg, "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{}</text>", W / 2.0, escape(title));
        Frame { svg }
    }

    fn y_axis(&mut self, ticks: &[(f64, String)], label: &str) {
        for (y, text) in ticks {
            let _ = write!(
                self.svg,
                "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                W - RIGHT,
                LEFT - 6.0,
                y + 4.0,
                escape(text)
            );
        }
        let _ = write!(
            self.svg,
            "<line x1=\"{LEFT}\" x2=\"{LEFT}\" y1=\"{TOP}\" y2=\"{}\" stroke=\"#333\"/><line x1=\"{LEFT}\" x2=\"{}\" y1=\"{}\" y2=\"{}\" stroke=\"#333\"/>",
            H - BOTTOM,
            W - RIGHT,
            H - BOTTOM,
            H - BOTTOM
        );
        let _ = write!(
            self.svg,
            "<text transform=\"translate(14 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            (TOP + H - BOTTOM) / 2.0,
            escape(label)
        );
    }

    fn x_labels(&mut self, categories: &[String]) {
        let slot = Columns::new(categories.len(), 1).slot;
        for (i, c) in categories.iter().enumerate() {
            let x = LEFT + slot * (i as f64 + 0.5);
            for (k, line) in c.split('\n').enumerate() {
                let _ = write!(self.svg, "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>", H - BOTTOM + 15.0 + 13.0 * k as f64, escape(line));
            }
        }
    }

    fn legend(&mut self, series: &[Series]) {
        let mut x = LEFT + 8.0;
        for s in series {
            let _ = write!(
                self.svg,
                "<rect x=\"{x:.1}\" y=\"27\" width=\"10\" height=\"10\" fill=\"{}\"/><text x=\"{:.1}\" y=\"36\">{}</text>",
                s.color,
                x + 14.0,
                escape(s.name)
            );
            x += 24.0 + 6.5 * s.name.chars().count() as f64;
        }
    }

    fn finish(mut self) -> String {
        self.svg += "</svg>";
        self.svg
    }
}

/// Places side by side: one slot per category across the plot, its middle 80 % shared by the
/// series' items.
struct Columns {
    slot: f64,
    /// Of one item.
    width: f64,
}

impl Columns {
    fn new(categories: usize, series: usize) -> Columns {
        let slot = (W - LEFT - RIGHT) / categories.max(1) as f64;
        Columns { slot, width: slot * 0.8 / series.max(1) as f64 }
    }

    /// The left edge of item `s` of category `c`.
    fn x(&self, c: usize, s: usize) -> f64 {
        LEFT + self.slot * c as f64 + self.slot * 0.1 + self.width * s as f64
    }
}

fn scale_linear(top: f64) -> impl Fn(f64) -> f64 {
    move |v| H - BOTTOM - (v / top) * (H - BOTTOM - TOP - 4.0)
}

/// Side-by-side bars per category, one per series; a missing value leaves its bar out.
/// Values are written above their bars.
pub fn grouped_bars(title: &str, figure: &str, y_label: &str, categories: &[String], series: &[Series], values: &[Vec<Option<f64>>]) -> String {
    let max = values.iter().flatten().flatten().fold(0.0f64, |m, v| m.max(*v));
    let (top, ticks) = linear_ticks(max);
    let y = scale_linear(top);
    let mut f = Frame::new(title, figure);
    f.y_axis(&ticks.iter().map(|t| (y(*t), tick_label(*t))).collect::<Vec<_>>(), y_label);
    let columns = Columns::new(categories.len(), series.len());
    let bar = columns.width;
    for (c, row) in values.iter().enumerate() {
        for (s, v) in row.iter().enumerate() {
            let Some(v) = v else { continue };
            let x = columns.x(c, s);
            let _ = write!(
                f.svg,
                "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{}\"><title>{}: {}</title></rect><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"9\">{}</text>",
                y(*v),
                bar - 1.0,
                (y(0.0) - y(*v)).max(0.0),
                series[s].color,
                escape(series[s].name),
                v,
                x + bar / 2.0,
                y(*v) - 3.0,
                tick_label((v * 10.0).round() / 10.0)
            );
        }
    }
    f.x_labels(categories);
    f.legend(series);
    f.finish()
}

/// Stacked bars per category: `values[category][stack]`, stacks bottom to top.
pub fn stacked_bars(title: &str, figure: &str, y_label: &str, categories: &[String], stacks: &[Series], values: &[Vec<f64>]) -> String {
    let max = values.iter().map(|v| v.iter().sum::<f64>()).fold(0.0f64, f64::max);
    let (top, ticks) = linear_ticks(max);
    let y = scale_linear(top);
    let mut f = Frame::new(title, figure);
    f.y_axis(&ticks.iter().map(|t| (y(*t), tick_label(*t))).collect::<Vec<_>>(), y_label);
    let slot = Columns::new(categories.len(), 1).slot;
    for (c, row) in values.iter().enumerate() {
        let x = LEFT + slot * c as f64 + slot * 0.2;
        let mut base = 0.0;
        for (s, v) in row.iter().enumerate() {
            let _ = write!(
                f.svg,
                "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{}\"><title>{}: {v} s</title></rect>",
                y(base + v),
                slot * 0.6,
                (y(base) - y(base + v)).max(0.0),
                stacks[s].color,
                escape(stacks[s].name)
            );
            base += v;
        }
        let _ = write!(f.svg, "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"9\">{}</text>", x + slot * 0.3, y(base) - 3.0, tick_label((base * 100.0).round() / 100.0));
    }
    f.x_labels(categories);
    f.legend(stacks);
    f.finish()
}

/// Per category, one box per series (25th–75th percentile, whiskers 5th–95th, a line at the
/// median) on a logarithmic axis.
pub fn spreads(title: &str, figure: &str, y_label: &str, categories: &[String], series: &[Series], values: &[Vec<Option<Spread>>]) -> String {
    let all: Vec<f64> = values.iter().flatten().flatten().flat_map(|s| [s.p05, s.p95]).filter(|v| *v > 0.0).collect();
    let lo = all.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    let hi = all.iter().fold(0.0f64, |m, v| m.max(*v));
    let (lo, hi) = if all.is_empty() { (0.1, 1.0) } else { (10f64.powf(lo.log10().floor()), 10f64.powf(hi.log10().ceil()).max(lo * 10.0)) };
    let y = |v: f64| H - BOTTOM - (v.max(lo).log10() - lo.log10()) / (hi.log10() - lo.log10()) * (H - BOTTOM - TOP - 4.0);
    let mut ticks = Vec::new();
    let mut t = lo;
    while t <= hi * 1.0001 {
        ticks.push((y(t), tick_label(t)));
        t *= 10.0;
    }
    let mut f = Frame::new(title, figure);
    f.y_axis(&ticks, y_label);
    let columns = Columns::new(categories.len(), series.len());
    let width = columns.width;
    for (c, row) in values.iter().enumerate() {
        for (s, spread) in row.iter().enumerate() {
            let Some(p) = spread else { continue };
            let x = columns.x(c, s);
            let mid = x + width / 2.0;
            let color = series[s].color;
            let _ = write!(
                f.svg,
                "<g><title>{}: median {:.3}, 25–75 % {:.3}–{:.3}, 5–95 % {:.3}–{:.3}</title><line x1=\"{mid:.1}\" x2=\"{mid:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\"/><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{color}\" fill-opacity=\"0.35\" stroke=\"{color}\"/><line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\" stroke-width=\"2.5\"/></g>",
                escape(series[s].name),
                p.p50,
                p.p25,
                p.p75,
                p.p05,
                p.p95,
                y(p.p05),
                y(p.p95),
                x + 2.0,
                y(p.p75),
                width - 4.0,
                (y(p.p25) - y(p.p75)).max(0.5),
                x + 2.0,
                x + width - 2.0,
                y(p.p50),
                y(p.p50)
            );
        }
    }
    f.x_labels(categories);
    f.legend(series);
    f.finish()
}

/// Seconds as axis ticks along x: `(x pixel, label)`.
fn time_axis(f: &mut Frame, top: f64, ticks: &[f64], x: &dyn Fn(f64) -> f64, label: &str) {
    for t in ticks {
        let _ = write!(f.svg, "<line x1=\"{0:.1}\" x2=\"{0:.1}\" y1=\"{TOP}\" y2=\"{1}\" stroke=\"#eee\"/><text x=\"{0:.1}\" y=\"{2}\" text-anchor=\"middle\">{3}</text>", x(*t), H - BOTTOM, H - BOTTOM + 15.0, tick_label(*t));
    }
    let _ = write!(f.svg, "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>", (LEFT + W - RIGHT) / 2.0, H - BOTTOM + 32.0, escape(label));
    let _ = top;
}

/// A timeline: one row per lane, a bar per `(lane, start, duration)` item in its lane's colour.
pub fn timeline(title: &str, figure: &str, lanes: &[Series], items: &[(usize, f64, f64)]) -> String {
    let end = items.iter().map(|(_, s, d)| s + d).fold(0.0f64, f64::max);
    let (top, ticks) = linear_ticks(end);
    let x = |t: f64| LEFT + t / top.max(f64::MIN_POSITIVE) * (W - LEFT - RIGHT);
    let mut f = Frame::new(title, figure);
    let row = (H - BOTTOM - TOP - 8.0) / lanes.len().max(1) as f64;
    for (k, lane) in lanes.iter().enumerate() {
        let y = TOP + 4.0 + row * k as f64;
        let _ = write!(f.svg, "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>", LEFT - 6.0, y + row / 2.0 + 4.0, escape(lane.name));
    }
    time_axis(&mut f, top, &ticks, &x, "time (s)");
    for &(lane, start, duration) in items {
        let y = TOP + 4.0 + row * lane as f64;
        let _ = write!(
            f.svg,
            "<rect x=\"{:.2}\" y=\"{:.1}\" width=\"{:.2}\" height=\"{:.1}\" fill=\"{}\"><title>{}: {:.3} s at {:.3} s</title></rect>",
            x(start),
            y + 2.0,
            (x(start + duration) - x(start)).max(0.3),
            row - 4.0,
            lanes[lane].color,
            escape(lanes[lane].name),
            duration,
            start
        );
    }
    let _ = write!(f.svg, "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{}\" y2=\"{}\" stroke=\"#333\"/>", W - RIGHT, H - BOTTOM, H - BOTTOM);
    f.finish()
}

/// Lines over time, one per series (`(t, value)` points), with a dashed line at `limit`.
pub fn lines(title: &str, figure: &str, y_label: &str, series: &[Series], points: &[Vec<(f64, f64)>], limit: f64) -> String {
    let end = points.iter().flatten().map(|p| p.0).fold(0.0f64, f64::max);
    let max = points.iter().flatten().map(|p| p.1).fold(limit, f64::max);
    let (top_t, ticks_t) = linear_ticks(end);
    let (top, ticks) = linear_ticks(max * 1.05);
    let x = |t: f64| LEFT + t / top_t.max(f64::MIN_POSITIVE) * (W - LEFT - RIGHT);
    let y = scale_linear(top);
    let mut f = Frame::new(title, figure);
    f.y_axis(&ticks.iter().map(|t| (y(*t), tick_label(*t))).collect::<Vec<_>>(), y_label);
    time_axis(&mut f, top_t, &ticks_t, &x, "time (s)");
    for (s, pts) in series.iter().zip(points) {
        let path: Vec<String> = pts.iter().map(|(t, v)| format!("{:.1},{:.1}", x(*t), y(*v))).collect();
        let _ = write!(f.svg, "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\"/>", path.join(" "), s.color);
    }
    let _ = write!(f.svg, "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{1:.1}\" y2=\"{1:.1}\" stroke=\"#b00\" stroke-dasharray=\"4 3\"/>", W - RIGHT, y(limit));
    f.legend(series);
    f.finish()
}

/// Curves or points over x: `(x, y)` per series, y on a log scale when `log_y` (values ≤ 0
/// left out), a shaded x range `shade` (e.g. a band of frequencies), points marked with dots
/// when `dots`.
pub fn xy(title: &str, figure: &str, x_label: &str, y_label: &str, series: &[Series], points: &[Vec<(f64, f64)>], log_y: bool, shade: Option<(f64, f64)>, dots: bool) -> String {
    let all: Vec<(f64, f64)> = points.iter().flatten().copied().filter(|p| p.0.is_finite() && p.1.is_finite() && (!log_y || p.1 > 0.0)).collect();
    let mut f = Frame::new(title, figure);
    if all.is_empty() {
        return f.finish();
    }
    let (x0, x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 - 1.0, x0 + 1.0) };
    let x = |v: f64| LEFT + (v - x0) / (x1 - x0) * (W - LEFT - RIGHT);
    let plot = H - BOTTOM - TOP - 4.0;
    let (y, ticks): (Box<dyn Fn(f64) -> f64>, Vec<(f64, String)>) = if log_y {
        let lo = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min).log10().floor();
        let hi = all.iter().map(|p| p.1).fold(0.0, f64::max).log10().ceil().max(lo + 1.0);
        let y = move |v: f64| H - BOTTOM - (v.log10() - lo) / (hi - lo) * plot;
        let ticks = (lo as i32..=hi as i32).map(|e| (y(10f64.powi(e)), tick_label(10f64.powi(e)))).collect();
        (Box::new(y), ticks)
    } else {
        let (top, t) = linear_ticks(all.iter().map(|p| p.1).fold(0.0, f64::max) * 1.05);
        let y = scale_linear(top);
        let ticks = t.iter().map(|v| (y(*v), tick_label(*v))).collect();
        (Box::new(y), ticks)
    };
    f.y_axis(&ticks, y_label);
    let (_, xt) = linear_ticks(x1);
    let step = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    let x_ticks: Vec<f64> = {
        let (_, fine) = linear_ticks(x1 - x0);
        let step = if fine.len() > 1 { fine[1] - fine[0] } else { step };
        let first = (x0 / step).ceil() * step;
        (0..).map(|i| first + step * i as f64).take_while(|v| *v <= x1 + 1e-9 * step).collect()
    };
    time_axis(&mut f, x1, &x_ticks, &x, x_label);
    if let Some((a, b)) = shade {
        let _ = write!(f.svg, "<rect x=\"{:.1}\" y=\"{TOP}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#f6d7a7\" fill-opacity=\"0.6\"/>", x(a.max(x0)), (x(b.min(x1)) - x(a.max(x0))).max(0.5), H - BOTTOM - TOP);
    }
    for (s, pts) in series.iter().zip(points) {
        let kept: Vec<&(f64, f64)> = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite() && (!log_y || p.1 > 0.0)).collect();
        let path: Vec<String> = kept.iter().map(|(a, b)| format!("{:.1},{:.1}", x(*a), y(*b))).collect();
        let _ = write!(f.svg, "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\"/>", path.join(" "), s.color);
        if dots {
            for (a, b) in &kept {
                let _ = write!(f.svg, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{}\"/>", x(*a), y(*b), s.color);
            }
        }
    }
    f.legend(series);
    f.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let s = Spread::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!((s.p25, s.p50, s.p75), (2.0, 3.0, 4.0));
        assert!((s.p05 - 1.2).abs() < 1e-12 && (s.p95 - 4.8).abs() < 1e-12);
        assert_eq!(Spread::of(&[]), None);
    }

    #[test]
    fn ticks_cover_the_maximum_in_round_steps() {
        for max in [0.37, 1.0, 7.3, 88.0, 466.7] {
            let (top, ticks) = linear_ticks(max);
            assert!(top >= max && top < max * 2.6, "{max}: top {top}");
            let step = ticks[1] - ticks[0];
            let mantissa = step / 10f64.powf(step.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|m| (m - mantissa).abs() < 1e-9), "{max}: step {step}");
        }
    }
}
