//! Fast mode's After: cover the hole's self-motion manifold, descend in the task's null space
//! from the best basins, and keep the M lowest-`d` configurations that are pairwise distinct.
//!
//! With the authors' light damping `d` along the (2-D, for a 7-axis arm) manifold has sharp
//! resonance spikes and many basins, so descent from each random start stays in its basin. The
//! cover (the Before population and as many extra projected starts) finds the low basins;
//! projected-gradient descent (`Δq = −N ∇d`, re-projected onto the task, accepted only when
//! valid and lower) reaches their floors; the M lowest distinct points of everything visited,
//! grown as a lattice from those floors, are the After set. Its best points and local minima
//! then descend (conjugate gradient) to the floors of the narrow valleys beside resonances, and
//! the lowest valleys are followed along their length (a valley one hundredth of a radian
//! across and radians long is common where two modes cross: the lattice's rows miss it).

use super::library::{Dropped, Origin, OriginKind};
use super::near::NearSet;
use super::problem::HoleProblem;

/// Seeds descended per hole and ω; the lattice grows from their floors.
const DESCENT_SEEDS: usize = 12;
/// Minimum joint-space distance between descent seeds (rad).
const SEED_SPACING: f64 = 0.5;
const DESCENT_ITERATIONS: usize = 40;
/// Scouts descended per hole and ω: their floors are offered to the finished lattice.
const SCOUTS: usize = 12;
/// Minimum joint-space distance between scouts, and from a scout to a seed (rad).
const SCOUT_SPACING: f64 = 0.3;
/// The best After points descended to their basin's floor at the end.
const POLISHED: usize = 12;
/// And as many more of the lattice's local minima (lower than every point within
/// `MINIMUM_RADIUS` × the distinctness distance), lowest first.
const POLISHED_MINIMA: usize = 16;
const MINIMUM_RADIUS: f64 = 1.6;
/// The polish: conjugate-gradient steps at most (a floor beside a resonance is a narrow valley,
/// along which steepest descent zigzags).
const POLISH_ITERATIONS: usize = 200;
/// A lattice point's neighbours lie this many distinctness distances away.
const LATTICE_STEP: f64 = 1.005;
/// Valleys followed per hole and ω, from the lowest polished floors at least
/// `VALLEY_SPACING` × the distinctness distance apart.
const VALLEYS: usize = 4;
const VALLEY_SPACING: f64 = 3.0;
/// Points along a valley each way at most, and the conjugate-gradient steps that bring each
/// back to the valley's floor.
const VALLEY_POINTS: usize = 80;
const VALLEY_POLISH: usize = 8;
/// A valley's point is offered only when its `d` is below this fraction of every chosen
/// point's within the distinctness distance: a valley narrower than the lattice's spacing,
/// not a row laid across a broad floor the lattice already packs.
const VALLEY_GAIN: f64 = 0.8;
const VALLEY_MISSES: usize = 10;

/// The joint-space Euclidean distance (see [`crate::model::Wrap::distance`] for joints that wrap).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Projected-gradient descent of `d` in the task's null space from `q0`; the accepted iterates.
pub fn descend(hp: &HoleProblem, q0: &[f64], d0: f64, omega: f64) -> Vec<(Vec<f64>, f64)> {
    descend_with(hp, q0, d0, omega, DESCENT_ITERATIONS, false)
}

/// [`descend`] for at most `iterations` steps; with `conjugate`, each direction is the
/// Polak–Ribière (PR+) conjugate of the projected gradient, projected onto the null space at the
/// new point (steepest descent where that is not a descent direction).
pub fn descend_with(hp: &HoleProblem, q0: &[f64], d0: f64, omega: f64, iterations: usize, conjugate: bool) -> Vec<(Vec<f64>, f64)> {
    let mut s = Descent::new(q0, d0);
    for _ in 0..iterations {
        let Some((_, g)) = hp.d_gradient(&s.q, omega) else { break };
        let Some((dir, norm)) = s.direction(hp, g, conjugate) else { break };
        let mut accepted = false;
        for _ in 0..LINE_TRIALS {
            if let Ok(qn) = hp.accept(&s.trial(&dir, norm)) {
                let dn = hp.d(&qn, omega);
                if s.offer(qn, dn) {
                    accepted = true;
                    break;
                }
            }
            s.step *= 0.5;
        }
        if !accepted || s.step < MIN_STEP {
            break;
        }
    }
    s.path
}

