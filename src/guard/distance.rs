//! The exact two-stage distance between the arms (method.md §3).
//!
//! Stage 1 bounds every link pair's distance from below with the coarse models
//! ([`coarse_bound`]); stage 2 runs GJK on pairs in increasing order of bound and stops as soon
//! as the next bound is not below the best exact distance found. Since no pair whose bound is at
//! least the best can beat it, the answer is the all-pairs minimum. Ties between pairs break
//! towards the lower pair index in both modes, so both give the same witness points.

use super::data::Data;
use super::model::{DistanceMode, Model};
use crate::geometry::gjk;
use crate::geometry::primitives::coarse_bound;
use crate::robot::puma560::{forward_kinematics, DOF};
use crate::Vec3;

/// Bounds are lowered by this much before pruning, so that a bound that is tight (a box edge on
/// its cylinder's surface) and rounded up by a few ulps never prunes the true minimum.
const PRUNE_MARGIN: f64 = 1e-9;

/// The closest pair of bodies between the two arms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Minimum distance between the arms' polytopes (m); 0 in contact.
    pub distance: f64,
    /// Closest point on arm 1 (world frame).
    pub p1: Vec3,
    /// Closest point on arm 2 (world frame).
    pub p2: Vec3,
    /// Unit vector from arm 1 towards arm 2 along which the repulsion acts: `(p2 − p1)/d` when
    /// separated; in contact, see [`Separation::collision`].
    pub normal: Vec3,
    /// Index of arm 1's body in [`Model::bodies`].
    pub body1: usize,
    /// Index of arm 2's body.
    pub body2: usize,
    /// Link number of arm 1's body.
    pub link1: u8,
    /// Link number of arm 2's body.
    pub link2: u8,
    /// Whether the closest bodies touch or overlap. The distance is then 0, `normal` is the
    /// direction of least penetration (EPA) from arm 1's body into arm 2's, and `p1`, `p2` are
    /// the deepest points. Where EPA cannot tell (a flat contact, or no convergence) `normal`
    /// falls back to the shortest vector between the two bodies' principal axes, or between
    /// their vertex centroids, or between the bases — never zero.
    pub collision: bool,
    /// Penetration depth (m): how far arm 2's body must move along `normal` to separate;
    /// 0 when separated or touching.
    pub depth: f64,
    /// GJK calls made.
    pub gjk_calls: u32,
    /// The most GJK iterations any call needed.
    pub gjk_iterations: u32,
}

/// Runs forward kinematics for both arms into `data.frames`, then [`separation`].
pub fn distance(
    model: &Model,
    data: &mut Data,
    q1: &[f64; DOF],
    q2: &[f64; DOF],
    mode: DistanceMode,
) -> Separation {
    distance_within(model, data, q1, q2, mode, 0.0)
}

/// The minimum distance for the frames already in `data.frames`: [`coarse_stage`] then
/// [`fine_stage`].
pub fn separation(model: &Model, data: &mut Data, mode: DistanceMode) -> Separation {
    coarse_stage(model, data, mode);
    fine_stage(model, data, mode, 0.0)
}

/// As [`distance`], and also the exact distance and witness points of every other pair within
/// `reach` of the minimum, left in `data` for [`pairs_within`].
pub fn distance_within(
    model: &Model,
    data: &mut Data,
    q1: &[f64; DOF],
    q2: &[f64; DOF],
    mode: DistanceMode,
    reach: f64,
) -> Separation {
    forward_kinematics(model.base(0), q1, &mut data.frames[0]);
    forward_kinematics(model.base(1), q2, &mut data.frames[1]);
    coarse_stage(model, data, mode);
    fine_stage(model, data, mode, reach)
}

