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
    /// Median of the After entries' `sensitivity` (absent in libraries of earlier versions).
    pub median_sensitivity: Option<f64>,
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
            let mut sensitivity: Vec<f64> = Vec::new();
            for s in solutions {
                sensitivity.extend(s.after.iter().filter_map(|a| a.sensitivity));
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
                median_sensitivity: median(&mut sensitivity),
            });
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::library::{After, Dropped, HoleStatus, OmegaSolutions, Origin, OriginKind, Solution};

    fn hole(group: &str, before: &[f64], after: &[(f64, f64)]) -> HoleResult {
        let solutions = vec![OmegaSolutions {
            omega: 70.0,
            before: before.iter().map(|&d| Solution { q: vec![0.0], d }).collect(),
            after: after
                .iter()
                .map(|&(d, origin_d)| After {
                    q: vec![0.0],
                    d,
                    before_index: Some(0),
                    origin: Some(Origin { kind: OriginKind::Before, index: 0, d: origin_d, chain: 1 }),
                    position_error: 0.0,
                    axis_error: 0.0,
                    clearance: 0.0,
                    sensitivity: None,
                    worst_omega: None,
                    resonance_margin: None,
                })
                .collect(),
        }];
        HoleResult { id: group.into(), group: group.into(), cluster: String::new(), status: HoleStatus::Ok, reason: String::new(), solutions, dropped: Dropped::default(), evaluations: 0, seconds: 0.0 }
    }

    #[test]
    fn an_empty_group_has_no_median_and_worse_afters_are_counted() {
        let holes = vec![hole("top", &[3.0, 1.0, 2.0], &[(0.5, 1.0), (1.5, 1.0)]), hole("bottom", &[], &[])];
        let cells = table_one(&holes);
        assert_eq!(cells[0].before_median, Some(2.0));
        assert_eq!(cells[0].after_median, Some(1.0));
        assert_eq!(cells[0].reduction_percent, Some(50.0));
        assert_eq!((cells[0].worse_than_origin, cells[0].with_origin), (1, 2));
        assert_eq!((cells[1].before_median, cells[1].after_median, cells[1].reduction_percent), (None, None, None));
    }
}
