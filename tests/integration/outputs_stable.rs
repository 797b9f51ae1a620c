//! The outputs of the commands on a small cell, compared with those recorded in
//! `tests/data/golden/expected/` (timing fields aside): a change of the code's layout must not
//! change a number. `RIVET_BLESS=1 cargo test --release --test integration outputs_stable::` records them
//! anew, for a change that means to change them.

use crate::common;

use std::path::{Path, PathBuf};

use common::{rivet, timeless};

const TASK: &str = "tests/data/golden/task.toml";
const READY: &str = "0,-0.785398,0,-2.356194,0,1.570796,0.785398";

fn expected_dir() -> PathBuf {
    PathBuf::from("tests/data/golden/expected")
}

fn ok(args: &[&str]) -> String {
    let o = rivet(args);
    assert_eq!(o.status.code(), Some(0), "rivet {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// Compares (or, blessing, records) one output file.
fn compare(name: &str, produced: &Path, failures: &mut Vec<String>) {
    let text = std::fs::read_to_string(produced).unwrap();
    let expected = expected_dir().join(name);
    if std::env::var_os("RIVET_BLESS").is_some() {
        std::fs::write(&expected, &text).unwrap();
        return;
    }
    let recorded = std::fs::read_to_string(&expected).unwrap_or_else(|e| panic!("{}: {e}", expected.display()));
    let same = if name.ends_with(".json") {
        // Compared as text once the timings are blanked: key order and every digit count.
        let parse = |t: &str| serde_json::to_string(&timeless(serde_json::from_str(t).unwrap())).unwrap();
        parse(&text) == parse(&recorded)
    } else {
        text == recorded
    };
    if !same {
        failures.push(format!("{name}: differs from {}", expected.display()));
    }
}

#[test]
fn the_commands_outputs_are_those_recorded() {
    let dir = std::env::temp_dir().join(format!("rivet-golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let run = at("run");
    ok(&["run", "--task", TASK, "--quick", "--configs-per-hole", "6", "--threads", "2", "--out", &run]);
    let library = at("library.json");
    ok(&["optimize", "--task", TASK, "--threads", "2", "--out", &library]);
    let plan = at("plan.json");
    let printed = ok(&["plan", "--task", TASK, "--library", &library, "--omega", "100", "--compare", "--out", &plan]);
    assert!(printed.contains("Fig. 6"));
    let replan = at("replan.json");
    ok(&["replan", "--task", TASK, "--library", &library, "--plan", &plan, "--at", "R-M05", "--order", "L-T05,L-M06,R-B05,R-M06", "--configs-per-hole", "4", "--out", &replan]);
    let with_start = at("plan_start.json");
    ok(&["plan", "--task", TASK, "--library", &library, "--start", READY, "--selector", "min-displacement", "--lambda", "2", "--out", &with_start]);
    std::fs::write(dir.join("table.txt"), ok(&["table", &library])).unwrap();

    let mut failures = Vec::new();
    for name in ["library_70.json", "library_100.json", "plan_robotsp.json", "plan_baseline.json", "plan_replan.json", "trajectory.csv", "results.json"] {
        compare(&format!("run_{name}"), &dir.join("run").join(name), &mut failures);
    }
    for name in ["library.json", "plan.json", "replan.json", "plan_start.json", "table.txt"] {
        compare(name, &dir.join(name), &mut failures);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