/// [`descend_with`] from each of `starts`, the descents advanced together: each iteration's
/// gradients in the kernel's lanes, then the line searches round by round, each round's trials
/// accepted together ([`HoleProblem::accept_all`]) and their `d` taken in the kernel's lanes. Each path is
/// [`descend_with`]'s from its start, to the bit (the same evaluations, in another order).
pub fn descend_all(hp: &HoleProblem, starts: &[(&[f64], f64)], omega: f64, iterations: usize, conjugate: bool) -> Vec<Vec<(Vec<f64>, f64)>> {
    let mut all: Vec<(Descent, bool)> = starts.iter().map(|(q, d)| (Descent::new(q, *d), true)).collect();
    for _ in 0..iterations {
        let running: Vec<usize> = (0..all.len()).filter(|&i| all[i].1).collect();
        if running.is_empty() {
            break;
        }
        let gradients = hp.d_gradient_all(&running.iter().map(|&i| all[i].0.q.clone()).collect::<Vec<_>>(), omega);
        // The descents searching along their direction: (which, direction, its norm).
        let mut searching = Vec::with_capacity(running.len());
        for (&i, gradient) in running.iter().zip(gradients) {
            let (s, on) = &mut all[i];
            match gradient.and_then(|(_, g)| s.direction(hp, g, conjugate)) {
                Some((dir, norm)) => searching.push((i, dir, norm)),
                None => *on = false,
            }
        }
        for _ in 0..LINE_TRIALS {
            if searching.is_empty() {
                break;
            }
            let trials: Vec<Vec<f64>> = searching.iter().map(|(i, dir, norm)| all[*i].0.trial(dir, *norm)).collect();
            let free = hp.accept_all(&trials);
            let reached: Vec<Vec<f64>> = free.iter().flatten().cloned().collect();
            let mut values = hp.d_all(&reached, omega).into_iter();
            let mut next = Vec::with_capacity(searching.len());
            for ((i, dir, norm), qn) in searching.into_iter().zip(free) {
                let (s, on) = &mut all[i];
                if let Some(qn) = qn
                    && s.offer(qn, values.next().expect("a value per free trial"))
                {
                    *on = s.step >= MIN_STEP;
                    continue;
                }
                s.step *= 0.5;
                next.push((i, dir, norm));
            }
            searching = next;
        }
        // No trial accepted.
        for (i, _, _) in searching {
            all[i].1 = false;
        }
    }
    all.into_iter().map(|(s, _)| s.path).collect()
}

/// Trials of a line search: the step halves after each refused one.
const LINE_TRIALS: usize = 8;
/// A descent stops when its step falls below this (rad).
const MIN_STEP: f64 = 1e-4;

/// A descent's state from one iteration to the next.
struct Descent {
    q: Vec<f64>,
    d: f64,
    /// rad along the direction.
    step: f64,
    /// The last projected gradient and direction (conjugate descents).
    previous: Option<(nalgebra::DVector<f64>, nalgebra::DVector<f64>)>,
    /// The accepted iterates.
    path: Vec<(Vec<f64>, f64)>,
}

impl Descent {
    fn new(q0: &[f64], d0: f64) -> Descent {
        Descent { q: q0.to_vec(), d: d0, step: 0.05, previous: None, path: Vec::new() }
    }

