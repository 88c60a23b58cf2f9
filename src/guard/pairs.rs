//! The k closest body pairs with their distance Jacobians: what an optimisation-based
//! controller (a QP per sample) needs to impose distance constraints itself, such as the
//! velocity damper `J_d,k q̇ ≥ −ξ (d_k − d_s)/(d_i − d_s)`, instead of taking the guard's torques.
//!
//! # What is reported
//!
//! After a step or distance query on a workspace, [`closest_pairs`] ranks the checked body
//! pairs ([`Model::pairs`]) whose distance is at most the minimum distance plus a reach (`d0`
//! by default, so the coarse stage still prunes everything farther) and keeps the first `k`:
//!
//! * ranked by distance; pairs in contact (distance 0) by penetration depth, deepest first;
//!   remaining ties by pair index. The hierarchical search returns exactly the pairs the
//!   all-pairs search does (`tests/pairs.rs` checks it).
//! * each with its distance `d`, unit normal `n` from side 1 towards side 2 (arm 1 → arm 2; an
//!   obstacle takes the side of the arm it does not face), witness points `p1` (side 1), `p2`
//!   (side 2), owners, body indices and links (names via [`Model::body_name`]), and
//! * its distance Jacobian, the `1 × (n1 + n2)` row
//!   `J_d = [ −nᵀ J1(p1) , nᵀ J2(p2) ]` (`J1`, `J2` the linear-velocity Jacobians of the
//!   witness points as points fixed on their links; the columns of an obstacle side are 0), so
//!   that `ḋ = J_d [q̇1; q̇2]`.
//!
//! # The derivative, separated and in contact
//!
//! Every pair reports a *signed distance* `σ`: the distance `d` when separated, `−depth` (minus
//! EPA's penetration depth) in contact, where `d` is reported as 0. `J_d` is the gradient of
//! `σ` with respect to the joint values, in both cases: apart, `d = |p2 − p1|` and, with the
//! closest features fixed, `ḋ = n · (ṗ2 − ṗ1)`; in contact, the depth is the distance from the
//! origin to the nearest face of the bodies' Minkowski difference along `n`, and the same
//! expression with EPA's normal and deepest points is the rate of `−depth` (the face's points
//! move with the bodies, and `ṅ ⊥ n`). So in contact `J_d q̇ < 0` means the overlap deepens.
//! It is the derivative wherever the closest features (the nearest face in contact) do not
//! change: a one-sided derivative at the rare configurations where they switch. On curved
//! primitives it holds to GJK's tolerance (the witness points are where GJK stopped).
//!
//! # Cost
//!
//! Nothing here runs unless asked: the step's work, outputs and `gjk_calls` are the same whether
//! or not the pairs are read afterwards, and reading them changes no state the next step
//! uses (impedance memory, warm starts). The pass reuses every exact distance the step's
//! search already has and runs cold GJK queries on the few other pairs it visits (counted in
//! [`ClosestPairs::gjk_calls`]); in contact it runs EPA on each touching pair it ranks.
//! [`Data::new`](super::Data::new) reserves room for [`DEFAULT_PAIRS`]; a larger `k` grows it
//! once (call [`Data::reserve_pairs`](super::Data::reserve_pairs) before a real-time loop),
//! after which no call allocates.

use super::data::Data;
use super::distance::{cold_query, contact, side, Entry, PRUNE_MARGIN};
use super::model::{DistanceMode, Kinematics, Model, Owner};
use super::Error;
use crate::geometry::primitives::coarse_bound;
use crate::robot::chain::JointKind;
use crate::robot::puma560::DOF;
use crate::Vec3;

/// How many pairs a workspace reserves room for, and the CLI's and the C ABI's example's `k`.
pub const DEFAULT_PAIRS: usize = 4;

/// Doubles per pair in [`ClosestPairs::write_flat`]'s layout before the Jacobian row:
/// `d, σ, n[3], p1[3], p2[3]`.
pub const FLAT_HEAD: usize = 11;

