//! Rivet holes: from the scene, or from a CSV file as exported from CAD.

use std::collections::HashSet;
use std::path::Path;

use nalgebra::Vector3;

use super::scene::RawHole;
use super::TaskError;

/// A rivet hole on the surface: the bar presses the rivet's tail, so the tip's target is
/// [`Hole::contact`], with the tool axis along `−normal`.
#[derive(Clone, Debug, PartialEq)]
pub struct Hole {
    pub id: String,
    /// m, world frame, on the surface.
    pub position: Vector3<f64>,
    /// Unit, out of the surface toward the robot.
    pub normal: Vector3<f64>,
    /// Free text (`top`, `middle`, `bottom` in the default scene); empty when not given.
    pub group: String,
    pub cluster: String,
}

impl Hole {
    /// The tip's target: the end of the rivet's tail, `rivet_tail` m out of the surface along
    /// the normal (the same hole, moved).
    pub fn contact(&self, rivet_tail: f64) -> Hole {
        Hole { position: self.position + self.normal * rivet_tail, ..self.clone() }
    }
}

/// Validates raw holes (with the CSV line of each, if any): finite numbers, non-zero normals
/// (normalised), unique ids.
pub(super) fn check_holes(raw: Vec<(RawHole, Option<u64>)>, file: &str) -> Result<Vec<Hole>, TaskError> {
    let mut ids = HashSet::new();
    let mut holes = Vec::with_capacity(raw.len());
    for (i, (h, line)) in raw.into_iter().enumerate() {
        let at = match line {
            Some(l) => format!("line {l} (hole \"{}\")", h.id),
            None => format!("holes[{i}] (\"{}\")", h.id),
        };
        let invalid = |field: &str, message: String| TaskError::Invalid { file: file.into(), field: format!("{at}.{field}"), message };
        if h.id.trim().is_empty() {
            return Err(invalid("id", "expected a non-empty id".into()));
        }
        if !ids.insert(h.id.clone()) {
            return Err(invalid("id", "duplicate hole id".into()));
        }
        if h.position.iter().any(|v| !v.is_finite()) {
            return Err(invalid("position", format!("expected three finite numbers in m, found {:?}", h.position)));
        }
        let normal = Vector3::from(h.normal);
        let norm = normal.norm();
        if !(norm.is_finite() && norm > 1e-9) {
            return Err(invalid("normal", format!("expected a non-zero finite normal, found {:?}", h.normal)));
        }
        holes.push(Hole {
            id: h.id,
            position: Vector3::from(h.position),
            normal: normal / norm,
            group: h.group.unwrap_or_default(),
            cluster: h.cluster.unwrap_or_default(),
        });
    }
    Ok(holes)
}

/// Reads `id,x,y,z,nx,ny,nz[,group[,cluster]]` with a header row (metres).
pub fn load_holes_csv(path: &Path) -> Result<Vec<Hole>, TaskError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| TaskError::Read { file: file.clone(), kind: e.kind(), message: e.to_string() })?;
    parse_holes_csv(&text, &file)
}

pub fn parse_holes_csv(text: &str, file: &str) -> Result<Vec<Hole>, TaskError> {
    const COLUMNS: [&str; 9] = ["id", "x", "y", "z", "nx", "ny", "nz", "group", "cluster"];
    let mut reader = csv::ReaderBuilder::new().has_headers(true).flexible(true).trim(csv::Trim::All).from_reader(text.as_bytes());
    let parse_error = |e: csv::Error| TaskError::Parse { file: file.into(), message: e.to_string() };
    let header: Vec<String> = reader.headers().map_err(parse_error)?.iter().map(str::to_ascii_lowercase).collect();
    if header.len() < 7 || header.len() > 9 || header.iter().zip(COLUMNS).any(|(h, c)| h != c) {
        return Err(TaskError::Invalid {
            file: file.into(),
            field: "line 1 (header)".into(),
            message: format!("expected the header `id,x,y,z,nx,ny,nz[,group[,cluster]]`, found `{}`", header.join(",")),
        });
    }
    let mut raw = Vec::new();
    for record in reader.records() {
        let record = record.map_err(parse_error)?;
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        if record.len() < 7 || record.len() > header.len() {
            return Err(TaskError::Invalid {
                file: file.into(),
                field: format!("line {line}"),
                message: format!("expected {} fields ({}), found {}", header.len(), header.join(","), record.len()),
            });
        }
        let number = |k: usize| -> Result<f64, TaskError> {
            let t = &record[k];
            t.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| TaskError::Invalid {
                file: file.into(),
                field: format!("line {line}, column `{}`", COLUMNS[k]),
                message: format!("expected a finite number, found `{t}`"),
            })
        };
        raw.push((
            RawHole {
                id: record[0].to_string(),
                position: [number(1)?, number(2)?, number(3)?],
                normal: [number(4)?, number(5)?, number(6)?],
                group: record.get(7).map(str::to_string),
                cluster: record.get(8).map(str::to_string),
            },
            Some(line),
        ));
    }
    check_holes(raw, file)
}