    /// The direction from the gradient `g` at `q` and its norm; `None` where there is none.
    fn direction(&mut self, hp: &HoleProblem, g: nalgebra::DVector<f64>, conjugate: bool) -> Option<(nalgebra::DVector<f64>, f64)> {
        let projector = hp.null_space(&self.q);
        let g = &projector * g;
        let mut dir = -&g;
        if conjugate {
            if let Some((g0, p0)) = &self.previous {
                let beta = (g.dot(&(&g - g0)) / g0.dot(g0)).max(0.0);
                let p = &projector * (&dir + p0 * beta);
                if p.dot(&g) < 0.0 {
                    dir = p;
                }
            }
            self.previous = Some((g.clone(), dir.clone()));
        }
        let norm = dir.norm();
        (!norm.is_nan() && norm > 1e-12).then_some((dir, norm))
    }

    /// The configuration one step along `dir` (of norm `norm`), before its projection.
    fn trial(&self, dir: &nalgebra::DVector<f64>, norm: f64) -> Vec<f64> {
        self.q.iter().zip(dir.iter()).map(|(qi, di)| qi + di * (self.step / norm)).collect()
    }

    /// Moves to the valid trial `qn` when its `dn` is lower, the step growing; whether it did.
    fn offer(&mut self, qn: Vec<f64>, dn: f64) -> bool {
        if !(dn < self.d) {
            return false;
        }
        self.path.push((qn.clone(), dn));
        (self.q, self.d) = (qn, dn);
        self.step = (self.step * 1.5).min(0.3);
        true
    }
}

/// A candidate in the best-first expansion, ordered by `d` (lowest first), with the origin of
/// the chain that reached it.
struct Candidate {
    d: f64,
    q: Vec<f64>,
    origin: Origin,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.d.total_cmp(&other.d).is_eq()
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.d.total_cmp(&self.d)
    }
}

/// Orthonormal vectors spanning the task's null space at `q` (2 for a 7-axis arm on the 5-DoF
/// task). When the last joint moves in the null space (the roll about the normal, for a tip on
/// its axis) the first vector is that joint's direction projected, so that neighbouring points
/// orient their hexagons alike and the expansion packs like one lattice.
fn null_basis(hp: &HoleProblem, q: &[f64]) -> Vec<nalgebra::DVector<f64>> {
    let projector = hp.null_space(q);
    let eigen = nalgebra::SymmetricEigen::new(projector.clone());
    let mut basis: Vec<nalgebra::DVector<f64>> =
        (0..eigen.eigenvalues.len()).filter(|&i| eigen.eigenvalues[i] > 0.5).map(|i| eigen.eigenvectors.column(i).into_owned()).collect();
    let n = q.len();
    if basis.len() == 2 && n > 0 {
        let roll = projector.column(n - 1).into_owned();
        if roll.norm() > 0.5 {
            let first = roll.normalize();
            let second = basis.iter().map(|b| b - &first * first.dot(b)).max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap();
            basis = vec![first, second.normalize()];
        }
    }
    basis
}

/// A point of the search: configuration, `d`, and where its chain started.
type Point = (Vec<f64>, f64, Origin);

