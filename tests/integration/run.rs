//! `rivet run --quick` end to end: every output file, and its figures against the libraries and
//! plans it wrote; an existing or unwritable output folder.

use crate::common;

use std::path::Path;

use common::{rivet, scratch};
use serde_json::Value;

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// The median of pooled values, written independently of the crate's.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

fn joint_path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()).sum()
}

#[test]
fn quick_run_writes_consistent_outputs() {
    let out = std::env::temp_dir().join(format!("rivet-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = rivet(&["run", "--quick", "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let results = read(&out.join("results.json"));
    // On the default task a failed segment or a motion the final validation rejects is a bug.
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    for key in ["robotsp", "baseline"] {
        assert_eq!(results["fig6"][key]["failed_segments"], 0, "{key}");
        assert_eq!(results["fig6"][key]["valid"], true, "{key}");
    }
    assert_eq!(results["replan"]["metrics"]["valid"], true);
    assert!(results["fig7"].as_array().unwrap().iter().all(|r| r["valid"] == true), "every tour of the sweep valid");
    assert_eq!(results["plan_seed"], 0);
    assert_eq!(results["mode"], "fast");
    assert_eq!(results["configs_per_hole"], 50);
    assert_eq!(results["software"]["version"], env!("CARGO_PKG_VERSION"));

    // Table I against the libraries: medians pooled over every configuration of the group.
    let table = results["table_one"].as_array().unwrap();
    assert_eq!(table.len(), 9, "3 groups × 3 ω");
    for omega in ["70", "100", "150"] {
        let library = read(&out.join(format!("library_{omega}.json")));
        assert_eq!(library["omegas"], serde_json::json!([omega.parse::<f64>().unwrap()]));
        let holes = library["holes"].as_array().unwrap();
        assert_eq!(holes.len(), 64);
        for group in ["top", "middle", "bottom"] {
            let pool = |which: &str| -> Vec<f64> {
                holes
                    .iter()
                    .filter(|h| h["group"] == group)
                    .flat_map(|h| h["solutions"][omega][which].as_array().unwrap().iter().map(|s| s["d"].as_f64().unwrap()))
                    .collect()
            };
            let (before, after) = (pool("before"), pool("after"));
            // After entries worse than the configuration their chain started from, counted
            // from the library's own records.
            let worse = holes
                .iter()
                .filter(|h| h["group"] == group)
                .flat_map(|h| h["solutions"][omega]["after"].as_array().unwrap().iter())
                .filter(|a| a["d"].as_f64().unwrap() > a["origin"]["d"].as_f64().unwrap())
                .count();
            assert!(after.len() <= 50 * holes.iter().filter(|h| h["group"] == group).count());
            let cell = table.iter().find(|c| c["group"] == group && c["omega"].as_f64() == omega.parse().ok()).unwrap();
            assert_eq!(cell["before_median"].as_f64().unwrap(), median(before.clone()), "{omega} {group}");
            assert_eq!(cell["after_median"].as_f64().unwrap(), median(after.clone()), "{omega} {group}");
            assert_eq!(cell["after_count"].as_u64().unwrap() as usize, after.len());
            assert_eq!(cell["worse_than_origin"].as_u64().unwrap() as usize, worse, "{omega} {group}");
            assert_eq!(cell["with_origin"].as_u64().unwrap() as usize, after.len());
            let reduction = 100.0 * (1.0 - median(after) / median(before));
            assert!((cell["reduction_percent"].as_f64().unwrap() - reduction).abs() < 1e-9);
        }
    }

    // Fig. 6 against the plans; the trajectory against its own waypoints and the CSV.
    let robotsp = read(&out.join("plan_robotsp.json"));
    let baseline = read(&out.join("plan_baseline.json"));
    for (plan, key) in [(&robotsp, "robotsp"), (&baseline, "baseline")] {
        for metric in ["trajectory_length", "mean_displacement", "selection_length", "selection_s", "planning_s", "shortcut_s"] {
            assert_eq!(plan["metrics"][metric], results["fig6"][key][metric], "{key}.{metric}");
        }
        let path: Vec<Vec<f64>> = plan["path"].as_array().unwrap().iter().map(numbers).collect();
        assert!((joint_path_length(&path) - plan["metrics"]["trajectory_length"].as_f64().unwrap()).abs() < 1e-9);
        assert_eq!(plan["metrics"]["valid"], true, "{key}: every motion certified by the final validation");
        assert_eq!(plan["seed"], 0);
        assert_eq!(plan["edge_cost"], "paper");
        assert_eq!(plan["task"], "embedded:default");
        let d: Vec<f64> = plan["selected"].as_array().unwrap().iter().map(|s| s["d"].as_f64().unwrap()).collect();
        assert!((d.iter().sum::<f64>() / d.len() as f64 - plan["metrics"]["mean_displacement"].as_f64().unwrap()).abs() < 1e-15);
    }
    assert_eq!(robotsp["selector"], "robotsp");
    assert_eq!(baseline["selector"], "min-displacement");
    let ratio = robotsp["metrics"]["trajectory_length"].as_f64().unwrap() / baseline["metrics"]["trajectory_length"].as_f64().unwrap();
    assert_eq!(results["fig6"]["trajectory_ratio"].as_f64().unwrap(), ratio);

    // trajectory.csv: the timed tour at 100 Hz (t, q, q̇, q̈, the step, its hole, the hole in contact).
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 21 + 3);
    assert_eq!((header[0], header[1], header[8], header[15]), ("t", "panda_joint1", "qd_panda_joint1", "qdd_panda_joint1"));
    let rows: Vec<(Vec<f64>, String)> = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            (cells[..22].iter().map(|x| x.parse().unwrap()).collect(), cells[24].to_string())
        })
        .collect();
    assert!(rows.windows(2).all(|w| (w[1].0[0] - w[0].0[0] - 0.01).abs() < 1e-9), "100 Hz");
    let path: Vec<Vec<f64>> = robotsp["path"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!(rows[0].0[1..8], path[0][..], "from the path's start");
    assert!(rows.last().unwrap().0[1..8].iter().zip(path.last().unwrap()).all(|(a, b)| (a - b).abs() < 1e-12), "to its end");
    let duration = robotsp["timing"]["total_s"].as_f64().unwrap();
    assert!(rows.last().unwrap().0[0] >= duration && rows.last().unwrap().0[0] < duration + 0.01);
    // The hole column names the holes in contact, in the tour's order, each at its configuration.
    let mut contacts: Vec<&str> = rows.iter().map(|r| r.1.as_str()).filter(|h| !h.is_empty()).collect();
    contacts.dedup();
    let order: Vec<&str> = robotsp["order"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(contacts, order, "every hole in contact, in order");
    for (r, hole) in rows.iter().filter(|r| !r.1.is_empty()).map(|r| (r, &r.1)) {
        let selected = robotsp["selected"].as_array().unwrap().iter().find(|s| s["hole"] == hole.as_str()).unwrap();
        assert_eq!(r.0[1..8], numbers(&selected["q"])[..], "{hole}: in contact at its configuration");
        assert!(r.0[8..22].iter().all(|x| *x == 0.0), "at rest in contact");
    }

    // Fig. 7: both selectors at M = 1, 10, 50; M = 50 is the plans above; at M = 1 there is
    // nothing to choose, so both selectors choose alike.
    let sweep = results["fig7"].as_array().unwrap();
    let ms: Vec<u64> = sweep.iter().map(|r| r["configs_per_hole"].as_u64().unwrap()).collect();
    assert_eq!(ms, [1, 1, 10, 10, 50, 50]);
    for r in sweep.iter().filter(|r| r["configs_per_hole"] == 50) {
        let plan = if r["selector"] == "robotsp" { &robotsp } else { &baseline };
        assert_eq!(r["trajectory_length"], plan["metrics"]["trajectory_length"]);
    }
    let at_one: Vec<&Value> = sweep.iter().filter(|r| r["configs_per_hole"] == 1).collect();
    assert_eq!(at_one[0]["mean_displacement"], at_one[1]["mean_displacement"]);
    assert_eq!(at_one[0]["selection_length"], at_one[1]["selection_length"]);

    // The replanning: from the hole halfway, the rest of the tour reversed.
    let replan = read(&out.join("plan_replan.json"));
    let order: Vec<&str> = robotsp["order"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let half = order.len() / 2;
    assert_eq!(replan["replan"]["at"], order[half]);
    let expected: Vec<&str> = order[half + 1..].iter().rev().copied().collect();
    let got: Vec<&str> = replan["order"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(got, expected);
    assert_eq!(results["replan"]["remaining"].as_u64().unwrap() as usize, expected.len());

    // The report: self-contained, with every figure.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for figure in ["table-one", "spread-70", "spread-100", "spread-150", "fig6-length", "fig6-displacement", "fig7-time-robotsp", "fig7-time-min-displacement", "fig7-length", "robot-0", "animation"] {
        assert!(html.contains(&format!("data-figure=\"{figure}\"")), "report.html lacks {figure}");
    }
    for external in ["src=\"http", "href=\"http", "src=\"//", "href=\"//", "@import"] {
        assert!(!html.contains(external), "report.html refers to an external resource ({external})");
    }

    // An existing folder is not written into without --force, and is left as it was.
    let before = std::fs::metadata(out.join("results.json")).unwrap().modified().unwrap();
    let o = rivet(&["run", "--quick", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::metadata(out.join("results.json")).unwrap().modified().unwrap(), before);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn an_output_folder_that_cannot_be_made_is_reported_before_any_work() {
    let file = scratch("not-a-folder", "x");
    let out = file.join("results");
    let o = rivet(&["run", "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("output folder") && stderr.contains(out.to_str().unwrap()), "{stderr}");
    assert!(!stderr.contains("optimize"), "no stage may start: {stderr}");

    let o = rivet(&["run", "--out", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a folder"));
}

#[test]
fn run_obeys_the_task_and_its_seed_reaches_planning() {
    let csv = scratch("obey-holes.csv", &common::panel_holes_csv(&["R-T05", "R-T06", "R-M04"]));
    let task = scratch(
        "obey-task.toml",
        &format!("holes = \"{}\"\n[vibration]\nomegas = [70.0]\n[optimize]\nmode = \"faithful\"\n[plan]\norder = [\"R-M04\", \"R-T06\", \"R-T05\"]\nseed = 11\n", csv.display()),
    );
    let out = std::env::temp_dir().join(format!("rivet-run-obey-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = |seed: Option<&str>| {
        let mut args = vec!["run", "--task", task.to_str().unwrap(), "--configs-per-hole", "3", "--force", "--out", out.to_str().unwrap()];
        if let Some(s) = seed {
            args.extend(["--seed", s]);
        }
        let o = rivet(&args);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        (read(&out.join("results.json")), read(&out.join("plan_robotsp.json")), read(&out.join("library_70.json")))
    };
    let (results, plan, library) = run(None);
    assert_eq!(library["mode"], "faithful", "[optimize] mode is obeyed");
    assert_eq!(results["mode"], "faithful");
    assert_eq!(plan["order"], serde_json::json!(["R-M04", "R-T06", "R-T05"]), "[plan] order is obeyed");
    assert_eq!((results["plan_seed"].clone(), plan["seed"].clone()), (serde_json::json!(11), serde_json::json!(11)));
    let (results, plan, library) = run(Some("4"));
    assert_eq!((results["seed"].clone(), library["seed"].clone()), (serde_json::json!(4), serde_json::json!(4)));
    assert_eq!((results["plan_seed"].clone(), plan["seed"].clone()), (serde_json::json!(4), serde_json::json!(4)), "--seed reaches planning");
    std::fs::remove_dir_all(&out).unwrap();
}
