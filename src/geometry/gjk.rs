//! GJK distance between convex polytopes, with witness points.
//!
//! The outer loop is the one of Gilbert, Johnson & Keerthi (1988): work on the Minkowski
//! difference `K = conv{x − y : x ∈ A, y ∈ B}` through its support map
//! `s_K(η) = s_A(η) − s_B(−η)`, keep a simplex `W ⊂ K` and its point `ν` closest to the
//! origin, stop when the duality gap `g(ν) = |ν|² + h_K(−ν) = |ν|² − ν·s_K(−ν)` is small,
//! otherwise replace `W` by the smallest subset of `W ∪ {s_K(−ν)}` whose hull contains the
//! new closest point.
//!
//! # Sub-algorithm: signed volumes, not Johnson's
//!
//! The closest point of a 1-, 2- or 3-simplex is found (in `simplex.rs`) with the
//! signed-volumes method of Montanari, Petrinic & Barbieri (2017, ACM TOG 36(3)). Johnson's sub-algorithm decides the
//! supporting face from cofactor signs of the Gram system of edge vectors; those cofactors
//! are products of differences of dot products and lose their significant digits when the
//! simplex is flat, which the Minkowski difference of two boxes produces all the time
//! (parallel faces give coplanar support points). Montanari et al. report Johnson's
//! procedure then picking a wrong subset, so that GJK cycles or stalls, where signed volumes
//! does not. Signed volumes (a) projects the origin onto the affine hull first, (b) takes
//! barycentric coordinates as ratios of signed volumes/areas in the best-conditioned
//! coordinate projection, and (c) on a sign mismatch recurses into exactly the faces the
//! origin lies beyond and keeps the closest, so a degenerate simplex only ever falls back
//! to its (well-conditioned) faces. Johnson's variant was not implemented here for a
//! side-by-side measurement; with signed volumes every reference pair is within 2e-16 m and
//! no query stalls (`tests/gjk.rs` prints per-class error and iteration statistics).
//!
//! Barycentric weights are carried with every simplex vertex, so the witness points are
//! `p1 = Σ λᵢ aᵢ`, `p2 = Σ λᵢ bᵢ` over the original polytope vertices and lie in the hulls by
//! construction (weights are non-negative and sum to one).
//!
//! # Real-time properties
//!
//! No heap allocation, at most [`GjkConfig::max_iterations`] support evaluations (plus the
//! fixed-size sub-algorithm work per iteration), deterministic tie-breaking. NaN input never
//! panics or loops: the iteration stops with [`GjkStatus::Degenerate`].
//!
//! # Scale
//!
//! [`distance`] and its variants take [`GjkConfig`]'s tolerances as absolute lengths, right
//! for the guard's metre-scale bodies. For vertex lists of any magnitude (the C ABI accepts
//! coordinates up to ±1e100), [`polytope_distance`] scales the input by a power of two first
//! and takes the absolute tolerance relative to the largest coordinate, and
//! [`certified_polytope_distance`] also checks the answer against an independent bracket.
//!
//! # Layout
//!
//! Support maps live in [`super::support_map`], the sub-simplex solver in `simplex.rs`, the
//! penetration depth (EPA) in [`super::epa`], the horizon step EPA shares with the hull in
//! `horizon.rs`; this module re-exports what callers of the distance query use, so
//! `geometry::gjk::{SupportMap, penetration, …}` keep working.

pub use super::epa::{penetration, penetration_from, Penetration};
pub use super::support_map::SupportMap;

use super::simplex::{closest_of, Reduced};
use crate::Vec3;

/// Tolerances and iteration cap of the GJK distance query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GjkConfig {
    /// Relative tolerance on the duality gap: stop when `g(ν) ≤ rel_tol·|ν|²`, which bounds
    /// the relative distance error by `rel_tol`.
    pub rel_tol: f64,
    /// Absolute tolerance in metres. Stop when `g(ν) ≤ abs_tol·|ν|` (distance error at most
    /// `abs_tol`), and report the hulls as intersecting when `|ν| ≤ abs_tol`.
    pub abs_tol: f64,
    /// Maximum number of support-map evaluations after the initial simplex.
    pub max_iterations: u32,
}

impl Default for GjkConfig {
    /// `rel_tol = 1e-12`, `abs_tol = 1e-10` m, `max_iterations = 128`.
    ///
    /// The tolerances sit just above the floating-point noise of the duality gap for
    /// metre-scale coordinates, so the result is accurate to ~1e-10 m, an order of magnitude
    /// inside the 1e-9 m the crate's tests demand. Polytope pairs of up to 256 vertices
    /// converge in well under 30 iterations; 128 only bounds pathological input.
    fn default() -> Self {
        Self {
            rel_tol: 1e-12,
            abs_tol: 1e-10,
            max_iterations: 128,
        }
    }
}

