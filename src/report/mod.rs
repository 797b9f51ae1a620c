//! `report.html`: one self-contained page (inline SVG, inline style and script, nothing fetched)
//! with Table I beside the paper's, the spread of `d` per group (Fig. 5), RoboTSP against the
//! baseline (Fig. 6), the timings over M (Fig. 7), pictures of the robot at holes and an
//! animation of the planned motion.

pub mod charts;
pub mod draw;
pub mod show;

use std::fmt::Write;

use crate::ik::{omega_key, paper_reduction, HoleResult, TableCell};
use crate::plan::Tour;
use charts::{escape, grouped_bars, spreads, stacked_bars, xy, Series, Spread};


/// `d(ω')` of a chosen configuration over 0.5ω … 1.5ω, with its band.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseFigure {
    pub hole: String,
    pub group: String,
    pub omega: f64,
    pub band: f64,
    /// `(ω', d)`, m.
    pub points: Vec<(f64, f64)>,
    /// The library's `d` of the configuration, m.
    pub d: f64,
    /// `(worst ω', d there)` over the band.
    pub worst: Option<(f64, f64)>,
}

/// One point of the sweep over M (Fig. 7).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepRow {
    pub configs_per_hole: usize,
    pub selector: String,
    pub selection_s: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    pub trajectory_length: f64,
    pub selection_length: f64,
    pub mean_displacement: f64,
    pub valid: bool,
    pub segments: usize,
    /// Segments taken from an earlier plan of the same run (same ends, same seed).
    pub reused_segments: usize,
}