/// The After set: up to `m` distinct configurations with `d` and the origin of each: the
/// Before or cover point where the chain of descent and expansion steps that reached it began,
/// and the chain's length. Points whose `d` is not finite are never candidates.
///
/// Best-first expansion over the manifold: every point of the cover and every seed's floor is
/// a candidate; the lowest candidate not within `distinct` of a chosen one is chosen, and its
/// neighbours one step (1.005 × `distinct`) away in six directions of the null space's plane,
/// projected and valid, become candidates. The chosen set is the M lowest distinct points
/// reachable from the basins, which fills the low-`d` regions before it climbs out of them.
///
/// Then the polish: the best points and the lattice's local minima descend (conjugate
/// gradient) to their floor, and keep it where it stays distinct from the rest. A floor that
/// would crowd other points, or a scout's floor (scouts: the next lowest cover points, descended
/// apart from the seeds so that they grow no lattice of their own), takes the place of the
/// points within `distinct` of it when it is lower than every chosen point: the lowest such
/// floor only, and the lattice grows back to M.
///
/// Last, the valleys: from the four lowest floors (three distinctness distances apart at
/// least) the walk goes both ways along the valley's direction (where `d` curves least), a
/// lattice step at a time, each point brought back to the valley's floor. The points it finds
/// lower than 0.8 × every chosen point near them are offered with every candidate so far, and
/// the After set is chosen again, lowest first.
pub fn after_set(
    hp: &HoleProblem,
    before: &[(Vec<f64>, f64)],
    cover: &[Vec<f64>],
    omega: f64,
    m: usize,
    distinct: f64,
    dropped: &mut Dropped,
) -> Vec<(Vec<f64>, f64, Origin)> {
    let wrap = &hp.problem.wrap;
    let origin = |kind, index, d| Origin { kind, index, d, chain: 0 };
    let mut pool: Vec<Point> = before.iter().enumerate().map(|(i, (q, d))| (q.clone(), *d, origin(OriginKind::Before, i, *d))).collect();
    for (j, (q, d)) in cover.iter().zip(hp.d_all(cover, omega)).enumerate() {
        if d.is_finite() {
            pool.push((q.clone(), d, origin(OriginKind::Cover, j, d)));
        } else {
            dropped.no_displacement += 1;
        }
    }
    pool.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut seeds: Vec<Point> = Vec::new();
    for p in &pool {
        if seeds.len() == DESCENT_SEEDS {
            break;
        }
        if seeds.iter().all(|(s, _, _)| wrap.distance(s, &p.0) >= SEED_SPACING) {
            seeds.push(p.clone());
        }
    }
    // Scouts: the next lowest points, closer together than the seeds; their floors are offered
    // to the finished lattice instead of growing lattices of their own.
    let mut scouts: Vec<Point> = Vec::new();
    for p in &pool {
        if scouts.len() == SCOUTS {
            break;
        }
        if seeds.iter().chain(&scouts).all(|(s, _, _)| wrap.distance(s, &p.0) >= SCOUT_SPACING) {
            scouts.push(p.clone());
        }
    }
    // The scouts and the seeds descend together.
    let starts: Vec<(&[f64], f64)> = scouts.iter().chain(&seeds).map(|(q, d, _)| (q.as_slice(), *d)).collect();
    let mut paths = descend_all(hp, &starts, omega, DESCENT_ITERATIONS, false).into_iter();
    let offers: Vec<Point> = scouts
        .iter()
        .zip(paths.by_ref())
        .filter_map(|((_, _, o), steps)| {
            let chain = steps.len();
            steps.into_iter().last().map(|(q, d)| (q, d, Origin { chain: o.chain + chain, ..*o }))
        })
        .collect();
    for ((_, _, o), steps) in seeds.iter().zip(paths) {
        pool.extend(steps.into_iter().enumerate().map(|(k, (q, d))| (q, d, Origin { chain: o.chain + k + 1, ..*o })));
    }
    let n = hp.problem.robot.dof();
    let mut generated = NearSet::new(wrap, n, 0.5 * distinct);
    for (q, _, _) in &pool {
        generated.insert(q);
    }
    let mut lattice = Lattice {
        hp,
        omega,
        distinct,
        step: LATTICE_STEP * distinct.max(1e-3),
        generated,
        expanded: NearSet::new(wrap, n, 0.0),
        queue: std::collections::BinaryHeap::new(),
        seen: Vec::new(),
        chosen_near: NearSet::new(wrap, n, distinct),
        chosen: Vec::with_capacity(m),
    };
    for p in pool {
        lattice.offer(p);
    }
    lattice.fill(m, dropped);
    // The lattice samples a basin's floor only to within its spacing: the best points descend
    // to their floor, and keep it where it stays distinct from the rest.
    let mut order: Vec<usize> = (0..lattice.chosen.len()).collect();
    order.sort_by(|&a, &b| lattice.chosen[a].1.total_cmp(&lattice.chosen[b].1));
    let distinct_from_rest = |chosen: &[Point], k: usize, q: &[f64]| chosen.iter().enumerate().all(|(j, (c, _, _))| j == k || wrap.distance(c, q) > distinct);
    // Floors that would crowd other points: (the point that descended, its floor).
    let mut crowded: Vec<(Option<usize>, Point)> = Vec::new();
    // Every floor reached, the valleys' starts.
    let mut floors: Vec<Point> = offers.clone();
    let mut picks: Vec<usize> = order.iter().copied().take(POLISHED).collect();
    let radius = MINIMUM_RADIUS * distinct;
    for &k in order.iter().skip(POLISHED) {
        if picks.len() >= POLISHED + POLISHED_MINIMA {
            break;
        }
        let (qk, dk, _) = &lattice.chosen[k];
        if lattice.chosen.iter().all(|(c, dc, _)| !(dc < dk) || wrap.distance(c, qk) > radius) {
            picks.push(k);
        }
    }
    // The picks descend together: each from its own point, which no other pick's floor replaces.
    let starts: Vec<(&[f64], f64)> = picks.iter().map(|&k| (lattice.chosen[k].0.as_slice(), lattice.chosen[k].1)).collect();
    let polished = descend_all(hp, &starts, omega, POLISH_ITERATIONS, true);
    for (k, steps) in picks.into_iter().zip(polished) {
        let ok = lattice.chosen[k].2;
        let Some((q, d)) = steps.last() else { continue };
        let floor = (q.clone(), *d, Origin { chain: ok.chain + steps.len(), ..ok });
        floors.push(floor.clone());
        if distinct_from_rest(&lattice.chosen, k, q) {
            lattice.seen.push(floor.clone());
            lattice.chosen[k] = floor;
        } else {
            crowded.push((Some(k), floor));
        }
    }
    crowded.extend(offers.into_iter().map(|p| (None, p)));
    // The lowest of those floors, when lower than every point, takes the place of the points
    // within `distinct` of it (the point that reached it moves there), and the lattice grows
    // back to M.
    let best = lattice.chosen.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    if let Some((k, floor)) = crowded.into_iter().filter(|(_, p)| p.1 < best).min_by(|a, b| a.1.1.total_cmp(&b.1.1)) {
        let near: Vec<bool> = lattice.chosen.iter().enumerate().map(|(j, (c, _, _))| Some(j) != k && wrap.distance(c, &floor.0) <= distinct).collect();
        let mut kept: Vec<Point> = Vec::with_capacity(m);
        for (j, (point, near)) in lattice.chosen.drain(..).zip(near).enumerate() {
            if !near && Some(j) != k {
                kept.push(point);
            }
        }
        if k.is_none() && kept.len() == m {
            // A scout's floor far from every point replaces the highest.
            let worst = (0..kept.len()).max_by(|&a, &b| kept[a].1.total_cmp(&kept[b].1)).expect("m ≥ 1");
            kept.remove(worst);
        }
        lattice.chosen_near = NearSet::new(wrap, n, distinct);
        for (q, _, _) in &kept {
            lattice.chosen_near.insert(q);
        }
        lattice.chosen = kept;
        lattice.offer(floor);
        lattice.fill(m, dropped);
    }
    // A floor beside a resonance is often one point across and long along: the lowest floors'
    // valleys are followed, and when they hold points lower than the highest chosen, the
    // lattice is chosen again, lowest first, from every candidate and those points.
    floors.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut starts: Vec<&Point> = Vec::new();
    for f in &floors {
        if starts.len() == VALLEYS {
            break;
        }
        if starts.iter().all(|s| wrap.distance(&s.0, &f.0) > VALLEY_SPACING * distinct) {
            starts.push(f);
        }
    }
    let highest = lattice.chosen.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let limit = if lattice.chosen.len() < m { f64::INFINITY } else { highest };
    let mut valley: Vec<Point> = Vec::new();
    let chosen = &lattice.chosen;
    let gains = |p: &Point| p.1 < VALLEY_GAIN * chosen.iter().filter(|c| wrap.distance(&c.0, &p.0) <= distinct).map(|c| c.1).fold(f64::INFINITY, f64::min);
    for start in starts {
        valley.extend(follow_valley(hp, start, omega, lattice.step, distinct, limit, &gains));
    }
    if !valley.is_empty() {
        lattice.refill(valley, m, dropped);
    }
    lattice.chosen
}