/// One of the closest body pairs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClosePair {
    /// Index of the pair in [`Model::pairs`].
    pub pair: usize,
    /// Distance between the bodies (m); 0 in contact.
    pub distance: f64,
    /// The distance apart, `−depth` in contact: the quantity whose gradient the Jacobian row
    /// is (see the module documentation).
    pub signed_distance: f64,
    /// Penetration depth in contact (m, EPA); 0 when separated or touching.
    pub depth: f64,
    /// Whether the bodies touch or overlap.
    pub collision: bool,
    /// Unit vector from side 1 towards side 2: `(p2 − p1)/d` when separated; in contact the
    /// direction of least penetration (see [`super::Separation::collision`]).
    pub normal: Vec3,
    /// Witness point on side 1 (world frame, m): the closest point, or in contact the deepest.
    pub p1: Vec3,
    /// Witness point on side 2.
    pub p2: Vec3,
    /// Who side 1 is: arm 1, or an obstacle facing arm 2.
    pub owner1: Owner,
    /// Who side 2 is: arm 2, or an obstacle facing arm 1.
    pub owner2: Owner,
    /// Index of side 1's body among its owner's bodies.
    pub body1: usize,
    /// Index of side 2's body among its owner's bodies.
    pub body2: usize,
    /// Link number of side 1's body (0 for an obstacle), as [`super::Output::link1`].
    pub link1: u8,
    /// Link number of side 2's body.
    pub link2: u8,
}

impl ClosePair {
    /// Whether `self` ranks before `other`: nearer, deeper in contact, then lower pair index.
    fn ranks_before(&self, other: &ClosePair) -> bool {
        self.distance
            .total_cmp(&other.distance)
            .then(other.depth.total_cmp(&self.depth))
            .then(self.pair.cmp(&other.pair))
            .is_lt()
    }
}

/// The ranked pairs and their Jacobian rows, kept in [`Data`] (read them with
/// [`closest_pairs`]).
#[derive(Debug, Clone, Default)]
pub struct ClosestPairs {
    /// The ranked pairs; as many as asked for, fewer when fewer are within reach.
    pairs: Vec<ClosePair>,
    /// Row `i` (of `width` doubles) is pair `i`'s Jacobian; room for `capacity` rows.
    jd: Vec<f64>,
    /// Arm 1's joint count `n1`: row entries `..n1` are arm 1's columns.
    n1: usize,
    /// `n1 + n2`.
    width: usize,
    /// GJK calls the last ranking made beyond the search's.
    gjk_calls: u32,
}

impl ClosestPairs {
    /// Room for `capacity` pairs of a model with `n1 + n2 = width` joints.
    pub(crate) fn new(n1: usize, width: usize, capacity: usize) -> Self {
        Self {
            pairs: Vec::with_capacity(capacity),
            jd: vec![0.0; capacity * width],
            n1,
            width,
            gjk_calls: 0,
        }
    }

    /// Makes room for `k` pairs (allocates only when `k` exceeds the room there is).
    pub(crate) fn reserve(&mut self, k: usize) {
        if k > self.pairs.capacity() {
            self.pairs.reserve_exact(k - self.pairs.len());
        }
        if k * self.width > self.jd.len() {
            self.jd.resize(k * self.width, 0.0);
        }
    }

    /// The ranked pairs, closest first.
    pub fn pairs(&self) -> &[ClosePair] {
        &self.pairs
    }

    /// Number of pairs ranked.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no pair was ranked (`k` = 0).
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Pair `i`'s distance Jacobian `[ −nᵀ J1(p1) , nᵀ J2(p2) ]`: `n1 + n2` values, arm 1's
    /// joints first. Empty for `i` beyond [`ClosestPairs::len`].
    pub fn jacobian(&self, i: usize) -> &[f64] {
        if i >= self.pairs.len() {
            return &[];
        }
        &self.jd[i * self.width..(i + 1) * self.width]
    }

    /// Every ranked pair's Jacobian row, row after row (`len() × (n1 + n2)` values).
    pub fn jacobians(&self) -> &[f64] {
        &self.jd[..self.pairs.len() * self.width]
    }

    /// Arm 1's joint count: the split of each Jacobian row.
    pub fn n1(&self) -> usize {
        self.n1
    }

    /// The width of a Jacobian row, `n1 + n2`.
    pub fn width(&self) -> usize {
        self.width
    }

