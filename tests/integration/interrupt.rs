//! Ctrl-C during `rivet optimize`: the library holds the finished holes, no half-written file is
//! left, and `--resume` completes it to the library of an uninterrupted run.

use crate::common;

use std::time::Duration;

use common::{holes_csv, rivet, scratch, timeless};
use rivet::task::default_task;
use serde_json::Value;

/// Three ω: one thread takes several seconds over the 16 holes, so that the Ctrl-C at 1.2 s
/// falls within the run however fast the machine.
const OMEGAS: &str = "70,100,150";

#[test]
fn an_interrupted_optimisation_keeps_its_finished_holes_and_resumes() {
    let csv = scratch("int-holes.csv", &holes_csv(default_task().scene.holes.iter().step_by(4)));
    let task = scratch("int-task.toml", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 500\n", csv.display()));
    let dir = std::env::temp_dir().join(format!("rivet-interrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("library.json");
    let t = task.to_str().unwrap();

    let child = std::process::Command::new(env!("CARGO_BIN_EXE_rivet"))
        .args(["optimize", "--task", t, "--omega", OMEGAS, "--threads", "1", "--out", library.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1200));
    let kill = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stopped by Ctrl-C: {stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    let partial: Value = serde_json::from_str(&std::fs::read_to_string(&library).unwrap()).expect("a whole JSON file");
    let kept = partial["holes"].as_array().unwrap().len();
    assert!(kept < 16, "interrupted before the end ({kept} of 16 holes)");
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).filter(|n| n != "library.json").collect();
    assert!(leftovers.is_empty(), "no temporary file left behind: {leftovers:?}");

    let resumed = dir.join("resumed.json");
    let o = rivet(&["optimize", "--task", t, "--omega", OMEGAS, "--resume", library.to_str().unwrap(), "--out", resumed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = dir.join("fresh.json");
    let o = rivet(&["optimize", "--task", t, "--omega", OMEGAS, "--out", fresh.to_str().unwrap()]);
    assert!(o.status.success());
    let read = |p: &std::path::Path| -> Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let (resumed, fresh) = (read(&resumed), read(&fresh));
    assert_eq!(resumed["holes"].as_array().unwrap().len(), 16);
    for (i, h) in partial["holes"].as_array().unwrap().iter().enumerate() {
        assert_eq!(h["solutions"], resumed["holes"][i]["solutions"], "a finished hole is kept as it was");
    }
    assert_eq!(timeless(resumed), timeless(fresh), "resuming gives the uninterrupted run's library");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ctrl_c_while_run_plans_stops_at_the_next_segment_keeps_the_libraries_and_exits_130() {
    use std::io::{BufRead, BufReader};
    let out = std::env::temp_dir().join(format!("rivet-interrupt-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rivet"))
        .args(["run", "--quick", "--threads", "1", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the planning stage, then press Ctrl-C.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "the run ended before planning: {seen}");
        seen += &line;
        if line.starts_with("[4/8]") {
            break;
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    assert!(std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{seen}{rest}");
    assert!(rest.contains("interrupted"), "{rest}");
    for omega in ["70", "100", "150"] {
        let text = std::fs::read_to_string(out.join(format!("library_{omega}.json"))).unwrap();
        let library: Value = serde_json::from_str(&text).expect("the libraries are whole");
        assert_eq!(library["holes"].as_array().unwrap().len(), 64);
    }
    assert!(!out.join("report.html").exists(), "the run stopped before the report");
    let leftovers: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).filter(|n| n.starts_with('.') || n.ends_with(".tmp")).collect();
    assert!(leftovers.is_empty(), "no temporary file left behind: {leftovers:?}");
    // `--resume` continues from the saved libraries: they are kept as they were, and the run
    // completes; with another seed it is refused.
    let saved = std::fs::read_to_string(out.join("library_70.json")).unwrap();
    let o = rivet(&["run", "--quick", "--seed", "3", "--resume", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("other settings"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = rivet(&["run", "--quick", "--resume", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("resuming: 64 of 64 holes"), "{stderr}");
    assert!(out.join("report.html").exists());
    let again: Value = serde_json::from_str(&std::fs::read_to_string(out.join("library_70.json")).unwrap()).unwrap();
    let before: Value = serde_json::from_str(&saved).unwrap();
    assert_eq!(timeless(again)["holes"], timeless(before)["holes"], "the saved holes are kept");
    std::fs::remove_dir_all(&out).unwrap();
}
