//! The reachability pre-check of a hole: how many of a few hundred seeded random starts project
//! onto its contact target, and why the others fail (no convergence, joint limits, collision
//! with which obstacle or link).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::optimize::random_configuration;
use super::project::{project_to_hole, ProjectSettings};
use crate::collision::CollisionWorld;
use crate::math::Pose;
use crate::model::Robot;
use crate::task::Hole;

/// What the starts at one hole gave.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reachability {
    pub hole: String,
    pub starts: usize,
    /// Projected within the tolerances, inside the limits and free of collision.
    pub reached: usize,
    /// Did not converge onto the target (out of reach, or a singular region).
    pub not_converged: usize,
    pub joint_limits: usize,
    pub collision: usize,
    /// The pairs the colliding projections touch, most frequent first: `(robot link, obstacle
    /// or link, count)`.
    pub colliding_pairs: Vec<(String, String, usize)>,
}

impl Reachability {
    /// In words: what keeps the hole from being reached, when something does.
    pub fn explanation(&self) -> String {
        if self.reached > 0 {
            return format!("{} of {} starts reach it", self.reached, self.starts);
        }
        if self.collision == 0 {
            return format!("none of {} starts converged onto it inside the joint limits (out of reach?)", self.starts);
        }
        let (link, other, n) = &self.colliding_pairs[0];
        let share = 100.0 * *n as f64 / self.collision as f64;
        format!("{} of {} projections collide, {share:.0} % of them `{link}` with `{other}`", self.collision, self.starts, )
    }
}

/// Projects `starts` seeded random configurations onto the hole's contact target (`rivet_tail`
/// out of the surface) and counts the outcomes. The stream depends on the seed and `index` only.
pub fn reachability(robot: &Robot, world: &CollisionWorld, world_from_base: &Pose, hole: &Hole, rivet_tail: f64, starts: usize, seed: u64, index: u64) -> Reachability {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let target = hole.contact(rivet_tail);
    let settings = ProjectSettings::default();
    let mut out = Reachability { hole: hole.id.clone(), starts, reached: 0, not_converged: 0, joint_limits: 0, collision: 0, colliding_pairs: Vec::new() };
    for _ in 0..starts {
        let q0 = random_configuration(robot, &mut rng);
        let Some(q) = project_to_hole(robot, world_from_base, &target, &q0, &settings) else {
            out.not_converged += 1;
            continue;
        };
        if !robot.within_limits(&q) {
            out.joint_limits += 1;
            continue;
        }
        let check = world.check(robot, &q);
        if check.collisions.is_empty() {
            out.reached += 1;
            continue;
        }
        out.collision += 1;
        for [a, b] in check.collisions {
            match out.colliding_pairs.iter_mut().find(|(x, y, _)| *x == a && *y == b) {
                Some(entry) => entry.2 += 1,
                None => out.colliding_pairs.push((a, b, 1)),
            }
        }
    }
    out.colliding_pairs.sort_by(|x, y| y.2.cmp(&x.2).then_with(|| (&x.0, &x.1).cmp(&(&y.0, &y.1))));
    out
}