/// How a GJK query ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GjkStatus {
    /// The duality gap met the tolerances, or the hulls were found to intersect.
    Converged,
    /// The iteration cap was hit; the result is the best simplex found.
    MaxIterations,
    /// Numerical stall (no decrease of `|ν|`, a repeated support point, or non-finite
    /// values); the result is the best simplex found.
    Degenerate,
}

/// Result of a GJK distance query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Euclidean distance between the hulls; `0` when they touch or overlap.
    pub distance: f64,
    /// Witness point in `conv(a)`.
    pub p1: Vec3,
    /// Witness point in `conv(b)`; `|p1 − p2| = distance` up to rounding, and at most
    /// `abs_tol` when `intersecting`.
    pub p2: Vec3,
    /// The hulls touch or overlap (closest distance at most [`GjkConfig::abs_tol`]).
    pub intersecting: bool,
    /// Support-map evaluations performed after the initial simplex.
    pub iterations: u32,
    /// How the iteration ended.
    pub status: GjkStatus,
}

/// Warm-start state for [`distance_warm`]: the final simplex of the previous query as
/// vertex index pairs plus its barycentric weights and search direction.
///
/// Plain data, `Copy`; `Default` is a cold start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WarmStart {
    /// Number of valid entries in `a`, `b`, `lambda` (0 = cold start, at most 4).
    pub len: usize,
    /// Vertex indices in the first polytope.
    pub a: [usize; 4],
    /// Vertex indices in the second polytope.
    pub b: [usize; 4],
    /// Barycentric weights of the previous witness points: `p1 = Σ λᵢ a[ia[i]]`.
    pub lambda: [f64; 4],
    /// Last closest point `ν = p1 − p2` of the Minkowski difference, used as the starting
    /// direction when the support maps cannot return vertices by index.
    pub dir: [f64; 3],
}

/// Distance between `conv(a)` and `conv(b)` (cold start).
pub fn distance<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
) -> Proximity {
    let mut warm = WarmStart::default();
    distance_warm(a, b, cfg, &mut warm)
}

/// Distance between `conv(a)` and `conv(b)`, starting from `warm`'s simplex and updating it.
///
/// Across control samples the closest features rarely change, so the previous simplex
/// usually already satisfies the optimality test and the query costs one support
/// evaluation. Stale or out-of-range indices are dropped (cold start), so any `WarmStart`
/// value is safe.
pub fn distance_warm<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    warm: &mut WarmStart,
) -> Proximity {
    let mut simplex = Simplex::empty();
    for i in 0..warm.len.min(4) {
        if let (Some(pa), Some(pb)) = (a.vertex(warm.a[i]), b.vertex(warm.b[i])) {
            simplex.push_unique(Vertex::new(pa, pb, warm.a[i], warm.b[i]));
        }
    }
    if simplex.len == 0 {
        let d = Vec3::new(warm.dir[0], warm.dir[1], warm.dir[2]);
        // Any direction works for a cold start; x is as good as any and deterministic.
        let dir = if d.norm_squared() > 0.0 && d.iter().all(|c| c.is_finite()) {
            -d
        } else {
            Vec3::x()
        };
        simplex.push_unique(support_k(a, b, &dir));
    }
    let (prox, simplex, _) = gjk::<false, _, _>(a, b, cfg, simplex);
    *warm = simplex.warm_state();
    prox
}

/// Distance between `conv(a)` and `conv(b)` for vertex lists of any magnitude, with
/// [`GjkConfig::default`]'s tolerances taken relative to the largest coordinate.
///
/// The vertices are first scaled by a power of two (exact) so that the largest `|coordinate|`
/// `M` becomes `M' ∈ [0.5, 1)`, the query runs with `abs_tol = 1e-10·M'`, and the result is
/// scaled back (exact). So squared lengths neither overflow nor underflow, the result is
/// equivariant under scaling by powers of two (bit for bit), and the absolute tolerance is
/// `1e-10·M` in the caller's units. Allocates two scaled copies. See
/// [`certified_polytope_distance`] for a bound on the error.
pub fn polytope_distance(a: &[Vec3], b: &[Vec3]) -> Proximity {
    scaled_query(a, b).0
}

