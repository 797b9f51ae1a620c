//! `Library`: the optimisation's output (`LIBRARY.json`), typed, read and written here.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::columnar;
use super::shard::HoleRange;
use super::Error;
use crate::ik::{omega_key, parse_library, parse_library_for_planning, HoleResult, Mode, OmegaSolutions, ParsedLibrary, RunSettings};
use crate::task::{fingerprint, Fingerprint, Task};
use crate::vibration::{Metric, VibrationModel};

/// What a library was made for and with (its `task` field): the task's files, holes and
/// fingerprints, the resolved vibration model, the optimisation's and the collision settings.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LibrarySettings {
    /// The task file, or `embedded:default`.
    pub source: String,
    pub robot: String,
    pub tip: String,
    pub scene: String,
    pub hole_ids: Vec<String>,
    /// Absent in libraries of earlier versions.
    pub fingerprint: Option<Fingerprint>,
    pub vibration: LibraryVibration,
    pub optimize: LibraryOptimize,
    pub collision: LibraryCollision,
    /// The holes this library covers when it is a shard of the task (`rivet optimize --holes`
    /// or `--shard`); absent: every hole.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<HoleRange>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LibraryVibration {
    /// N·m/rad per joint.
    pub stiffness: Vec<f64>,
    /// N·m·s/rad per joint.
    pub damping: Vec<f64>,
    pub amplitude: f64,
    pub duty: f64,
    pub harmonics: usize,
    pub rows: usize,
    pub metric: Metric,
    pub force_direction: Option<[f64; 3]>,
    /// `b` of the band metric `d` is (0: `d` at ω).
    pub omega_band: f64,
    /// `b` of the After entries' `sensitivity` (0 in libraries of earlier versions).
    pub sensitivity_band: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LibraryOptimize {
    pub configs_per_hole: usize,
    pub mode: Mode,
    pub seed: u64,
    pub distinct: f64,
    pub omegas: Vec<f64>,
    /// Faithful mode's After kept without the final projection: poses miss their holes.
    pub soft_poses: bool,
    /// rad: `d` was the largest over the hole's manifold within this distance (0: off).
    pub robust_radius: f64,
}