    /// GJK calls the ranking made on pairs the search had not already measured (the step's
    /// own are in [`super::Output::gjk_calls`], which reading the pairs does not change).
    pub fn gjk_calls(&self) -> u32 {
        self.gjk_calls
    }

    /// The doubles [`ClosestPairs::write_flat`] writes for `k` slots: `k × (FLAT_HEAD + n1 + n2)`.
    pub fn flat_len(&self, k: usize) -> usize {
        k * (FLAT_HEAD + self.width)
    }

    /// Writes `k` slots of `FLAT_HEAD + n1 + n2` doubles each into `out` (at least
    /// [`ClosestPairs::flat_len`] long; the rest is left alone), for outputs of fixed size such
    /// as an FMU's: slot `i` holds `d, σ, n[3], p1[3], p2[3]` then the Jacobian row of ranked
    /// pair `i`. Slots beyond [`ClosestPairs::len`] hold `d = σ = f64::MAX` and zeros, so a
    /// velocity-damper constraint built from one is `0 ≥ −(huge)`: inactive. Returns how many
    /// slots hold a pair.
    pub fn write_flat(&self, k: usize, out: &mut [f64]) -> Result<usize, Error> {
        let stride = FLAT_HEAD + self.width;
        if out.len() < k * stride {
            return Err(Error::WrongLength {
                arg: "out",
                expected: k * stride,
                got: out.len(),
            });
        }
        for (i, slot) in out.chunks_exact_mut(stride).take(k).enumerate() {
            self.write_slot(i, slot);
        }
        Ok(k.min(self.pairs.len()))
    }

    /// Writes slot `i` of [`ClosestPairs::write_flat`]'s layout into `slot` (`FLAT_HEAD + n1 +
    /// n2` doubles; a shorter one gets what fits, a longer one zeros after): ranked pair `i`,
    /// or an empty slot (`d = σ = f64::MAX`, zeros) beyond [`ClosestPairs::len`].
    pub fn write_slot(&self, i: usize, slot: &mut [f64]) {
        let mut head = [0.0; FLAT_HEAD];
        let row = match self.pairs.get(i) {
            Some(p) => {
                head[0] = p.distance;
                head[1] = p.signed_distance;
                head[2..5].copy_from_slice(p.normal.as_slice());
                head[5..8].copy_from_slice(p.p1.as_slice());
                head[8..11].copy_from_slice(p.p2.as_slice());
                self.jacobian(i)
            }
            None => {
                head[0] = f64::MAX;
                head[1] = f64::MAX;
                &[]
            }
        };
        slot.fill(0.0);
        for (d, s) in slot.iter_mut().zip(head.iter().chain(row)) {
            *d = *s;
        }
    }

    /// Inserts `p` in rank order, keeping at most `k`.
    fn offer(&mut self, k: usize, p: ClosePair) {
        let at = self
            .pairs
            .iter()
            .position(|q| p.ranks_before(q))
            .unwrap_or(self.pairs.len());
        if at >= k {
            return;
        }
        if self.pairs.len() >= k {
            self.pairs.pop();
        }
        // Within the reserved capacity (at most k - 1 elements here): no allocation.
        self.pairs.insert(at, p);
    }

    /// The distance a pair must not exceed to enter, given the reach's `limit`: the last
    /// ranked pair's once `k` are ranked (a tie may still enter on depth or index, and every
    /// pair that can has a bound below it, since bounds are lowered by the prune margin).
    fn cut(&self, k: usize, limit: f64) -> f64 {
        match self.pairs.get(k.wrapping_sub(1)) {
            Some(last) if self.pairs.len() >= k => last.distance.min(limit),
            _ => limit,
        }
    }
}

/// The `k` closest pairs within `d0` (the model's [`super::GuardConfig::d0`]) of the minimum
/// distance, with their Jacobians, for the configuration of the last step or distance query
/// on `data` ([`super::step`], [`super::step_into`], [`super::distance_only`], …): see the
/// module documentation. [`closest_pairs_within`] takes another reach.
///
/// [`Error::InvalidConfig`] when no query has run on `data` yet.
pub fn closest_pairs<'a>(
    model: &Model,
    data: &'a mut Data,
    k: usize,
) -> Result<&'a ClosestPairs, Error> {
    closest_pairs_within(model, data, k, model.config().d0)
}