/// The direction along the valley at `q`: the eigenvector of the smaller eigenvalue of `d`'s
/// Hessian in the null space's plane (central differences of the projected gradient), on the
/// side of `along`. `None` where the null space is not a plane or the gradient fails.
fn valley_direction(hp: &HoleProblem, q: &[f64], omega: f64, along: &nalgebra::DVector<f64>) -> Option<nalgebra::DVector<f64>> {
    let basis = null_basis(hp, q);
    if basis.len() != 2 {
        return None;
    }
    let h = 1e-5;
    let mut hessian = nalgebra::Matrix2::zeros();
    for (j, b) in basis.iter().enumerate() {
        let at = |sign: f64| -> Option<nalgebra::DVector<f64>> {
            let x: Vec<f64> = q.iter().zip(b.iter()).map(|(qi, bi)| qi + sign * h * bi).collect();
            hp.d_gradient(&x, omega).map(|(_, g)| g)
        };
        let difference = (at(1.0)? - at(-1.0)?) / (2.0 * h);
        for (i, c) in basis.iter().enumerate() {
            hessian[(i, j)] = c.dot(&difference);
        }
    }
    let hessian = 0.5 * (hessian + hessian.transpose());
    let eigen = nalgebra::SymmetricEigen::new(hessian);
    let k = if eigen.eigenvalues[0] <= eigen.eigenvalues[1] { 0 } else { 1 };
    let u = &basis[0] * eigen.eigenvectors[(0, k)] + &basis[1] * eigen.eigenvectors[(1, k)];
    let u = if u.dot(along) < 0.0 { -u } else { u };
    u.iter().all(|x| x.is_finite()).then_some(u)
}