impl Default for LibraryOptimize {
    fn default() -> Self {
        LibraryOptimize { configs_per_hole: 0, mode: Mode::Fast, seed: 0, distinct: 0.0, omegas: Vec::new(), soft_poses: false, robust_radius: 0.0 }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LibraryCollision {
    pub rivet_tail: f64,
    pub margin: f64,
    pub ignore_pairs: Vec<(String, String)>,
    pub motion_resolution: f64,
}

impl LibrarySettings {
    /// The settings of an optimisation of `task` with `model`, `run` and `metric`.
    pub fn new(task: &Task, model: &VibrationModel, run: &RunSettings, metric: Metric, omega_band: f64) -> LibrarySettings {
        let v = &task.vibration;
        let print = fingerprint(task);
        LibrarySettings {
            source: task.source.clone(),
            robot: task.robot.source.clone(),
            tip: task.robot.tip_frame.clone(),
            scene: task.scene.source.clone(),
            hole_ids: task.scene.holes.iter().map(|h| h.id.clone()).collect(),
            fingerprint: Some(print),
            vibration: LibraryVibration {
                stiffness: model.stiffness.as_slice().to_vec(),
                damping: model.damping.as_slice().to_vec(),
                amplitude: v.amplitude,
                duty: v.duty,
                harmonics: v.harmonics,
                rows: v.rows,
                metric,
                force_direction: v.force_direction,
                omega_band,
                sensitivity_band: crate::ik::sensitivity_band(omega_band),
            },
            optimize: LibraryOptimize { configs_per_hole: run.configs_per_hole, mode: run.mode, seed: run.seed, distinct: run.distinct, omegas: run.omegas.clone(), soft_poses: run.soft_poses, robust_radius: run.robust_radius },
            collision: LibraryCollision {
                rivet_tail: task.collision.rivet_tail,
                margin: task.collision.margin,
                ignore_pairs: task.collision.ignore_pairs.clone(),
                motion_resolution: task.collision.motion_resolution,
            },
            shard: None,
        }
    }

    /// What of `task` differs from what the library was made for, or `None`: the robot, the
    /// structure and the holes by fingerprint, the vibration and collision settings field by
    /// field (the metric and ω are the library's own choice).
    pub fn mismatch(&self, task: &Task) -> Option<String> {
        let print = fingerprint(task);
        let Some(recorded) = &self.fingerprint else {
            return Some("task.fingerprint: the library records no fingerprint of its robot, structure and holes (made by an earlier rivet)".into());
        };
        for (part, ours, theirs, what) in [
            ("robot", &print.robot, &recorded.robot, "robot (its URDF or meshes)"),
            ("scene", &print.scene, &recorded.scene, "structure (the scene's obstacles or the robot's base)"),
            ("holes", &print.holes, &recorded.holes, "holes"),
        ] {
            if ours != theirs {
                return Some(format!("task.fingerprint.{part}: the task's {what} differ from the library's"));
            }
        }
        let model = task.vibration.resolve(task.robot.dof()).ok()?;
        let (v, r) = (&task.vibration, &self.vibration);
        let vibration = [
            ("stiffness", json!(model.stiffness.as_slice()), json!(r.stiffness)),
            ("damping", json!(model.damping.as_slice()), json!(r.damping)),
            ("amplitude", json!(v.amplitude), json!(r.amplitude)),
            ("duty", json!(v.duty), json!(r.duty)),
            ("harmonics", json!(v.harmonics), json!(r.harmonics)),
            ("rows", json!(v.rows), json!(r.rows)),
            ("force_direction", json!(v.force_direction), json!(r.force_direction)),
        ];
        for (field, ours, theirs) in vibration {
            if theirs != ours {
                return Some(format!("task.vibration.{field}: the task's {field} ({ours}) differs from the library's ({theirs})"));
            }
        }
        let (c, r) = (&task.collision, &self.collision);
        for (field, ours, theirs) in [
            ("rivet_tail", json!(c.rivet_tail), json!(r.rivet_tail)),
            ("margin", json!(c.margin), json!(r.margin)),
            ("ignore_pairs", json!(c.ignore_pairs), json!(r.ignore_pairs)),
        ] {
            if theirs != ours {
                return Some(format!("task.collision.{field}: the task's {field} ({ours}) differs from the library's ({theirs})"));
            }
        }
        None
    }
}

/// The optimisation's wall time and effort.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LibraryTiming {
    pub total_s: f64,
    pub threads: usize,
    pub evaluations: u64,
    pub evaluations_per_configuration: f64,
}

/// Configurations per hole and ω, with what they were made for.
#[derive(Clone, Debug, PartialEq)]
pub struct Library {
    pub settings: LibrarySettings,
    /// In the task's hole order (an interrupted optimisation holds the holes it finished).
    pub holes: Vec<HoleResult>,
    pub timing: LibraryTiming,
    /// The file it was read from, if any (named in errors).
    pub file: Option<PathBuf>,
}

impl Library {
    /// A library of `holes` made with `settings`, in `seconds` on `threads` threads.
    pub fn new(settings: LibrarySettings, holes: Vec<HoleResult>, seconds: f64, threads: usize) -> Library {
        let evaluations: u64 = holes.iter().map(|h| h.evaluations).sum();
        let kept: usize = holes.iter().flat_map(|h| h.solutions.iter().map(|s| s.after.len())).sum();
        let timing = LibraryTiming { total_s: seconds, threads, evaluations, evaluations_per_configuration: evaluations as f64 / kept.max(1) as f64 };
        Library { settings, holes, timing, file: None }
    }

    /// The document (`LIBRARY.json`).
    pub fn to_json(&self) -> Value {
        let mut doc = self.head();
        doc["holes"] = Value::Array(self.holes.iter().map(HoleResult::to_json).collect());
        doc
    }

