//! `rivet check`: configurations and joint paths against the task's structure and the robot itself.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use serde_json::{json, Value};

use super::inspect::read_configurations;
use super::Failure;
use rivet::collision::ConfigurationCheck;
use rivet::task::{default_task, load_task_file, Task};
use rivet::Cell;

#[derive(Args)]
#[command(group = clap::ArgGroup::new("input").required(true).multiple(true).args(["configs", "path", "holes"]))]
pub struct CheckArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// A JSON array of joint vectors, each checked on its own.
    #[arg(long, value_name = "FILE.json")]
    configs: Option<PathBuf>,
    /// A JSON array of joint vectors: the waypoints of a path, whose consecutive motions are checked.
    #[arg(long, value_name = "FILE.json")]
    path: Option<PathBuf>,
    /// The reachability pre-check of every hole: how many seeded random starts project onto it
    /// (tip on the rivet's tail, axis along −normal) inside the limits and free of collision,
    /// and why the others fail (no convergence, limits, collision with which obstacle).
    #[arg(long)]
    holes: bool,
    /// Starts per hole for --holes.
    #[arg(long, value_name = "N", default_value_t = 200, allow_negative_numbers = true)]
    starts: usize,
    /// With `[[cell.station]]`: the station whose base --configs and --path are checked from.
    #[arg(long, value_name = "NAME")]
    station: Option<String>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
}

/// `rivet check --holes`: prints the pre-check of every hole; whether every hole is reached.
fn check_holes(cell: &Cell, starts: usize, json: bool) -> Result<bool, Failure> {
    if starts == 0 {
        return Err(Failure::Usage(anyhow!("--starts: expected at least 1, found 0")));
    }
    let task = &cell.task;
    let rows = cell.reachability_of_holes(starts);
    if json {
        println!("{}", rivet::output::to_json_lines(&json!({"task": task.source, "starts": starts, "holes": rows})));
    } else {
        println!("{:<10} {:>8} {:>10} {:>8} {:>10}  most frequent collision", "hole", "reached", "no conv.", "limits", "collision");
        for r in &rows {
            let pair = r.colliding_pairs.first().map(|(a, b, n)| format!("{a} – {b} ({n})")).unwrap_or_default();
            println!("{:<10} {:>8} {:>10} {:>8} {:>10}  {pair}", r.hole, r.reached, r.not_converged, r.joint_limits, r.collision);
        }
        let unreachable: Vec<&rivet::ik::Reachability> = rows.iter().filter(|r| r.reached == 0).collect();
        for r in &unreachable {
            println!("{}: {}", r.hole, r.explanation());
        }
        println!("{} of {} holes reached by some start", rows.len() - unreachable.len(), rows.len());
    }
    Ok(rows.iter().all(|r| r.reached > 0))
}

/// The cell of the task (the embedded default without a path), its warnings (links that no
/// check can see among them) printed on stderr.
pub fn load_cell(path: Option<&PathBuf>) -> Result<Cell, Failure> {
    let cell = match path {
        None => Cell::embedded(),
        Some(p) => Cell::load(p).map_err(super::fail)?,
    };
    for w in cell.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(cell)
}

/// The task (the embedded default without a path), its warnings printed on stderr.
pub fn load_task(path: Option<&PathBuf>) -> anyhow::Result<Task> {
    let task = match path {
        None => default_task(),
        Some(p) => load_task_file(p)?,
    };
    for w in &task.warnings {
        eprintln!("warning: {w}");
    }
    Ok(task)
}

fn check_json(q: &[f64], check: &ConfigurationCheck) -> Value {
    json!({"q": q, "valid": check.valid(), "within_limits": check.within_limits, "collisions": check.collisions})
}

pub fn run(args: CheckArgs) -> Result<(), Failure> {
    let cell = load_cell(args.task.as_ref())?;
    if args.holes {
        let all = check_holes(&cell, args.starts, args.json)?;
        if args.configs.is_none() && args.path.is_none() {
            return if all { Ok(()) } else { Err(Failure::Invalid) };
        }
    }
    let at = match &args.station {
        Some(name) => cell.station(name).map_err(|e| Failure::Usage(anyhow!("--station: {e}")))?,
        None if !cell.stations.is_empty() => {
            let names: Vec<&str> = cell.task.cell.stations.iter().map(|s| s.name.as_str()).collect();
            return Err(Failure::Usage(anyhow!("the task places the robot at stations ({}): name the one to check from with --station", names.join(", "))));
        }
        None => &cell,
    };
    let (task, world) = (&cell.task, &at.world);
    let robot = &task.robot;
    let mut doc = serde_json::Map::new();
    doc.insert("task".into(), json!(task.source));
    if let Some(name) = &args.station {
        doc.insert("station".into(), json!(name));
    }
    let mut all_valid = true;
    let mut text = String::new();
    if let Some(file) = &args.configs {
        let configs = read_configurations(file, robot)?;
        let mut out = Vec::new();
        for (i, q) in configs.iter().enumerate() {
            let check = world.check(robot, q);
            let clearance = world.clearance(robot, q);
            all_valid &= check.valid();
            let mut entry = check_json(q, &check);
            entry["clearance"] = json!(clearance.distance);
            entry["closest"] = json!(clearance.pair);
            out.push(entry);
            let status = if check.valid() { "valid" } else if !check.within_limits { "INVALID (outside the joint limits)" } else { "INVALID" };
            let closest = clearance.pair.map(|[a, b]| format!("{a} – {b}")).unwrap_or_else(|| "—".into());
            text += &format!("configuration {i}: {status}; clearance {:.2} mm ({closest})\n", clearance.distance * 1e3);
            for [a, b] in &check.collisions {
                text += &format!("  collision: {a} – {b}\n");
            }
        }
        doc.insert("configurations".into(), Value::Array(out));
    }
    if let Some(file) = &args.path {
        let waypoints = read_configurations(file, robot)?;
        if waypoints.len() < 2 {
            return Err(Failure::Failed(anyhow!("{}: expected at least two waypoints for a path, found {}", file.display(), waypoints.len())));
        }
        let mut motions = Vec::new();
        for (i, pair) in waypoints.windows(2).enumerate() {
            let first = world.first_motion_collision(robot, &pair[0], &pair[1]);
            all_valid &= first.is_none();
            let collision = first.as_ref().map(|c| {
                let mut v = check_json(&c.q, &c.check);
                v["fraction"] = json!(c.fraction);
                v
            });
            text += &match &first {
                None => format!("motion {i} → {}: valid ({} checks)\n", i + 1, world.motion_steps(robot, &pair[0], &pair[1]) + 1),
                Some(c) => {
                    let what = if c.check.within_limits { c.check.collisions.iter().map(|[a, b]| format!("{a} – {b}")).collect::<Vec<_>>().join(", ") } else { "outside the joint limits".into() };
                    format!("motion {i} → {}: INVALID at {:.1} % ({what})\n", i + 1, c.fraction * 100.0)
                }
            };
            motions.push(json!({"from": i, "to": i + 1, "valid": first.is_none(), "collision": collision}));
        }
        doc.insert("motions".into(), Value::Array(motions));
    }
    doc.insert("valid".into(), json!(all_valid));
    if args.json {
        println!("{}", serde_json::to_string_pretty(&Value::Object(doc))?);
    } else {
        print!("{text}");
        println!("{}", if all_valid { "all valid" } else { "some invalid" });
    }
    if !all_valid {
        return Err(Failure::Invalid);
    }
    Ok(())
}