/// [`polytope_distance`] with what its check needs, in the caller's units: the final `ν`,
/// accurate to the rounding of the simplex points near it (unlike `p1 − p2`, whose rounding
/// scales with the largest coordinate), and the final simplex's Minkowski points when it is a
/// segment.
fn scaled_query(a: &[Vec3], b: &[Vec3]) -> (Proximity, Vec3, Option<[Vec3; 2]>) {
    let m = magnitude(a, b);
    if !(m.is_finite() && m > 0.0) {
        // All-zero input needs no scaling; non-finite input stops as `Degenerate`.
        let p = distance(a, b, &GjkConfig::default());
        return (p, p.p1 - p.p2, None);
    }
    let k = binary_exponent(m) + 1;
    let (ka, kb): (Vec<Vec3>, Vec<Vec3>) = (
        a.iter().map(|v| v.map(|c| ldexp(c, -k))).collect(),
        b.iter().map(|v| v.map(|c| ldexp(c, -k))).collect(),
    );
    let cfg = GjkConfig {
        abs_tol: GjkConfig::default().abs_tol * ldexp(m, -k),
        ..GjkConfig::default()
    };
    // The cold start of `distance`: the support point along x.
    let mut start = Simplex::empty();
    start.push_unique(support_k(ka.as_slice(), kb.as_slice(), &Vec3::x()));
    let (p, simplex, nu) = gjk::<true, _, _>(ka.as_slice(), kb.as_slice(), &cfg, start);
    let up = |v: Vec3| v.map(|c| ldexp(c, k));
    (
        Proximity {
            distance: ldexp(p.distance, k),
            p1: up(p.p1),
            p2: up(p.p2),
            ..p
        },
        up(nu),
        (simplex.len == 2).then(|| [up(simplex.v[0].w), up(simplex.v[1].w)]),
    )
}

/// The largest `|coordinate|` of both vertex lists (NaN-ignoring `max`, so NaN input gives
/// the largest finite one and is caught by the query itself).
fn magnitude(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .chain(b)
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()))
}

/// Relative error allowed on top of [`CERTIFY_ABS`]: twice [`GjkConfig::default`]'s
/// `rel_tol`, the factor two covering the rounding of the bounds themselves.
pub const CERTIFY_REL: f64 = 2e-12;
/// Absolute error allowed, in units of the largest `|coordinate|`: twice the `1e-10·M` that
/// [`polytope_distance`] iterates to, for the same reason.
pub const CERTIFY_ABS: f64 = 2e-10;

/// A [`polytope_distance`] result that could not be certified: the exact distance lies in
/// `[lower, upper]`, an interval wider than the tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertified {
    /// The uncertified result.
    pub result: Proximity,
    /// A lower bound on the exact distance (from the support function along the result).
    pub lower: f64,
    /// An upper bound on the exact distance (the witness points' separation).
    pub upper: f64,
    /// The error allowed.
    pub tolerance: f64,
}

/// [`polytope_distance`], with its result checked independently of how GJK stopped: `Ok` when
/// the distance is within `CERTIFY_ABS·M + CERTIFY_REL·d` of the exact distance (`M` the
/// largest `|coordinate|`, `d` the distance), `Err` with the bounds found otherwise.
///
/// The check brackets the exact distance between `|p1 − p2|` (the witnesses are convex
/// combinations of the vertices) and `ν·s(−ν)/|ν|` for GJK's final `ν` (the offset of the plane
/// normal to `ν` that separates the hulls, from a brute-force support over all vertices), so it
/// holds whatever the iteration did, including a stop at its cap or on a numerical stall.
pub fn certified_polytope_distance(a: &[Vec3], b: &[Vec3]) -> Result<Proximity, Uncertified> {
    let (r, nu, segment) = scaled_query(a, b);
    let m = magnitude(a, b);
    // Scaled before squaring, so that it is finite for any finite witnesses.
    let gap = r.p1 - r.p2;
    let upper = gap.amax() * unit_max(&gap).norm();
    let mut lower = separation_along(a, b, &nu);
    if let Some([w0, w1]) = segment {
        // A segment through the closest point of a face (a diagonal of two crossing edges'
        // Minkowski difference) holds the exact answer, but its ν rounds sideways by ulps of
        // the segment's far end: tilted by ~ε·|w|/|ν|, a bound along it loses ~ε·|w|²/|ν|.
        // The plane through the segment and the support point across it is the face's, and
        // its normal has no such tilt.
        // Directions only: each factor scaled to a largest component of 1 so that the cross
        // products cannot overflow at any magnitude.
        let e = unit_max(&(w1 - w0));
        let across = e.cross(&unit_max(&nu));
        for dir in [across, -across] {
            let w = a.support(&dir).0 - b.support(&-dir).0;
            let n = e.cross(&unit_max(&(w - w0)));
            let n = if n.dot(&nu) < 0.0 { -n } else { n };
            lower = lower.max(separation_along(a, b, &n));
        }
    }
    let (lo, hi) = (lower.min(r.distance), upper.max(r.distance));
    let tolerance = CERTIFY_ABS * m + CERTIFY_REL * r.distance;
    // Written so that a NaN bracket is refused too; `max`/`min` above drop NaN, so non-finite
    // input and witnesses are refused explicitly.
    let finite = a.iter().chain(b).all(|v| v.iter().all(|c| c.is_finite()))
        && upper.is_finite()
        && r.distance.is_finite();
    let certified = finite && hi - lo <= tolerance;
    if a.is_empty() || b.is_empty() || !certified {
        return Err(Uncertified {
            result: r,
            lower,
            upper,
            tolerance,
        });
    }
    Ok(r)
}