    /// The document with `holes` null.
    fn head(&self) -> Value {
        let s = &self.settings;
        json!({
            "software": {"name": "rivet", "version": env!("CARGO_PKG_VERSION")},
            "task": s,
            "seed": s.optimize.seed,
            "mode": s.optimize.mode.name(),
            "metric": s.vibration.metric.name(),
            "omegas": s.optimize.omegas,
            "holes": null,
            "timing": self.timing,
        })
    }

    /// Written atomically: JSON, one configuration per line; Arrow IPC for a path ending in
    /// `.arrow`, `.feather` or `.ipc` (see [`super::columnar`]).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        let bytes = if columnar::is_columnar(path) { columnar::encode(self)? } else { self.to_json_text().into_bytes() };
        crate::output::write_atomically(path, &bytes).map_err(|e| Error::io(path, "write", &e))
    }

    /// The JSON file's text: `to_json` laid out by [`crate::output::to_json_lines`], the holes
    /// written in parallel, each entry serialised straight to its line.
    pub fn to_json_text(&self) -> String {
        use rayon::prelude::*;
        let holes: Vec<String> = self
            .holes
            .par_iter()
            .map(|h| {
                let mut text = String::new();
                h.write_lines(&mut text, 2);
                text
            })
            .collect();
        crate::output::to_json_lines_with_laid_out_objects(&self.head(), "holes", &holes)
    }