/// Points along the valley through the floor `start`, both ways, one `step` apart: each step
/// goes along the valley's direction, is projected (onto the manifold's edge beyond a limit)
/// and descends a few conjugate-gradient steps back to the valley's floor where that keeps it
/// more than `distinct` from the point before. The points for which `gains` holds are kept;
/// the walk stops at an invalid point, one above `limit`, or after `VALLEY_MISSES` in a row
/// that do not gain (the valley has run into a floor the lattice packs).
fn follow_valley(hp: &HoleProblem, start: &Point, omega: f64, step: f64, distinct: f64, limit: f64, gains: &dyn Fn(&Point) -> bool) -> Vec<Point> {
    let wrap = &hp.problem.wrap;
    let mut line = Vec::new();
    let Some(first) = null_basis(hp, &start.0).into_iter().next() else { return line };
    for sign in [1.0, -1.0] {
        let (mut q, mut along) = (start.0.clone(), &first * sign);
        let (mut chain, mut misses) = (start.2.chain, 0);
        for _ in 0..VALLEY_POINTS {
            let Some(u) = valley_direction(hp, &q, omega, &along) else { break };
            let trial: Vec<f64> = q.iter().zip(u.iter()).map(|(qi, ui)| qi + step * ui).collect();
            let Ok(qn) = hp.project(&trial).or_else(|_| hp.project_to_limits(&trial)) else { break };
            if !(wrap.distance(&q, &qn) > distinct) || !hp.is_free(&qn) {
                break;
            }
            let dn = hp.d(&qn, omega);
            let polished = descend_with(hp, &qn, dn, omega, VALLEY_POLISH, true);
            let (qn, dn) = polished.into_iter().rev().find(|(p, _)| wrap.distance(&q, p) > distinct).unwrap_or((qn, dn));
            if !(dn < limit) {
                break;
            }
            chain += 1;
            let point = (qn.clone(), dn, Origin { chain, ..start.2 });
            if gains(&point) {
                line.push(point);
                misses = 0;
            } else {
                misses += 1;
                if misses == VALLEY_MISSES {
                    break;
                }
            }
            along = u;
            q = qn;
        }
    }
    line
}