/// The gap between the hulls along `n`: `min over a of n̂·a − max over b of n̂·b`, clamped at
/// 0, a lower bound on their distance for any `n ≠ 0` (brute force over the vertices).
fn separation_along(a: &[Vec3], b: &[Vec3], n: &Vec3) -> f64 {
    let n = unit_max(n);
    let len = n.norm();
    if !(len > 0.0 && len.is_finite()) {
        return 0.0;
    }
    let n = n / len;
    let (sa, _) = a.support(&-n);
    let (sb, _) = b.support(&n);
    (n.dot(&sa) - n.dot(&sb)).max(0.0)
}

/// `v` divided by its largest |component| (the zero vector, or NaN, as they are): a direction
/// whose norm cannot overflow.
fn unit_max(v: &Vec3) -> Vec3 {
    let m = v.amax();
    if m > 0.0 && m.is_finite() {
        v / m
    } else {
        *v
    }
}

/// `e` with `2^e ≤ |x| < 2^(e+1)`, for finite non-zero `x` (subnormals included).
fn binary_exponent(x: f64) -> i32 {
    let bits = x.abs().to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: the exponent of the leading mantissa bit.
        let lead = 63 - bits.leading_zeros() as i32;
        lead - 1074
    } else {
        biased - 1023
    }
}

/// `x · 2^k`, exact unless the result leaves the normal range; in steps of at most `2^±1000`
/// so the factor itself is always representable.
fn ldexp(mut x: f64, mut k: i32) -> f64 {
    while k != 0 {
        let step = k.clamp(-1000, 1000);
        x *= f64::from_bits(((step + 1023) as u64) << 52);
        k -= step;
    }
    x
}

/// A point of the Minkowski difference with the two polytope points it came from.
#[derive(Clone, Copy, Debug)]
pub(super) struct Vertex {
    pub(super) w: Vec3,
    pub(super) a: Vec3,
    pub(super) b: Vec3,
    ia: usize,
    ib: usize,
}

impl Vertex {
    #[inline]
    fn new(a: Vec3, b: Vec3, ia: usize, ib: usize) -> Self {
        Self {
            w: a - b,
            a,
            b,
            ia,
            ib,
        }
    }
}

#[inline(always)]
pub(super) fn support_k<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    dir: &Vec3,
) -> Vertex {
    let (pa, ia) = a.support(dir);
    let (pb, ib) = b.support(&-dir);
    Vertex::new(pa, pb, ia, ib)
}

/// Simplex with barycentric weights of its closest point; `len ≤ 4`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Simplex {
    pub(super) v: [Vertex; 4],
    lambda: [f64; 4],
    pub(super) len: usize,
}

impl Simplex {
    fn empty() -> Self {
        let z = Vertex::new(Vec3::zeros(), Vec3::zeros(), 0, 0);
        Self {
            v: [z; 4],
            lambda: [0.0; 4],
            len: 0,
        }
    }

    /// Append unless the same Minkowski point is already present (a repeat adds nothing and
    /// would make the simplex exactly degenerate).
    pub(super) fn push_unique(&mut self, x: Vertex) -> bool {
        if self.len >= 4 {
            return false;
        }
        for v in &self.v[..self.len] {
            if v.w == x.w {
                return false;
            }
        }
        self.v[self.len] = x;
        self.lambda[self.len] = 0.0;
        self.len += 1;
        true
    }