/// [`closest_pairs`] among the pairs within `reach` (m, ≥ 0; `INFINITY` for every pair) of the
/// minimum distance.
pub fn closest_pairs_within<'a>(
    model: &Model,
    data: &'a mut Data,
    k: usize,
    reach: f64,
) -> Result<&'a ClosestPairs, Error> {
    if reach.is_nan() || reach < 0.0 {
        return Err(Error::InvalidConfig("the pairs' reach must be ≥ 0"));
    }
    let Some((mode, best)) = data.searched else {
        return Err(Error::InvalidConfig(
            "the closest pairs are those of the last step or distance query: run one first",
        ));
    };
    // More than every pair is every pair (and bounds what a caller's `k` can allocate).
    let k = k.min(model.pair_count());
    data.pairs.reserve(k);
    data.pairs.pairs.clear();
    data.pairs.gjk_calls = 0;
    if k == 0 {
        return Ok(&data.pairs);
    }
    let limit = best + reach;
    match mode {
        DistanceMode::AllPairs => {
            // The search measured every pair.
            for pair in 0..model.pair_count() {
                if data.pair_distance[pair] <= limit {
                    rank(model, data, k, pair);
                }
            }
        }
        DistanceMode::Hierarchical => search(model, data, k, limit),
    }
    for i in 0..data.pairs.pairs.len() {
        jacobian_row(model, data, i);
    }
    Ok(&data.pairs)
}

/// The search's k-nearest twin: pairs taken in order of their lazily refined lower bounds
/// (bounding spheres, then elliptic cylinders) while a bound is below the cut, so that every
/// pair that can enter the ranking is measured and the rest are not.
fn search(model: &Model, data: &mut Data, k: usize, limit: f64) {
    let mut len = 0;
    for (pair, p) in model.pairs().iter().enumerate() {
        let (a, b) = (side(p.side1), side(p.side2));
        let ((ca, ra), (cb, rb)) = (data.spheres[a.0][a.1], data.spheres[b.0][b.1]);
        let key = (cb - ca).norm() - ra - rb - PRUNE_MARGIN;
        // A NaN bound never prunes, as in the search.
        if key < limit || key.is_nan() {
            data.heap[len] = Entry::new(key, pair as u32);
            len += 1;
        }
    }
    Entry::heapify(&mut data.heap[..len]);
    while len > 0 {
        let top = data.heap[0];
        if top.key() >= data.pairs.cut(k, limit) {
            break;
        }
        let pair = top.pair() as usize;
        if !top.refined() {
            let p = model.pairs()[pair];
            let (a, b) = (side(p.side1), side(p.side2));
            let cb = coarse_bound(&data.coarse[a.0][a.1], &data.coarse[b.0][b.1]);
            data.toward[pair] = cb.c2 - cb.c1;
            data.heap[0] = top.refine(cb.bound - PRUNE_MARGIN);
            Entry::sift_down(&mut data.heap[..len], 0);
            continue;
        }
        len -= 1;
        data.heap.swap(0, len);
        Entry::sift_down(&mut data.heap[..len], 0);
        if data.pair_distance[pair].is_infinite() {
            // Not measured by the step's search: measure it as that search would have.
            let p = model.pairs()[pair];
            let (a, b) = (side(p.side1), side(p.side2));
            data.ensure_vertices(model, a.0, a.1);
            data.ensure_vertices(model, b.0, b.1);
            let (r, _) = cold_query(model, data, pair);
            data.pairs.gjk_calls += 1;
            let d = if r.intersecting { 0.0 } else { r.distance };
            if d > limit {
                continue;
            }
            data.pair_distance[pair] = d;
            data.pair_points[pair] = (r.p1, r.p2);
        } else if data.pair_distance[pair] > limit {
            continue;
        }
        rank(model, data, k, pair);
    }
}