/// The best-first expansion's state: the candidates, every point generated so far, and the
/// chosen points.
struct Lattice<'h, 'a, 'p> {
    hp: &'h HoleProblem<'a, 'p>,
    omega: f64,
    distinct: f64,
    /// rad between a point and its neighbours.
    step: f64,
    generated: NearSet<'p>,
    /// The chosen points whose neighbours have been generated.
    expanded: NearSet<'p>,
    queue: std::collections::BinaryHeap<Candidate>,
    /// Every candidate offered.
    seen: Vec<Point>,
    chosen_near: NearSet<'p>,
    chosen: Vec<Point>,
}

impl Lattice<'_, '_, '_> {
    fn offer(&mut self, (q, d, origin): Point) {
        self.seen.push((q.clone(), d, origin));
        self.queue.push(Candidate { d, q, origin });
    }

    /// Chooses again from nothing, lowest first, among every candidate offered and `extra`.
    fn refill(&mut self, extra: Vec<Point>, m: usize, dropped: &mut Dropped) {
        for (q, _, _) in &extra {
            self.generated.insert(q);
        }
        self.seen.extend(extra);
        self.queue = self.seen.iter().map(|(q, d, origin)| Candidate { d: *d, q: q.clone(), origin: *origin }).collect();
        self.chosen_near = NearSet::new(&self.hp.problem.wrap, self.hp.problem.robot.dof(), self.distinct);
        self.chosen.clear();
        self.fill(m, dropped);
    }

    /// Chooses the lowest candidate not within `distinct` of a chosen point, and queues its
    /// neighbours, until `m` are chosen or no candidate is left.
    fn fill(&mut self, m: usize, dropped: &mut Dropped) {
        let hp = self.hp;
        while self.chosen.len() < m {
            let Some(Candidate { d, q, origin }) = self.queue.pop() else { break };
            if self.chosen_near.any_within(&q) {
                continue;
            }
            self.chosen_near.insert(&q);
            if self.expanded.any_within(&q) {
                self.chosen.push((q, d, origin));
                continue;
            }
            self.expanded.insert(&q);
            let basis = null_basis(hp, &q);
            // Six neighbours at 60° in the null space's plane (hexagonal packing), or ± each basis
            // vector when the null space is not two-dimensional.
            let directions: Vec<nalgebra::DVector<f64>> = if basis.len() == 2 {
                (0..6).map(|k| {
                    let a = std::f64::consts::FRAC_PI_3 * k as f64;
                    &basis[0] * a.cos() + &basis[1] * a.sin()
                }).collect()
            } else {
                basis.iter().flat_map(|b| [b.clone(), -b]).collect()
            };
            let mut fresh: Vec<Vec<f64>> = Vec::with_capacity(directions.len());
            let step_out = |direction: &nalgebra::DVector<f64>, length: f64| -> Vec<f64> { q.iter().zip(direction.iter()).map(|(qi, di)| qi + length * di).collect() };
            // The neighbours' first projections together (the projection's lanes).
            let first = hp.project_all(&directions.iter().map(|direction| step_out(direction, self.step)).collect::<Vec<_>>());
            let projected: Vec<Option<Vec<f64>>> = directions
                .iter()
                .zip(first)
                .map(|(direction, first)| {
                    let trial = |length: f64| step_out(direction, length);
                    // A curved manifold brings a projected neighbour nearer than the step: one that
                    // falls within `distinct` of its point is sent out again, in proportion.
                    // One that does not reach the manifold within the limits is brought onto its
                    // edge, where the lowest `d` often lies (it falls toward a limit).
                    first
                        .and_then(|qn| {
                            let reached = hp.problem.wrap.distance(&q, &qn);
                            if reached > self.distinct || !(reached > 0.0) { Ok(qn) } else { hp.project(&trial(self.step * self.step / reached)) }
                        })
                        .or_else(|_| hp.project_to_limits(&trial(self.step)))
                        .ok()
                })
                .collect();
            // Near a point already generated, a neighbour is dropped whether it collides or not:
            // the collision checks (together) are those of the neighbours away from every point
            // generated before this expansion, and each is read after the test against the
            // points its earlier siblings added (`fresh`: generated since).
            let away: Vec<Vec<f64>> = projected.into_iter().flatten().filter(|qn| !self.generated.any_within(qn)).collect();
            let checks = hp.are_free(&away.iter().map(Vec::as_slice).collect::<Vec<_>>());
            for (qn, free) in away.into_iter().zip(checks) {
                if free && !fresh.iter().any(|f| self.generated.is_within(f, &qn)) {
                    self.generated.insert(&qn);
                    fresh.push(qn);
                }
            }
            // The new neighbours' d together (the kernel's lanes), queued in the order found.
            let values = hp.d_all(&fresh, self.omega);
            for (qn, dn) in fresh.into_iter().zip(values) {
                if dn.is_finite() {
                    self.offer((qn, dn, Origin { chain: origin.chain + 1, ..origin }));
                } else {
                    dropped.no_displacement += 1;
                }
            }
            self.chosen.push((q, d, origin));
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::ik::problem::Problem;
    use crate::vibration::Metric;

    /// Descents advanced together give each start's lone descent, to the bit, with the same
    /// number of evaluations: the plain metric (the kernel's lanes) and the band metric (one by
    /// one), steepest and conjugate, from eleven valid configurations on each of two holes.
    #[test]
    fn descents_together_are_each_descent_alone() {
        let cell = crate::pipeline::Cell::new(crate::task::default_task()).unwrap();
        let task = &cell.task;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut compared = 0;
        for band in [0.0, 0.05] {
            let problem = Problem::new(&task.robot, &cell.world, task.scene.world_from_base, &cell.model, Metric::Impact, band, task.collision.rivet_tail);
            for index in [5, 40] {
                let hole = task.scene.holes[index].contact(task.collision.rivet_tail);
                let setup = HoleProblem::new(&problem, hole.clone());
                let mut starts: Vec<(Vec<f64>, f64)> = Vec::new();
                while starts.len() < 11 {
                    if let Ok(q) = setup.accept(&crate::ik::random_configuration(&task.robot, &mut rng)) {
                        let d = setup.d(&q, 70.0);
                        starts.push((q, d));
                    }
                }
                for (iterations, conjugate) in [(40, false), (60, true)] {
                    let alone = HoleProblem::new(&problem, hole.clone());
                    let each: Vec<Vec<(Vec<f64>, f64)>> = starts.iter().map(|(q, d)| descend_with(&alone, q, *d, 70.0, iterations, conjugate)).collect();
                    let together = HoleProblem::new(&problem, hole.clone());
                    let refs: Vec<(&[f64], f64)> = starts.iter().map(|(q, d)| (q.as_slice(), *d)).collect();
                    let all = descend_all(&together, &refs, 70.0, iterations, conjugate);
                    let bits = |paths: &[Vec<(Vec<f64>, f64)>]| -> Vec<Vec<(Vec<u64>, u64)>> {
                        paths.iter().map(|p| p.iter().map(|(q, d)| (q.iter().map(|x| x.to_bits()).collect(), d.to_bits())).collect()).collect()
                    };
                    assert_eq!(bits(&all), bits(&each), "band {band}, hole {index}, conjugate {conjugate}");
                    assert_eq!(together.evaluations.get(), alone.evaluations.get(), "band {band}, hole {index}: the same evaluations");
                    assert!(each.iter().filter(|p| p.len() > 3).count() >= 5, "most starts descend: {:?}", each.iter().map(Vec::len).collect::<Vec<_>>());
                    compared += each.len();
                }
            }
        }
        assert_eq!(compared, 88);
    }
}