/// After [`distance_within`] with `reach` and minimum distance `nearest`: in pair-index order
/// (the same in both modes), `(body1, body2, distance, p1, p2)` of every pair whose distance is
/// at most `nearest + reach`.
pub fn pairs_within<'a>(
    model: &Model,
    data: &'a Data,
    nearest: f64,
    reach: f64,
) -> impl Iterator<Item = (usize, usize, f64, Vec3, Vec3)> + 'a {
    let n = model.bodies().len();
    data.pair_distance
        .iter()
        .zip(&data.pair_points)
        .enumerate()
        .filter(move |(_, (d, _))| **d <= nearest + reach)
        .map(move |(k, (d, (p1, p2)))| (k / n, k % n, *d, *p1, *p2))
}

/// Stage 1 for the frames in `data.frames`: world-frame coarse models and, in
/// [`DistanceMode::Hierarchical`], every pair's lower bound (visited in increasing order by
/// [`fine_stage`]).
///
/// Public so benchmarks can time the paper's "coarse link search" on its own; [`fine_stage`]
/// must follow before anything reads the world-frame vertices.
pub fn coarse_stage(model: &Model, data: &mut Data, mode: DistanceMode) {
    let bodies = model.bodies();
    let n = bodies.len();
    for arm in 0..2 {
        let frames = &data.frames[arm];
        for (k, b) in bodies.iter().enumerate() {
            data.coarse[arm][k] = b
                .coarse
                .transformed(&frames.rot[b.frame], &frames.origin[b.frame]);
        }
        data.fresh[arm].fill(false);
    }
    // Nested loops rather than k / n, k % n: no integer division per pair. Both modes keep
    // the axis-to-axis direction as GJK's start, so both run the same query on every pair.
    for i in 0..n {
        for j in 0..n {
            let k = i * n + j;
            let cb = coarse_bound(&data.coarse[0][i], &data.coarse[1][j]);
            data.toward[k] = cb.c2 - cb.c1;
            if mode == DistanceMode::Hierarchical {
                data.order[k] = (cb.bound - PRUNE_MARGIN, k as u32);
            }
        }
    }
}

/// Moves the least entry of `order` (by bound, then pair index: a total order) to the front
/// and returns it.
///
/// [`fine_stage`] visits pairs in this order but usually stops after two or three, so
/// selecting them one at a time costs less than sorting all of them, and yields exactly the
/// sequence a sort would.
#[inline]
fn select_least(order: &mut [(f64, u32)]) -> (f64, u32) {
    let mut m = 0;
    for i in 1..order.len() {
        let (a, b) = (order[i], order[m]);
        if a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).is_lt() {
            m = i;
        }
    }
    order.swap(0, m);
    order[0]
}

/// Stage 2 after [`coarse_stage`] with the same `mode`: GJK on the pairs (in bound order while
/// a bound is below the best exact distance plus `reach`, or on all of them), then the contact
/// direction. Every pair's exact distance is left in `data` (see [`pairs_within`]); a pair
/// within `reach` of the minimum is always among them, since its bound is below the best
/// distance plus `reach` at every point of the search.
pub fn fine_stage(model: &Model, data: &mut Data, mode: DistanceMode, reach: f64) -> Separation {
    let n = model.bodies().len();
    data.pair_distance.fill(f64::INFINITY);
    let mut best = Candidate::none();
    match mode {
        DistanceMode::AllPairs => {
            for k in 0..n * n {
                best.consider(model, data, k, n);
            }
        }
        DistanceMode::Hierarchical => {
            for idx in 0..n * n {
                let (bound, k) = select_least(&mut data.order[idx..]);
                if bound >= best.distance + reach {
                    break;
                }
                // In contact (best distance 0) a pair can only win the tie-break, which needs
                // a lower index: skipping the others is exact and saves GJK calls.
                if best.distance == 0.0 && k as usize > best.pair {
                    continue;
                }
                best.consider(model, data, k as usize, n);
            }
        }
    }
    best.finish(model, data, n)
}

struct Candidate {
    distance: f64,
    pair: usize,
    p1: Vec3,
    p2: Vec3,
    collision: bool,
    calls: u32,
    iterations: u32,
    /// The best pair's GJK end state, so that in contact EPA continues from it rather than
    /// repeating the query.
    state: Option<gjk::GjkState>,
}