    /// Replace by the subset and weights chosen by the sub-algorithm.
    #[inline]
    fn reduce_to(&mut self, r: &Reduced) {
        // Keeping every vertex in place (the common case while the simplex grows) needs no
        // reordering at all.
        if r.len == self.len && r.idx[..r.len].iter().enumerate().all(|(i, &j)| i == j) {
            self.lambda[..r.len].copy_from_slice(&r.lam[..r.len]);
            return;
        }
        // Whole fixed-size copies: a slice copy of run-time length is a `memcpy` call, which
        // cost more than the copy itself.
        let old = self.v;
        for (i, &j) in r.idx.iter().enumerate().take(r.len) {
            self.v[i] = old[j];
            self.lambda[i] = r.lam[i];
        }
        self.len = r.len;
    }

    fn witnesses(&self) -> (Vec3, Vec3) {
        let mut p1 = Vec3::zeros();
        let mut p2 = Vec3::zeros();
        for i in 0..self.len {
            p1 += self.v[i].a * self.lambda[i];
            p2 += self.v[i].b * self.lambda[i];
        }
        (p1, p2)
    }

    fn warm_state(&self) -> WarmStart {
        let mut w = WarmStart {
            len: self.len,
            ..WarmStart::default()
        };
        let mut nu = Vec3::zeros();
        for i in 0..self.len {
            w.a[i] = self.v[i].ia;
            w.b[i] = self.v[i].ib;
            w.lambda[i] = self.lambda[i];
            nu += self.v[i].w * self.lambda[i];
        }
        w.dir = [nu.x, nu.y, nu.z];
        w
    }

    fn points(&self) -> [Vec3; 4] {
        [self.v[0].w, self.v[1].w, self.v[2].w, self.v[3].w]
    }
}

/// The GJK iteration proper, from a non-empty initial simplex; also returns the final `ν`.
///
/// `ANCHORED` selects how the sub-algorithm rounds `ν` (see `simplex::closest_of`): on for the
/// scale-normalised [`polytope_distance`], off for everything else.
fn gjk<const ANCHORED: bool, A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    mut simplex: Simplex,
) -> (Proximity, Simplex, Vec3) {
    let r = closest_of::<ANCHORED>(&simplex.points(), simplex.len);
    simplex.reduce_to(&r);
    let mut nu = r.v;
    let mut nu_sq = nu.norm_squared();
    let abs_sq = cfg.abs_tol * cfg.abs_tol;

    let mut status = GjkStatus::MaxIterations;
    let mut intersecting = false;
    let mut iterations = 0;
    loop {
        if !nu_sq.is_finite() {
            status = GjkStatus::Degenerate;
            break;
        }
        if nu_sq <= abs_sq {
            intersecting = true;
            status = GjkStatus::Converged;
            break;
        }
        if iterations >= cfg.max_iterations {
            break;
        }
        iterations += 1;
        let w = support_k(a, b, &-nu);
        let gap = nu_sq - nu.dot(&w.w);
        if gap <= (cfg.rel_tol * nu_sq).max(cfg.abs_tol * nu_sq.sqrt()) {
            status = GjkStatus::Converged;
            break;
        }
        // Grown in place and shrunk back on failure: copying the whole simplex per
        // iteration was a measurable share of a box–box query.
        if !simplex.push_unique(w) {
            // s_K(−ν) is already in W, so no subset can get closer: rounding floor.
            status = GjkStatus::Degenerate;
            break;
        }
        let r = closest_of::<ANCHORED>(&simplex.points(), simplex.len);
        let r_sq = r.v.norm_squared();
        // |ν| strictly decreases in exact arithmetic; if it does not, keep the best so far.
        if r_sq.is_nan() || r_sq >= nu_sq {
            simplex.len -= 1;
            status = GjkStatus::Degenerate;
            break;
        }
        simplex.reduce_to(&r);
        nu = r.v;
        nu_sq = r_sq;
    }

    let (p1, p2) = simplex.witnesses();
    let distance = if intersecting { 0.0 } else { nu_sq.sqrt() };
    (
        Proximity {
            distance,
            p1,
            p2,
            intersecting,
            iterations,
            status,
        },
        simplex,
        nu,
    )
}

/// The end of a cold-start GJK query, kept so that [`penetration_from`] can continue from it
/// instead of repeating the query. Opaque, plain data.
#[derive(Clone, Copy, Debug)]
pub struct GjkState {
    pub(super) prox: Proximity,
    pub(super) simplex: Simplex,
}