    /// Parses a library document; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Library, Error> {
        let parsed = parse_library(text).map_err(|e| Error::Format(format!("{file}: {e}")))?;
        Library::assemble(parsed, file)
    }

    /// Reads a library file whole, JSON or Arrow IPC (told apart by the file's first bytes).
    pub fn load(path: &Path) -> Result<Library, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read library", &e))?;
        let file = path.display().to_string();
        let mut library = if columnar::looks_columnar(&bytes) { columnar::decode(bytes, &file, None, 0)? } else { Library::parse(&text_of(bytes, &file)?, &file)? };
        library.file = Some(path.to_path_buf());
        Ok(library)
    }

    /// What planning needs of a library file: at most the first `m` After entries per hole and
    /// ω (the sub-library of M), no Before entries, every configuration checked to have `dof`
    /// values. Several times faster than [`Library::load`] on a large library.
    pub fn load_for_planning(path: &Path, m: Option<usize>, dof: usize) -> Result<Library, Error> {
        if m == Some(0) {
            return Err(Error::invalid("configs_per_hole", "expected at least 1, found 0"));
        }
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read library", &e))?;
        let mut library = if columnar::looks_columnar(&bytes) {
            columnar::decode(bytes, &file, Some(m.unwrap_or(usize::MAX)), dof)?
        } else {
            let parsed = parse_library_for_planning(&text_of(bytes, &file)?, m, dof).map_err(|e| Error::Format(format!("{file}: {e}")))?;
            Library::assemble(parsed, &file)?
        };
        library.file = Some(path.to_path_buf());
        Ok(library)
    }

    pub(super) fn assemble(parsed: ParsedLibrary, file: &str) -> Result<Library, Error> {
        // A library without recorded settings (hand-made, or of an early version) is read with
        // empty ones; planning from it then fails on the checks against the task, by name.
        let settings: LibrarySettings = if parsed.task.is_null() {
            LibrarySettings::default()
        } else {
            serde_path_to_error::deserialize(parsed.task).map_err(|e| {
                let path = e.path().to_string();
                let at = if path == "." { "task".to_string() } else { format!("task.{path}") };
                Error::Format(format!("{file}: {at}: {}", e.inner()))
            })?
        };
        let timing: LibraryTiming = if parsed.timing.is_null() { LibraryTiming::default() } else { serde_json::from_value(parsed.timing).map_err(|e| Error::Format(format!("{file}: timing: {e}")))? };
        Ok(Library { settings, holes: parsed.holes, timing, file: None })
    }

    /// How errors name this library: its file, or `the library`.
    pub fn name(&self) -> String {
        self.file.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "the library".into())
    }

    /// The sub-library at one ω: the first `m` After entries of each hole there (all for
    /// `usize::MAX`), its settings recording that ω alone.
    pub fn at_omega(&self, omega: f64, m: usize) -> Library {
        let holes = at_omega(&self.holes, omega, m);
        let mut settings = self.settings.clone();
        settings.optimize.omegas = vec![omega];
        Library { settings, holes, timing: self.timing.clone(), file: self.file.clone() }
    }

    /// Checks that the library was made for `task`: the same holes in the same order, and the
    /// same robot, structure and vibration and collision settings.
    pub fn check_against(&self, task: &Task) -> Result<(), Error> {
        let file = self.name();
        if self.settings.optimize.soft_poses {
            return Err(Error::Format(format!(
                "{file}: task.optimize.soft_poses: the library holds faithful mode's soft poses, which miss their holes by their pose error; plan with a library of exact poses (without --soft-poses)"
            )));
        }
        let ours: Vec<&str> = task.scene.holes.iter().map(|h| h.id.as_str()).collect();
        let theirs: Vec<&str> = self.settings.hole_ids.iter().map(String::as_str).collect();
        if !theirs.is_empty() && theirs != ours {
            let first = theirs.iter().zip(&ours).position(|(a, b)| a != b).unwrap_or(theirs.len().min(ours.len()));
            return Err(Error::Format(format!(
                "{file}: task.hole_ids: the library was made for another task ({} holes; this task ({}) has {}; they differ from position {first})",
                theirs.len(),
                task.source,
                ours.len()
            )));
        }
        for h in &self.holes {
            if !ours.contains(&h.id.as_str()) {
                return Err(Error::Format(format!("{file}: hole `{}` is not a hole of the task ({}): the library comes from another task", h.id, task.source)));
            }
        }
        if let Some(differs) = self.settings.mismatch(task) {
            return Err(Error::Format(format!("{file}: {differs}: re-run `rivet optimize` for this task")));
        }
        Ok(())
    }

    /// The holes (with a configuration) that hold fewer than M After entries at some ω: their
    /// manifold offers no more distinct configurations (a six-axis arm's is a curve). Per hole
    /// and ω, the count.
    pub fn short_holes(&self) -> Vec<(String, f64, usize)> {
        let m = self.settings.optimize.configs_per_hole;
        self.holes
            .iter()
            .flat_map(|h| h.solutions.iter().filter(|s| !s.after.is_empty() && s.after.len() < m).map(move |s| (h.id.clone(), s.omega, s.after.len())))
            .collect()
    }

    /// The hole of this id.
    pub fn hole(&self, id: &str) -> Option<&HoleResult> {
        self.holes.iter().find(|h| h.id == id)
    }
}

/// A JSON library's text.
fn text_of(bytes: Vec<u8>, file: &str) -> Result<String, Error> {
    String::from_utf8(bytes).map_err(|e| Error::Format(format!("{file}: not UTF-8 text at byte {} (neither a JSON library nor an Arrow IPC one)", e.utf8_error().valid_up_to())))
}

/// The holes' solutions at one ω only, the first `m` After entries of each.
pub fn at_omega(holes: &[HoleResult], omega: f64, m: usize) -> Vec<HoleResult> {
    holes
        .iter()
        .map(|h| {
            let solutions: Vec<OmegaSolutions> = h
                .solutions
                .iter()
                .filter(|s| s.omega == omega)
                .map(|s| OmegaSolutions { after: s.after.iter().take(m).cloned().collect(), ..s.clone() })
                .collect();
            HoleResult { solutions, ..h.clone() }
        })
        .collect()
}

/// Whether `library` (of one ω key) holds configurations at `omega`.
pub fn has_omega(holes: &[HoleResult], omega: f64) -> bool {
    let key = omega_key(omega);
    holes.iter().any(|h| h.solutions.iter().any(|s| omega_key(s.omega) == key))
}
