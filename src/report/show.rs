//! `rivet show`: the cell before any optimisation, the structure, its holes (ids, groups,
//! normals as short arrows) and the robot at a configuration, from three standard views and a
//! free one, as one SVG or an HTML page holding it.

use std::fmt::Write;

use nalgebra::Vector3;

use super::charts::escape;
use super::draw::{Camera, Stage};
use crate::model::Robot;
use crate::task::Scene;

/// Views: name and the direction from the scene toward the viewer (world z up).
pub const VIEWS: [(&str, [f64; 3]); 4] = [("front (along +x)", [-1.0, 0.0, 0.0]), ("side (along +y)", [0.0, -1.0, 0.0]), ("top (down)", [1e-3, 0.0, 1.0]), ("free", [-1.0, -0.35, 0.7])];

const VIEW_WIDTH: f64 = 560.0;
const VIEW_HEIGHT: f64 = 420.0;

/// The four views, 2 × 2, as one SVG document.
pub fn cell_svg(robot: &Robot, scene: &Scene, q: &[f64]) -> Result<String, crate::collision::CollisionError> {
    let mut stage = Stage::new(robot, scene)?;
    stage.tagged = true;
    let frame = stage.frame_points(&[q.to_vec()]);
    let ids: Vec<String> = scene.holes.iter().map(|h| h.id.clone()).collect();
    let (w, h) = (2.0 * VIEW_WIDTH, 2.0 * VIEW_HEIGHT + 40.0);
    let mut out = String::new();
    let _ = write!(out, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">");
    out.push_str("<defs><marker id=\"arrow\" viewBox=\"0 0 6 6\" refX=\"5\" refY=\"3\" markerWidth=\"5\" markerHeight=\"5\" orient=\"auto\"><path d=\"M0,0 L6,3 L0,6 z\" fill=\"#222\"/></marker></defs>");
    let _ = write!(out, "<rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>");
    for (k, (name, toward)) in VIEWS.iter().enumerate() {
        let camera = Camera::framing(Vector3::from(*toward), &frame, VIEW_WIDTH, VIEW_HEIGHT);
        let (x, y) = ((k % 2) as f64 * VIEW_WIDTH, (k / 2) as f64 * VIEW_HEIGHT);
        // A nested viewport clips each view to its own quarter.
        let _ = write!(out, "<svg data-view=\"{}\" x=\"{x}\" y=\"{y}\" width=\"{VIEW_WIDTH}\" height=\"{VIEW_HEIGHT}\" viewBox=\"0 0 {VIEW_WIDTH} {VIEW_HEIGHT}\" overflow=\"hidden\">", escape(name));
        out.push_str(&stage.picture(&camera, Some(q), None));
        out.push_str(&stage.annotations(&camera, &ids));
        let _ = write!(out, "<rect width=\"{VIEW_WIDTH}\" height=\"{VIEW_HEIGHT}\" fill=\"none\" stroke=\"#888\"/><text x=\"8\" y=\"16\" font-size=\"13\" font-family=\"sans-serif\">{}</text></svg>", escape(name));
    }
    // The legend: the scene's own group names in their colours.
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for (hole, dot) in scene.holes.iter().zip(&stage.dots) {
        if !groups.iter().any(|(g, _)| *g == hole.group) {
            groups.push((&hole.group, dot.color));
        }
    }
    let mut x = 8.0;
    for (g, color) in groups {
        let name = if g.is_empty() { "(no group)" } else { g };
        let _ = write!(out, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"{color}\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" font-family=\"sans-serif\">{}</text>", x + 5.0, h - 18.0, x + 14.0, h - 14.0, escape(name));
        x += 24.0 + 7.0 * name.chars().count() as f64;
    }
    out.push_str("</svg>");
    Ok(out)
}

/// The same views in a self-contained HTML page.
pub fn cell_html(title: &str, svg: &str) -> String {
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>body{{font-family:sans-serif;margin:16px}}</style></head><body><h1>{t}</h1>{svg}</body></html>",
        t = escape(title)
    )
}
