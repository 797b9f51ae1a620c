//! The paper's Table I: the reduction of the median `d` from Before to After, per group and ω,
//! pooling every configuration of every hole in the group (as the authors did).

use super::library::HoleResult;

/// One cell: medians in m and the reduction in % (absent for a group without configurations),
/// and how many After configurations are worse than the configuration their chain started from.
#[derive(Clone, Debug, PartialEq)]
pub struct TableCell {
    pub group: String,
    pub omega: f64,
    pub before_median: Option<f64>,
    pub after_median: Option<f64>,
    pub reduction_percent: Option<f64>,
    pub before_count: usize,
    pub after_count: usize,
    /// After entries with a recorded origin whose `d` is above the origin's.
    pub worse_than_origin: usize,
    /// After entries with a recorded origin.
    pub with_origin: usize,
}

/// The paper's Table I (%), for the default panel's groups at 70, 100, 150 rad/s.
pub fn paper_reduction(group: &str, omega: f64) -> Option<f64> {
    let column = match group {
        "top" => 0,
        "middle" => 1,
        "bottom" => 2,
        _ => return None,
    };
    let row = [(70.0, [82.9, 67.79, 78.17]), (100.0, [51.8, 54.94, 56.4]), (150.0, [62.52, 50.98, 50.74])];
    row.iter().find(|(w, _)| *w == omega).map(|(_, r)| r[column])
}

/// The median; `None` for no values.
pub fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) })
}

/// Groups in order of first appearance, ω ascending.
pub fn table_one(holes: &[HoleResult]) -> Vec<TableCell> {
    let mut groups: Vec<String> = Vec::new();
    let mut omegas: Vec<f64> = Vec::new();
    for h in holes {
        if !groups.contains(&h.group) {
            groups.push(h.group.clone());
        }
        for s in &h.solutions {
            if !omegas.contains(&s.omega) {
                omegas.push(s.omega);
            }
        }
    }
    omegas.sort_by(f64::total_cmp);
    let mut cells = Vec::new();
    for &omega in &omegas {
        for g in &groups {
            let solutions = holes.iter().filter(|h| &h.group == g).flat_map(|h| h.solutions.iter().filter(|s| s.omega == omega));
            let (mut before, mut after): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
            let (mut worse, mut with_origin) = (0, 0);
            for s in solutions {
                before.extend(s.before.iter().map(|b| b.d));
                after.extend(s.after.iter().map(|a| a.d));
                for o in s.after.iter().filter_map(|a| a.origin.map(|o| (a.d, o.d))) {
                    with_origin += 1;
                    worse += usize::from(o.0 > o.1);
                }
            }
            let (bc, ac) = (before.len(), after.len());
            let (bm, am) = (median(&mut before), median(&mut after));
            let reduction = bm.zip(am).map(|(b, a)| 100.0 * (1.0 - a / b));
            cells.push(TableCell {
                group: g.clone(),
                omega,
                before_median: bm,
                after_median: am,
                reduction_percent: reduction,
                before_count: bc,
                after_count: ac,
                worse_than_origin: worse,
                with_origin,
            });
        }
    }
    cells
}