/// [`distance`] (cold start; the same result bit for bit), also returning its final state.
pub fn distance_with_state<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
) -> (Proximity, GjkState) {
    // The start `distance` takes from an empty warm state: the support point along x.
    distance_towards(a, b, cfg, &Vec3::x())
}

/// [`distance_with_state`] starting from the support point of `a − b` along `toward`, a guess
/// of the direction from `a` to `b` (e.g. between the two shapes' principal axes).
///
/// A start on the facing features usually saves GJK iterations; the result depends only on
/// the inputs and `toward`, not on any history. A zero or non-finite `toward` starts along x.
pub fn distance_towards<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    toward: &Vec3,
) -> (Proximity, GjkState) {
    let dir = if toward.norm_squared() > 0.0 && toward.iter().all(|c| c.is_finite()) {
        *toward
    } else {
        Vec3::x()
    };
    let mut start = Simplex::empty();
    start.push_unique(support_k(a, b, &dir));
    let (prox, simplex, _) = gjk::<false, _, _>(a, b, cfg, start);
    (prox, GjkState { prox, simplex })
}

impl GjkState {
    /// The warm start this query's end leaves for the next query on the same pair.
    pub fn warm_start(&self) -> WarmStart {
        self.simplex.warm_state()
    }
}

/// [`distance_towards`] continued from `warm`, the end of an earlier query on the same pair
/// (through [`GjkState::warm_start`]): its simplex's vertices by index where the support maps
/// have them, else its last `ν`. An empty `warm` (`len` 0) is exactly [`distance_towards`]
/// from `toward`, so a cleared warm state is a cold start. Any `warm` value is safe: stale
/// or out-of-range indices are dropped.
///
/// Across control samples the closest features rarely change, so the earlier simplex usually
/// passes the optimality test at once.
pub fn distance_from<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    warm: &WarmStart,
    toward: &Vec3,
) -> (Proximity, GjkState) {
    if warm.len == 0 {
        return distance_towards(a, b, cfg, toward);
    }
    let mut simplex = Simplex::empty();
    for i in 0..warm.len.min(4) {
        if let (Some(pa), Some(pb)) = (a.vertex(warm.a[i]), b.vertex(warm.b[i])) {
            simplex.push_unique(Vertex::new(pa, pb, warm.a[i], warm.b[i]));
        }
    }
    if simplex.len == 0 {
        let nu = Vec3::new(warm.dir[0], warm.dir[1], warm.dir[2]);
        if nu.norm_squared() > 0.0 && nu.iter().all(|c| c.is_finite()) {
            simplex.push_unique(support_k(a, b, &-nu));
        } else {
            return distance_towards(a, b, cfg, toward);
        }
    }
    let (prox, simplex, _) = gjk::<false, _, _>(a, b, cfg, simplex);
    (prox, GjkState { prox, simplex })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_exponent_brackets_every_magnitude() {
        for x in [
            1.0,
            1.5,
            2.0,
            0.75,
            1e-300,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            3e-310,
        ] {
            let e = binary_exponent(x);
            // 2^e ≤ x < 2^(e+1), checked with exact powers of two.
            assert!(ldexp(1.0, e) <= x && x < ldexp(2.0, e), "{x:e}: {e}");
        }
    }

    #[test]
    fn ldexp_is_exact_across_the_range() {
        for k in [-1074, -1000, -64, 0, 64, 1000, 1023] {
            let x = ldexp(1.0, k);
            assert_eq!(ldexp(x, -k), 1.0, "2^{k}");
        }
        assert_eq!(ldexp(3.0, 2), 12.0);
        assert_eq!(
            ldexp(f64::MAX, -1025) * 2f64.powi(1000),
            f64::MAX / 2f64.powi(25)
        );
    }

    #[test]
    fn scaled_query_takes_the_tolerance_relative_to_the_coordinates() {
        // 1e-10 m apart at 1e6 m from the origin: far below 1e-10·M, so a collision.
        let a = [Vec3::new(1e6, 0.0, 0.0)];
        let b = [Vec3::new(1e6 + 1e-10, 0.0, 0.0)];
        assert!(polytope_distance(&a, &b).intersecting);
        // The same pair at the origin is 1e-10 apart with M = 1e-10: resolved.
        let (a, b) = ([Vec3::zeros()], [Vec3::new(1e-10, 0.0, 0.0)]);
        let r = polytope_distance(&a, &b);
        assert!(!r.intersecting && r.distance == 1e-10, "{r:?}");
    }
}