/// What the report shows.
pub struct Report<'a> {
    pub title: String,
    /// Shown as a two-column table.
    pub settings: Vec<(String, String)>,
    pub holes: &'a [HoleResult],
    pub cells: &'a [TableCell],
    pub robotsp: &'a Tour,
    pub baseline: &'a Tour,
    pub sweep: &'a [SweepRow],
    /// The hole replanned from, the number of remaining holes, seconds.
    pub replan: Option<(&'a str, usize, f64)>,
    /// Stage name and seconds.
    pub stages: &'a [(String, f64)],
    /// Show the paper's Table I beside ours (its figures are for the default panel only).
    pub paper: bool,
    /// The RoboTSP tour timed, when its limits are known.
    pub timing: Option<&'a TimingFigure>,
    /// `(b of the main library, b of the other, the other's Table I)`.
    pub band: Option<(f64, f64, &'a [TableCell])>,
    /// The frequency responses of chosen configurations.
    pub responses: &'a [ResponseFigure],
    pub lambda_sweep: Option<&'a crate::pipeline::LambdaSweep>,
}

/// A timed tour for the report: its steps on a timeline (lane 0 move, 1 approach, 2 dwell,
/// 3 retreat: start and duration, s) and the largest ratio over the joints of |q̇| and |q̈|
/// to their limits over time.
pub struct TimingFigure {
    pub total_s: f64,
    /// Seconds per kind of step: move, approach, dwell, retreat; and what the jerk bound costs.
    pub per_kind: [f64; 4],
    pub jerk_cost_s: f64,
    pub items: Vec<(usize, f64, f64)>,
    pub velocity: Vec<(f64, f64)>,
    pub acceleration: Vec<(f64, f64)>,
    /// The largest ratio to each limit at 1 kHz (velocity, acceleration, jerk).
    pub worst: [f64; 3],
}

/// A still picture (SVG content, without the `<svg>` element).
pub struct Picture {
    pub caption: String,
    pub svg: String,
    pub width: f64,
    pub height: f64,
}

/// A background and one robot layer per frame (SVG content).
pub struct Animation {
    pub background: String,
    pub frames: Vec<String>,
    pub width: f64,
    pub height: f64,
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1320px;margin:24px auto;padding:0 16px;color:#222}\
h1{font-size:22px}h2{font-size:17px;margin-top:32px;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 9px;text-align:right}\
th{background:#f2f2f2}td.l,th.l{text-align:left}.short{color:#b00}.figs{display:flex;flex-wrap:wrap;gap:12px}\
figure{margin:0}figcaption{font-size:12px;color:#555;text-align:center}.legend span{display:inline-block;margin-right:14px}\
.dot{display:inline-block;width:10px;height:10px;border-radius:5px;margin-right:4px}";

/// The animation player: shows one frame at a time; play/pause and a slider.
const SCRIPT: &str = r#"(function () {
  var frames = document.querySelectorAll('#animation g.frame');
  var slider = document.getElementById('frame');
  var button = document.getElementById('play');
  var i = 0, playing = true;
  function show(k) {
    frames[i].style.display = 'none';
    i = k;
    frames[i].style.display = '';
    slider.value = k;
  }
  if (frames.length > 0) {
    slider.max = frames.length - 1;
    show(0);
    setInterval(function () { if (playing) show((i + 1) % frames.length); }, 70);
    button.addEventListener('click', function () { playing = !playing; button.textContent = playing ? 'pause' : 'play'; });
    slider.addEventListener('input', function () { playing = false; button.textContent = 'play'; show(+slider.value); });
  }
  var drawn = 0;
  document.querySelectorAll('svg[data-figure]').forEach(function (f) {
    var r = f.getBoundingClientRect();
    if (r.width > 0 && r.height > 0 && f.querySelector('rect, polygon, line, circle')) drawn++;
  });
  document.body.setAttribute('data-figures', drawn);
})();"#;

/// The whole page.
pub fn html(report: &Report, pictures: &[Picture], animation: Option<&Animation>) -> String {
    let mut out = String::new();
    let _ = write!(out, "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>", escape(&report.title));
    let _ = write!(out, "<h1>{}</h1>", escape(&report.title));
    out += "<table>";
    for (k, v) in &report.settings {
        let _ = write!(out, "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>", escape(k), escape(v));
    }
    out += "</table>";
    table_one(&mut out, report);
    band_table(&mut out, report);
    spread_figure(&mut out, report);
    responses(&mut out, report);
    fig6(&mut out, report);
    lambda_front(&mut out, report);
    fig7(&mut out, report);
    robot_section(&mut out, pictures, animation);
    if let Some(t) = report.timing {
        timed_tour(&mut out, t);
    }
    timings(&mut out, report);
    let _ = write!(out, "<script>{SCRIPT}</script></body></html>");
    out
}

fn timed_tour(out: &mut String, t: &TimingFigure) {
    let _ = write!(
        out,
        "<h2>The timed tour (RoboTSP)</h2><p>Cycle time {:.1} s: moves {:.1} s, approach {:.1} s, riveting {:.1} s, retreat {:.1} s; the jerk bound adds {:.2} s. Sampled at 1 kHz and differentiated as the controller does, the largest ratios to the limits are {:.4} (velocity), {:.4} (acceleration), {:.4} (jerk).</p><div class=\"figs\">",
        t.total_s, t.per_kind[0], t.per_kind[1], t.per_kind[2], t.per_kind[3], t.jerk_cost_s, t.worst[0], t.worst[1], t.worst[2]
    );
    let lanes = [
        Series { name: "move", color: "#4c72b0" },
        Series { name: "approach", color: "#55a868" },
        Series { name: "dwell", color: "#c44e52" },
        Series { name: "retreat", color: "#8172b2" },
    ];
    out.push_str(&charts::timeline("Timeline of the tour", "timeline", &lanes, &t.items));
    out.push_str(&charts::lines(
        "Joint velocity and acceleration against their limits",
        "limits",
        "largest ratio to the limit",
        &[Series { name: "velocity", color: "#4c72b0" }, Series { name: "acceleration", color: "#dd8452" }],
        &[t.velocity.clone(), t.acceleration.clone()],
        1.0,
    ));
    out.push_str("</div>");
}

fn groups(cells: &[TableCell]) -> Vec<String> {
    let mut g: Vec<String> = Vec::new();
    for c in cells {
        if !g.contains(&c.group) {
            g.push(c.group.clone());
        }
    }
    g
}

fn omegas(cells: &[TableCell]) -> Vec<f64> {
    let mut w: Vec<f64> = Vec::new();
    for c in cells {
        if !w.contains(&c.omega) {
            w.push(c.omega);
        }
    }
    w
}

fn group_name(g: &str) -> &str {
    if g.is_empty() { "(none)" } else { g }
}

fn table_one(out: &mut String, report: &Report) {
    out.push_str("<h2>Table I: reduction of the median displacement, Before → After</h2>");
    out.push_str("<p>Median d over every configuration of every hole in the group (as the paper pools them).");
    out.push_str(if report.paper { " The paper's values are for its own structure.</p>" } else { " The paper's column is left out: its figures are for the default panel.</p>" });
    let paper_th = if report.paper { "<th>paper</th>" } else { "" };
    let _ = write!(out, "<table><tr><th>ω (rad/s)</th><th class=\"l\">group</th><th>Before median (mm)</th><th>After median (mm)</th><th>reduction</th>{paper_th}<th>configurations</th><th>After worse than its origin</th></tr>");
    let mm = |m: Option<f64>| m.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_else(|| "—".into());
    for c in report.cells {
        let paper = paper_reduction(&c.group, c.omega).filter(|_| report.paper);
        let short = paper.zip(c.reduction_percent).is_some_and(|(p, r)| r < p);
        let _ = write!(
            out,
            "<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td{}>{}</td>{}<td>{}</td><td>{}</td></tr>",
            omega_key(c.omega),
            escape(group_name(&c.group)),
            mm(c.before_median),
            mm(c.after_median),
            if short { " class=\"short\"" } else { "" },
            c.reduction_percent.map(|r| format!("{r:.1} %")).unwrap_or_else(|| "—".into()),
            if report.paper { format!("<td>{}</td>", paper.map(|p| format!("{p:.1} %")).unwrap_or_else(|| "—".into())) } else { String::new() },
            c.after_count,
            c.worse_than_origin
        );
    }
    out.push_str("</table>");
    let categories: Vec<String> = report.cells.iter().map(|c| format!("{}\nω {}", group_name(&c.group), omega_key(c.omega))).collect();
    let values: Vec<Vec<Option<f64>>> = report.cells.iter().map(|c| vec![c.reduction_percent, paper_reduction(&c.group, c.omega).filter(|_| report.paper)]).collect();
    let series = [Series { name: "rivet", color: "#1f77b4" }, Series { name: "paper", color: "#bbbbbb" }];
    let series = if report.paper { &series[..] } else { &series[..1] };
    let values: Vec<Vec<Option<f64>>> = values.into_iter().map(|v| v[..series.len()].to_vec()).collect();
    out.push_str(&grouped_bars("Reduction of the median d per group and ω", "table-one", "reduction (%)", &categories, series, &values));
}

fn spread_figure(out: &mut String, report: &Report) {
    out.push_str("<h2>Displacement per group, Before and After (Fig. 5)</h2><p>Boxes: 25th–75th percentile; whiskers: 5th–95th; thick line: median. Logarithmic axis.</p><div class=\"figs\">");
    let groups = groups(report.cells);
    for omega in omegas(report.cells) {
        let key = omega_key(omega);
        let values: Vec<Vec<Option<Spread>>> = groups
            .iter()
            .map(|g| {
                let of = |after: bool| {
                    let d: Vec<f64> = report
                        .holes
                        .iter()
                        .filter(|h| &h.group == g)
                        .flat_map(|h| h.solutions.iter().filter(|s| omega_key(s.omega) == key))
                        .flat_map(|s| if after { s.after.iter().map(|a| a.d * 1e3).collect::<Vec<_>>() } else { s.before.iter().map(|b| b.d * 1e3).collect() })
                        .collect();
                    Spread::of(&d)
                };
                vec![of(false), of(true)]
            })
            .collect();
        let series = [Series { name: "Before", color: "#d62728" }, Series { name: "After", color: "#2ca02c" }];
        let categories: Vec<String> = groups.iter().map(|g| group_name(g).to_string()).collect();
        out.push_str(&spreads(&format!("d at ω = {key} rad/s"), &format!("spread-{key}"), "d (mm)", &categories, &series, &values));
    }
    out.push_str("</div>");
}

fn fig6(out: &mut String, report: &Report) {
    let (r, b) = (report.robotsp, report.baseline);
    out.push_str("<h2>RoboTSP against the min-displacement baseline (Fig. 6)</h2>");
    let _ = write!(
        out,
        "<table><tr><th class=\"l\">selector</th><th>trajectory (rad)</th><th>selection Σ‖Δq‖ (rad)</th><th>mean d (mm)</th><th>selection (s)</th><th>planning (s)</th><th>shortcut (s)</th><th>valid</th></tr>{}{}</table>",
        tour_row("robotsp", r),
        tour_row("min-displacement", b)
    );
    let _ = write!(
        out,
        "<p>RoboTSP's trajectory is {:.3} × the baseline's; its mean d {:.3} × the baseline's.</p><div class=\"figs\">",
        r.trajectory_length / b.trajectory_length,
        r.mean_displacement / b.mean_displacement
    );
    let series = [Series { name: "robotsp", color: "#1f77b4" }, Series { name: "min-displacement", color: "#ff7f0e" }];
    out.push_str(&grouped_bars("Trajectory length", "fig6-length", "Σ‖Δq‖ (rad)", &["final path".into(), "chosen configurations".into()], &series, &[
        vec![Some(r.trajectory_length), Some(b.trajectory_length)],
        vec![Some(r.selection_length), Some(b.selection_length)],
    ]));
    out.push_str(&grouped_bars("Mean displacement over the holes", "fig6-displacement", "mean d (mm)", &["mean d".into()], &series, &[vec![
        Some(r.mean_displacement * 1e3),
        Some(b.mean_displacement * 1e3),
    ]]));
    out.push_str("</div>");
}

fn band_table(out: &mut String, report: &Report) {
    let Some((band, other_band, other)) = report.band else { return };
    let _ = write!(
        out,
        "<h2>Table I with d over a band of the hammer's frequency: b = {} beside b = {}</h2><p>With b &gt; 0 the optimised d is the largest displacement over ω' ∈ [ω(1 − b), ω(1 + b)]. The sensitivity of a configuration is d at the band's worst ω' over d at ω (band ±{} %); its median is over the group's After configurations.</p>",
        omega_key(band),
        omega_key(other_band),
        omega_key(100.0 * band.max(other_band))
    );
    let _ = write!(out, "<table><tr><th>ω (rad/s)</th><th class=\"l\">group</th><th>After median, b = {0} (mm)</th><th>reduction, b = {0}</th><th>sensitivity, b = {0}</th><th>After median, b = {1} (mm)</th><th>reduction, b = {1}</th><th>sensitivity, b = {1}</th></tr>", omega_key(band), omega_key(other_band));
    let mm = |m: Option<f64>| m.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_else(|| "—".into());
    let pct = |m: Option<f64>| m.map(|v| format!("{v:.1} %")).unwrap_or_else(|| "—".into());
    let num = |m: Option<f64>| m.map(|v| format!("{v:.2}")).unwrap_or_else(|| "—".into());
    for c in report.cells {
        let o = other.iter().find(|x| x.group == c.group && x.omega == c.omega);
        let _ = write!(
            out,
            "<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            omega_key(c.omega),
            escape(group_name(&c.group)),
            mm(c.after_median),
            pct(c.reduction_percent),
            num(c.median_sensitivity),
            mm(o.and_then(|o| o.after_median)),
            pct(o.and_then(|o| o.reduction_percent)),
            num(o.and_then(|o| o.median_sensitivity))
        );
    }
    out.push_str("</table>");
}

fn responses(out: &mut String, report: &Report) {
    if report.responses.is_empty() {
        return;
    }
    out.push_str("<h2>Frequency response of chosen configurations</h2><p>d over the hammer's fundamental frequency ω' from 0.5ω to 1.5ω (log scale) for robotsp's configuration at the first hole of each group; the shaded range is the band.</p><div class=\"figs\">");
    for (k, r) in report.responses.iter().enumerate() {
        let points: Vec<(f64, f64)> = r.points.iter().map(|(w, d)| (*w, d * 1e3)).collect();
        let worst = r.worst.map(|(w, d)| format!(", worst in the band {:.3} mm at {:.2} rad/s", d * 1e3, w)).unwrap_or_default();
        let title = format!("hole {} ({}): d = {:.3} mm at ω = {}{worst}", r.hole, group_name(&r.group), r.d * 1e3, omega_key(r.omega));
        let series = [Series { name: "d(ω')", color: "#1f77b4" }];
        out.push_str(&xy(&title, &format!("response-{k}"), "ω' (rad/s)", "d (mm)", &series, &[points], true, Some((r.omega * (1.0 - r.band), r.omega * (1.0 + r.band))), false));
    }
    out.push_str("</div>");
}

fn lambda_front(out: &mut String, report: &Report) {
    let Some(sweep) = report.lambda_sweep else { return };
    let _ = write!(out, "<h2>The λ trade-off at ω = {}</h2><p>robotsp at each λ (λ = ∞: the min-displacement baseline), each planned in full. Selection objective monotone in λ: {}; trajectory length and mean d monotone in λ: {}.</p>", omega_key(sweep.omega), if sweep.selection_monotone { "yes" } else { "no" }, if sweep.front_monotone { "yes" } else { "no" });
    out.push_str("<table><tr><th>λ</th><th class=\"l\">selector</th><th>trajectory (rad)</th><th>selection Σ‖Δq‖ (rad)</th><th>mean d (mm)</th><th>on the Pareto front</th></tr>");
    for p in &sweep.points {
        let _ = write!(out, "<tr><td>{}</td><td class=\"l\">{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.4}</td><td>{}</td></tr>", escape(&p.label), p.selector.name(), p.metrics.trajectory_length, p.metrics.selection_length, p.metrics.mean_displacement * 1e3, if p.pareto { "yes" } else { "no" });
    }
    out.push_str("</table>");
    let mut points: Vec<(f64, f64)> = sweep.points.iter().map(|p| (p.metrics.trajectory_length, p.metrics.mean_displacement * 1e3)).collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut front: Vec<(f64, f64)> = sweep.points.iter().filter(|p| p.pareto).map(|p| (p.metrics.trajectory_length, p.metrics.mean_displacement * 1e3)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let series = [Series { name: "every λ", color: "#bbbbbb" }, Series { name: "Pareto front", color: "#1f77b4" }];
    out.push_str(&xy("Trajectory length against mean d over λ", "lambda-front", "trajectory Σ‖Δq‖ (rad)", "mean d (mm)", &series, &[points, front], false, None, true));
}

fn tour_row(name: &str, t: &Tour) -> String {
    format!(
        "<tr><td class=\"l\">{name}</td><td>{:.2}</td><td>{:.2}</td><td>{:.4}</td><td>{:.4}</td><td>{:.3}</td><td>{:.3}</td><td class=\"l\">{}</td></tr>",
        t.trajectory_length,
        t.selection_length,
        t.mean_displacement * 1e3,
        t.selection_s,
        t.planning_s,
        t.shortcut_s,
        if t.valid { "yes" } else { "no (see the plan's segments)" }
    )
}

fn fig7(out: &mut String, report: &Report) {
    out.push_str("<h2>Time and trajectory over M (Fig. 7)</h2>");
    out.push_str("<p>Selection, planning and shortcutting, summed over the tour's segments (each segment planned on one core). A segment with the same ends as one planned earlier in this run is reused and counted with its first planning's times.</p>");
    out.push_str("<table><tr><th>M</th><th class=\"l\">selector</th><th>selection (s)</th><th>planning (s)</th><th>shortcut (s)</th><th>trajectory (rad)</th><th>mean d (mm)</th><th>segments reused</th><th>valid</th></tr>");
    for r in report.sweep {
        let _ = write!(
            out,
            "<tr><td>{}</td><td class=\"l\">{}</td><td>{:.4}</td><td>{:.3}</td><td>{:.3}</td><td>{:.2}</td><td>{:.4}</td><td>{} / {}</td><td class=\"l\">{}</td></tr>",
            r.configs_per_hole,
            escape(&r.selector),
            r.selection_s,
            r.planning_s,
            r.shortcut_s,
            r.trajectory_length,
            r.mean_displacement * 1e3,
            r.reused_segments,
            r.segments,
            if r.valid { "yes" } else { "no" }
        );
    }
    out.push_str("</table><div class=\"figs\">");
    let stacks = [Series { name: "selection", color: "#2ca02c" }, Series { name: "planning", color: "#1f77b4" }, Series { name: "shortcut", color: "#ff7f0e" }];
    for selector in ["robotsp", "min-displacement"] {
        let rows: Vec<&SweepRow> = report.sweep.iter().filter(|r| r.selector == selector).collect();
        let categories: Vec<String> = rows.iter().map(|r| format!("M = {}", r.configs_per_hole)).collect();
        let values: Vec<Vec<f64>> = rows.iter().map(|r| vec![r.selection_s, r.planning_s, r.shortcut_s]).collect();
        out.push_str(&stacked_bars(&format!("{selector}: time over M"), &format!("fig7-time-{selector}"), "time (s)", &categories, &stacks, &values));
    }
    let ms: Vec<usize> = report.sweep.iter().filter(|r| r.selector == "robotsp").map(|r| r.configs_per_hole).collect();
    let length = |m: usize, s: &str| report.sweep.iter().find(|r| r.configs_per_hole == m && r.selector == s).map(|r| r.trajectory_length);
    let series = [Series { name: "robotsp", color: "#1f77b4" }, Series { name: "min-displacement", color: "#ff7f0e" }];
    out.push_str(&grouped_bars(
        "Trajectory length over M",
        "fig7-length",
        "Σ‖Δq‖ (rad)",
        &ms.iter().map(|m| format!("M = {m}")).collect::<Vec<_>>(),
        &series,
        &ms.iter().map(|&m| vec![length(m, "robotsp"), length(m, "min-displacement")]).collect::<Vec<_>>(),
    ));
    out.push_str("</div>");
    if let Some((at, n, s)) = report.replan {
        let _ = write!(out, "<p>Replanning at hole {} with the {n} remaining holes reversed: {s:.3} s (selection, planning and shortcutting).</p>", escape(at));
    }
}

fn robot_section(out: &mut String, pictures: &[Picture], animation: Option<&Animation>) {
    out.push_str("<h2>The robot in the structure</h2><p class=\"legend\">Holes by group: ");
    for (i, name) in ["top", "middle", "bottom"].iter().enumerate() {
        let _ = write!(out, "<span><span class=\"dot\" style=\"background:{}\"></span>{name}</span>", draw::GROUP_COLORS[i]);
    }
    out.push_str("(in order of first appearance for other scenes); the hole being worked is ringed. Collision geometry as the checker sees it.</p><div class=\"figs\">");
    for (i, p) in pictures.iter().enumerate() {
        let _ = write!(
            out,
            "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" data-figure=\"robot-{i}\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" style=\"background:#fafafa\">{}</svg><figcaption>{}</figcaption></figure>",
            p.svg,
            escape(&p.caption),
            w = p.width,
            h = p.height
        );
    }
    out.push_str("</div>");
    if let Some(a) = animation {
        out.push_str("<h2>The planned motion (RoboTSP)</h2>");
        let _ = write!(
            out,
            "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" id=\"animation\" data-figure=\"animation\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" style=\"background:#fafafa\"><g>{}</g>",
            a.background,
            w = a.width,
            h = a.height
        );
        for f in &a.frames {
            let _ = write!(out, "<g class=\"frame\" style=\"display:none\">{f}</g>");
        }
        let _ = write!(
            out,
            "</svg><figcaption><button id=\"play\">pause</button> <input id=\"frame\" type=\"range\" min=\"0\" max=\"{}\" value=\"0\" style=\"width:360px\"> {} frames evenly spaced along the joint path</figcaption></figure>",
            a.frames.len().saturating_sub(1),
            a.frames.len()
        );
    }
}

fn timings(out: &mut String, report: &Report) {
    out.push_str("<h2>Where the time went</h2><table><tr><th class=\"l\">stage</th><th>seconds</th></tr>");
    for (name, s) in report.stages {
        let _ = write!(out, "<tr><td class=\"l\">{}</td><td>{s:.2}</td></tr>", escape(name));
    }
    out.push_str("</table>");
}