/// Offers measured pair `pair` (its distance and points in `data`) to the ranking, resolving a
/// contact first.
fn rank(model: &Model, data: &mut Data, k: usize, pair: usize) {
    let d = data.pair_distance[pair];
    let (mut p1, mut p2) = data.pair_points[pair];
    let p = model.pairs()[pair];
    let (a, b) = (side(p.side1), side(p.side2));
    let (normal, depth, collision) = if d > 0.0 {
        ((p2 - p1) / d, 0.0, false)
    } else {
        // EPA from the cold query's end state, as the search's own contact, so that a pair that
        // is also the search's closest reports the same points and normal.
        let (r, state) = cold_query(model, data, pair);
        data.pairs.gjk_calls += 1;
        let c = contact(model, data, pair, Some(&state), (r.p1, r.p2));
        (p1, p2) = (c.p1, c.p2);
        (c.normal, c.depth, true)
    };
    let cp = ClosePair {
        pair,
        distance: d,
        signed_distance: if collision { -depth } else { d },
        depth,
        collision,
        normal,
        p1,
        p2,
        owner1: p.side1.0,
        owner2: p.side2.0,
        body1: a.1,
        body2: b.1,
        link1: model.body(p.side1.0, a.1).link,
        link2: model.body(p.side2.0, b.1).link,
    };
    data.pairs.offer(k, cp);
}

/// Fills ranked pair `i`'s Jacobian row from the frames of the last query.
fn jacobian_row(model: &Model, data: &mut Data, i: usize) {
    let Data {
        pairs,
        frames,
        chain_frames,
        ..
    } = data;
    let (n1, width) = (pairs.n1, pairs.width);
    let cp = pairs.pairs[i];
    let row = &mut pairs.jd[i * width..(i + 1) * width];
    row.fill(0.0);
    let p = model.pairs()[cp.pair];
    for ((owner, body), point, dir) in [(p.side1, &cp.p1, -cp.normal), (p.side2, &cp.p2, cp.normal)]
    {
        let (arm, cols) = match owner {
            Owner::Arm1 => (0, &mut row[..n1]),
            Owner::Arm2 => (1, &mut row[n1..]),
            // Obstacles do not move.
            Owner::Obstacle => continue,
        };
        let frame = model.body(owner, body as usize).frame;
        match &model.arm(arm).kinematics {
            Kinematics::Puma560 => {
                let f = &frames[arm];
                for (col, c) in cols.iter_mut().enumerate().take(frame.min(DOF)) {
                    *c += dir.dot(&f.z(col).cross(&(point - f.origin[col])));
                }
            }
            Kinematics::Chain { chain, .. } => {
                let f = &chain_frames[arm];
                let mut link = Some(frame);
                while let Some(l) = link.and_then(|i| chain.links.get(i).map(|l| (i, l))) {
                    let (li, l) = l;
                    if let (Some(m), Some(z), Some(pose)) =
                        (&l.motion, f.axis.get(li), f.pose.get(li))
                    {
                        let v = match m.kind {
                            JointKind::Revolute => z.cross(&(point - pose.trans)),
                            JointKind::Prismatic => *z,
                        };
                        if let Some(c) = cols.get_mut(m.input) {
                            *c += dir.dot(&v) * m.multiplier;
                        }
                    }
                    link = l.parent;
                }
            }
        }
    }
}

/// For outputs of a size fixed in advance (an FMU's `pair[i].*` variables): ranks the `k`
/// closest pairs of the last step or distance query on `data` as [`closest_pairs`] does and
/// writes `k` slots into `out` in [`ClosestPairs::write_flat`]'s layout (slot `i` at
/// `i × (FLAT_HEAD + n1 + n2)`: `d, σ, n[3], p1[3], p2[3]`, then the Jacobian row; unused slots
/// inactive). Returns how many slots hold a pair. Allocates nothing once `data` has room for
/// `k` ([`Data::reserve_pairs`](super::Data::reserve_pairs)); `out` is checked first, so on
/// an error nothing is written.
pub fn write_closest_pairs_flat(
    model: &Model,
    data: &mut Data,
    k: usize,
    out: &mut [f64],
) -> Result<usize, Error> {
    let need = k * (FLAT_HEAD + model.dof(0) + model.dof(1));
    if out.len() < need {
        return Err(Error::WrongLength {
            arg: "out",
            expected: need,
            got: out.len(),
        });
    }
    closest_pairs(model, data, k)?.write_flat(k, out)
}
