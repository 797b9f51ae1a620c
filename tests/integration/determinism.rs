//! Same task and seed, same outputs: the library and the plan written with 1 and with 2 worker
//! threads are byte-identical once the timing fields (kept in their own fields) are blanked.

use crate::common;

use common::{panel_holes_csv, rivet, scratch, without_timings};
use serde_json::Value;

fn normalised(path: &std::path::Path) -> String {
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    without_timings(&mut doc);
    serde_json::to_string_pretty(&doc).unwrap()
}

#[test]
fn library_and_plan_do_not_depend_on_the_number_of_threads() {
    let ids = ["R-T03", "R-M05", "R-B03", "L-M05", "L-T02"];
    let csv = scratch("det-holes.csv", &panel_holes_csv(&ids));
    let task = scratch("det-task.toml", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 8\nseed = 5\n", csv.display()));
    let t = task.to_str().unwrap();
    let optimized = |threads: &str| {
        let library = scratch(&format!("det-lib-{threads}.json"), "");
        let o = rivet(&["optimize", "--task", t, "--omega", "70,100", "--threads", threads, "--out", library.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        library
    };
    let libraries = [optimized("1"), optimized("2")];
    // Both plans from the same library, so that only planning differs.
    let planned = |threads: &str| {
        let plan = scratch(&format!("det-plan-{threads}.json"), "");
        let o = rivet(&["plan", "--task", t, "--library", libraries[0].to_str().unwrap(), "--selector", "min-displacement", "--threads", threads, "--out", plan.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        plan
    };
    let plans = [planned("1"), planned("2")];
    assert_eq!(normalised(&libraries[0]), normalised(&libraries[1]), "library, 1 vs 2 threads");
    assert_eq!(normalised(&plans[0]), normalised(&plans[1]), "plan, 1 vs 2 threads");
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(&plans[0]).unwrap()).unwrap();
    assert!(plan["segments"].as_array().unwrap().len() == ids.len() - 1 && plan["metrics"]["valid"] == true);
}