impl Candidate {
    fn none() -> Self {
        Self {
            distance: f64::INFINITY,
            pair: usize::MAX,
            p1: Vec3::zeros(),
            p2: Vec3::zeros(),
            collision: false,
            calls: 0,
            iterations: 0,
            state: None,
        }
    }

    fn consider(&mut self, model: &Model, data: &mut Data, pair: usize, n: usize) {
        let (i, j) = (pair / n, pair % n);
        data.ensure_vertices(model, 0, i);
        data.ensure_vertices(model, 1, j);
        let (r, state) = gjk::distance_towards(
            &data.vertices[0][i][..],
            &data.vertices[1][j][..],
            model.gjk_config(),
            &data.toward[pair],
        );
        self.calls += 1;
        self.iterations = self.iterations.max(r.iterations);
        let d = if r.intersecting { 0.0 } else { r.distance };
        data.pair_distance[pair] = d;
        data.pair_points[pair] = (r.p1, r.p2);
        if d < self.distance || (d == self.distance && pair < self.pair) {
            *self = Self {
                distance: d,
                pair,
                p1: r.p1,
                p2: r.p2,
                collision: r.intersecting,
                state: Some(state),
                ..*self
            };
        }
    }

    fn finish(self, model: &Model, data: &Data, n: usize) -> Separation {
        let (i, j) = (self.pair / n, self.pair % n);
        let (mut p1, mut p2, mut depth) = (self.p1, self.p2, 0.0);
        let normal = if !self.collision && self.distance > 0.0 {
            (self.p2 - self.p1) / self.distance
        } else {
            let fallback = contact_direction(model, data, i, j);
            let (a, b) = (&data.vertices[0][i][..], &data.vertices[1][j][..]);
            let pen = match &self.state {
                Some(state) => gjk::penetration_from(a, b, model.gjk_config(), state),
                None => gjk::penetration(a, b, model.gjk_config()),
            };
            match pen {
                Some(pen) if pen.depth > 0.0 && pen.normal.iter().all(|c| c.is_finite()) => {
                    (p1, p2, depth) = (pen.p1, pen.p2, pen.depth);
                    pen.normal
                }
                // A flat contact's normal has no preferred sign: orient it towards arm 2.
                Some(pen)
                    if pen.normal.iter().all(|c| c.is_finite()) && pen.normal.norm() > 0.5 =>
                {
                    if pen.normal.dot(&fallback) < 0.0 {
                        -pen.normal
                    } else {
                        pen.normal
                    }
                }
                _ => fallback,
            }
        };
        let bodies = model.bodies();
        Separation {
            distance: self.distance,
            p1,
            p2,
            depth,
            normal,
            body1: i,
            body2: j,
            link1: bodies[i].link,
            link2: bodies[j].link,
            collision: self.collision,
            gjk_calls: self.calls,
            gjk_iterations: self.iterations,
        }
    }
}

/// A direction from arm 1's body `i` towards arm 2's body `j` when they are in contact, where
/// the closest points no longer define one. Never zero.
fn contact_direction(model: &Model, data: &Data, i: usize, j: usize) -> Vec3 {
    let cb = coarse_bound(&data.coarse[0][i], &data.coarse[1][j]);
    let axes = cb.c2 - cb.c1;
    if axes.norm() > 1e-9 {
        return axes.normalize();
    }
    let centroid = |vs: &[Vec3]| vs.iter().fold(Vec3::zeros(), |a, v| a + v) / vs.len() as f64;
    let c = centroid(&data.vertices[1][j]) - centroid(&data.vertices[0][i]);
    if c.norm() > 1e-9 {
        return c.normalize();
    }
    let bases = model.base(1).origin() - model.base(0).origin();
    if bases.norm() > 1e-9 {
        bases.normalize()
    } else {
        Vec3::y()
    }
}
