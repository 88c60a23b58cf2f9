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
//! The closest point of a 1-, 2- or 3-simplex is found with the signed-volumes method of
//! Montanari, Petrinic & Barbieri (2017, ACM TOG 36(3)). Johnson's sub-algorithm decides the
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

/// Support map of a convex set.
pub trait SupportMap {
    /// A point of the set farthest along `dir`, and an index identifying it (the vertex
    /// index for polytopes). Need not be unique; must be deterministic.
    fn support(&self, dir: &Vec3) -> (Vec3, usize);

    /// The point with the given index, if the set has indexed vertices.
    ///
    /// Used only by [`distance_warm`] to rebuild the previous simplex; the default (`None`)
    /// makes warm starts fall back to the previous search direction.
    fn vertex(&self, index: usize) -> Option<Vec3> {
        let _ = index;
        None
    }
}

impl SupportMap for [Vec3] {
    /// Brute-force maximum over the vertices, first one on ties. An empty slice returns the
    /// origin with index `usize::MAX` (callers validate their polytopes beforehand).
    #[inline(always)]
    fn support(&self, dir: &Vec3) -> (Vec3, usize) {
        let best = argmax_dot(self, dir);
        match self.get(best) {
            Some(v) => (*v, best),
            None => (Vec3::zeros(), usize::MAX),
        }
    }

    #[inline]
    fn vertex(&self, index: usize) -> Option<Vec3> {
        self.get(index).copied()
    }
}

/// Index of the first vertex with the largest `v·dir`, or `usize::MAX` for an empty slice.
///
/// NaN products never win, except that a NaN at index 0 keeps index 0 (the first vertex is
/// taken before any comparison). Past 16 vertices four running maxima over interleaved
/// vertices break the compare-and-select dependency chain that otherwise serialises the
/// loop; merging them by value, then lowest index, gives exactly the sequential answer.
///
/// The short loop stays inline in the GJK loop (the guard's 8-vertex boxes); the lanes live in
/// a separate function so that their size does not stop that inlining.
#[inline(always)]
fn argmax_dot(v: &[Vec3], dir: &Vec3) -> usize {
    let Some(first) = v.first() else {
        return usize::MAX;
    };
    let d0 = first.dot(dir);
    if v.len() < 16 || d0.is_nan() {
        let (mut best, mut best_dot) = (0, d0);
        for (i, p) in v[1..].iter().enumerate() {
            let d = p.dot(dir);
            if d > best_dot {
                best_dot = d;
                best = i + 1;
            }
        }
        return best;
    }
    argmax_dot_lanes(v, dir, d0)
}

/// [`argmax_dot`] for 16 or more vertices, `d0 = v[0]·dir` not NaN.
#[inline(never)]
fn argmax_dot_lanes(v: &[Vec3], dir: &Vec3, d0: f64) -> usize {
    // Lane k holds the first maximum over indices ≡ k (mod 4); lane 0 starts with vertex 0
    // as the sequential loop does, the others start empty (index MAX, value −∞).
    let mut bi = [0, usize::MAX, usize::MAX, usize::MAX];
    let mut bd = [d0, f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut i = 1;
    while i < 4 {
        let d = v[i].dot(dir);
        if d > bd[i] {
            bd[i] = d;
            bi[i] = i;
        }
        i += 1;
    }
    let chunks = v.len() / 4;
    for c in 1..chunks {
        let base = 4 * c;
        for k in 0..4 {
            let d = v[base + k].dot(dir);
            if d > bd[k] {
                bd[k] = d;
                bi[k] = base + k;
            }
        }
    }
    for (j, p) in v.iter().enumerate().skip(4 * chunks) {
        let d = p.dot(dir);
        let k = j % 4;
        if d > bd[k] {
            bd[k] = d;
            bi[k] = j;
        }
    }
    let (mut best, mut best_dot) = (bi[0], bd[0]);
    for k in 1..4 {
        if bi[k] != usize::MAX && (bd[k] > best_dot || (bd[k] == best_dot && bi[k] < best)) {
            best = bi[k];
            best_dot = bd[k];
        }
    }
    best
}

impl<const N: usize> SupportMap for [Vec3; N] {
    /// Same as the slice implementation.
    #[inline]
    fn support(&self, dir: &Vec3) -> (Vec3, usize) {
        self.as_slice().support(dir)
    }

    #[inline]
    fn vertex(&self, index: usize) -> Option<Vec3> {
        self.get(index).copied()
    }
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
    let result = gjk(a, b, cfg, simplex);
    *warm = result.1.warm_state();
    result.0
}

/// Distance between two vertex lists with [`GjkConfig::default`].
pub fn polytope_distance(a: &[Vec3], b: &[Vec3]) -> Proximity {
    distance(a, b, &GjkConfig::default())
}

/// A point of the Minkowski difference with the two polytope points it came from.
#[derive(Clone, Copy, Debug)]
struct Vertex {
    w: Vec3,
    a: Vec3,
    b: Vec3,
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

#[inline]
fn support_k<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(a: &A, b: &B, dir: &Vec3) -> Vertex {
    let (pa, ia) = a.support(dir);
    let (pb, ib) = b.support(&-dir);
    Vertex::new(pa, pb, ia, ib)
}

/// Simplex with barycentric weights of its closest point; `len ≤ 4`.
#[derive(Clone, Copy, Debug)]
struct Simplex {
    v: [Vertex; 4],
    lambda: [f64; 4],
    len: usize,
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
    fn push_unique(&mut self, x: Vertex) -> bool {
        if self.len >= 4 || self.v[..self.len].iter().any(|v| v.w == x.w) {
            return false;
        }
        self.v[self.len] = x;
        self.lambda[self.len] = 0.0;
        self.len += 1;
        true
    }

    /// Replace by the subset and weights chosen by the sub-algorithm.
    fn reduce_to(&mut self, r: &Reduced) {
        // Keeping every vertex in place (the common case while the simplex grows) needs no
        // reordering at all.
        if r.len == self.len && r.idx[..r.len].iter().enumerate().all(|(i, &j)| i == j) {
            self.lambda[..r.len].copy_from_slice(&r.lam[..r.len]);
            return;
        }
        let mut v = [self.v[0]; 4];
        for (i, (slot, &j)) in v.iter_mut().zip(&r.idx).take(r.len).enumerate() {
            *slot = self.v[j];
            self.lambda[i] = r.lam[i];
        }
        self.v[..r.len].copy_from_slice(&v[..r.len]);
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

/// The GJK iteration proper, from a non-empty initial simplex.
fn gjk<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    mut simplex: Simplex,
) -> (Proximity, Simplex) {
    let r = closest_of(&simplex.points(), simplex.len);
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
        let r = closest_of(&simplex.points(), simplex.len);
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
    )
}

/// Output of the sub-algorithm: indices into the input points of the minimal subset, their
/// weights, and the closest point `v = Σ lam[i] w[idx[i]]`.
#[derive(Clone, Copy, Debug)]
struct Reduced {
    idx: [usize; 4],
    lam: [f64; 4],
    len: usize,
    v: Vec3,
}

impl Reduced {
    fn point(w: &[Vec3; 4], i: usize) -> Self {
        Self {
            idx: [i, 0, 0, 0],
            lam: [1.0, 0.0, 0.0, 0.0],
            len: 1,
            v: w[i],
        }
    }

    /// Keep whichever of `self` and `other` is closer to the origin (first on ties, for
    /// determinism).
    fn closer(self, other: Self) -> Self {
        if other.v.norm_squared() < self.v.norm_squared() {
            other
        } else {
            self
        }
    }
}

/// Closest point to the origin of the simplex `w[..len]`.
fn closest_of(w: &[Vec3; 4], len: usize) -> Reduced {
    match len {
        0 | 1 => Reduced::point(w, 0),
        2 => s1d(w, 0, 1),
        3 => s2d(w, 0, 1, 2),
        _ => s3d(w),
    }
}

/// Relative size below which a triangle (twice its area over the squared longest edge) or a
/// tetrahedron (six times its volume over the cubed longest edge) is treated as flat.
///
/// Below it the projection onto the affine hull is ill-conditioned; falling back to the
/// faces loses at most this fraction of the simplex size in distance (≈1e-13 m here), while
/// above it the signed volumes still carry several correct digits.
const FLAT_REL: f64 = 1e-13;

/// Segment `w[i] w[j]`.
fn s1d(w: &[Vec3; 4], i: usize, j: usize) -> Reduced {
    let t = w[j] - w[i];
    let tt = t.norm_squared();
    if tt <= 0.0 {
        return Reduced::point(w, i);
    }
    // Barycentric weight of w[j] of the origin's projection onto the line.
    let mu = -w[i].dot(&t) / tt;
    if mu <= 0.0 {
        Reduced::point(w, i)
    } else if mu >= 1.0 {
        Reduced::point(w, j)
    } else {
        Reduced {
            idx: [i, j, 0, 0],
            lam: [1.0 - mu, mu, 0.0, 0.0],
            len: 2,
            v: w[i] + t * mu,
        }
    }
}

/// Triangle `w[i] w[j] w[k]`.
fn s2d(w: &[Vec3; 4], i: usize, j: usize, k: usize) -> Reduced {
    let e1 = w[j] - w[i];
    let e2 = w[k] - w[i];
    let e3 = w[k] - w[j];
    let n = e1.cross(&e2);
    let nn = n.norm_squared();
    let l2 = e1
        .norm_squared()
        .max(e2.norm_squared())
        .max(e3.norm_squared());
    let edges = |mask: [bool; 3]| {
        // mask[m]: test the edge opposite vertex m.
        let mut best: Option<Reduced> = None;
        let opp = [(j, k), (k, i), (i, j)];
        for (m, &(p, q)) in opp.iter().enumerate() {
            if mask[m] {
                let r = s1d(w, p, q);
                best = Some(match best {
                    Some(b) => b.closer(r),
                    None => r,
                });
            }
        }
        best.unwrap_or_else(|| Reduced::point(w, i))
    };
    if nn.is_nan() || nn <= FLAT_REL * FLAT_REL * l2 * l2 {
        return edges([true; 3]);
    }
    // Origin projected onto the plane of the triangle.
    let p = n * (w[i].dot(&n) / nn);
    // Best-conditioned coordinate plane: drop the axis where |n| is largest. The (u, v)
    // order keeps the 2-D cross product equal to that component of n, sign included.
    let (u, v, ax) = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
        (1, 2, 0)
    } else if n.y.abs() >= n.z.abs() {
        (2, 0, 1)
    } else {
        (0, 1, 2)
    };
    let mu = n[ax];
    let cross2 = |a: &Vec3, b: &Vec3| a[u] * b[v] - a[v] * b[u];
    let (a, b, c) = (w[i] - p, w[j] - p, w[k] - p);
    let ca = cross2(&b, &c);
    let cb = cross2(&c, &a);
    let cc = cross2(&a, &b);
    let same = |x: f64| if mu > 0.0 { x > 0.0 } else { x < 0.0 };
    let inside = [same(ca), same(cb), same(cc)];
    if inside.iter().all(|&x| x) {
        let sum = ca + cb + cc;
        let lam = [ca / sum, cb / sum, cc / sum];
        Reduced {
            idx: [i, j, k, 0],
            lam: [lam[0], lam[1], lam[2], 0.0],
            len: 3,
            v: w[i] * lam[0] + w[j] * lam[1] + w[k] * lam[2],
        }
    } else {
        edges([!inside[0], !inside[1], !inside[2]])
    }
}

/// Tetrahedron `w[0..4]`.
fn s3d(w: &[Vec3; 4]) -> Reduced {
    let (w0, w1, w2, w3) = (w[0], w[1], w[2], w[3]);
    let e1 = w1 - w0;
    let e2 = w2 - w0;
    let e3 = w3 - w0;
    let mu = e1.dot(&e2.cross(&e3));
    // Volumes with the origin substituted for one vertex; they sum to mu.
    let c = [
        w1.dot(&w2.cross(&w3)),
        -w0.dot(&e2.cross(&e3)),
        e1.dot(&(-w0).cross(&e3)),
        e1.dot(&e2.cross(&-w0)),
    ];
    let l2 = e1
        .norm_squared()
        .max(e2.norm_squared())
        .max(e3.norm_squared())
        .max((w2 - w1).norm_squared())
        .max((w3 - w1).norm_squared())
        .max((w3 - w2).norm_squared());
    let flat = mu.is_nan() || mu.abs() <= FLAT_REL * l2 * l2.sqrt();
    let same = |x: f64| if mu > 0.0 { x > 0.0 } else { x < 0.0 };
    let inside = [same(c[0]), same(c[1]), same(c[2]), same(c[3])];
    if !flat && inside.iter().all(|&x| x) {
        let sum = c[0] + c[1] + c[2] + c[3];
        let lam = [c[0] / sum, c[1] / sum, c[2] / sum, c[3] / sum];
        return Reduced {
            idx: [0, 1, 2, 3],
            lam,
            len: 4,
            v: w0 * lam[0] + w1 * lam[1] + w2 * lam[2] + w3 * lam[3],
        };
    }
    // Faces opposite each vertex, same orientation-independent treatment as s2d.
    let faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)];
    let mut best: Option<Reduced> = None;
    for (m, &(p, q, r)) in faces.iter().enumerate() {
        if flat || !inside[m] {
            let f = s2d(w, p, q, r);
            best = Some(match best {
                Some(b) => b.closer(f),
                None => f,
            });
        }
    }
    best.unwrap_or_else(|| Reduced::point(w, 0))
}

/// Penetration depth of two intersecting hulls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penetration {
    /// Length of the shortest translation of `b` that separates the hulls (touching).
    pub depth: f64,
    /// Unit direction of that translation, pointing from `a` towards `b`: moving `b` by
    /// `depth · normal` leaves the hulls touching.
    pub normal: Vec3,
    /// Deepest point of `conv(a)` inside `conv(b)` (on the boundary of `conv(a)`).
    pub p1: Vec3,
    /// Deepest point of `conv(b)` inside `conv(a)`; `p1 − p2 = depth · normal`.
    pub p2: Vec3,
}

/// Vertex capacity of the expanding polytope (and so its iteration bound).
///
/// Fixed so EPA runs without allocation: ~22 KiB of stack in total. Box pairs (a Minkowski
/// difference of at most 64 vertices) need far fewer; the reference hull pairs of up to 256
/// vertices converge well inside it.
const EPA_MAX_VERTS: usize = 128;
/// Face capacity: a closed triangulated polytope with V vertices has 2V − 4 faces.
const EPA_MAX_FACES: usize = 2 * EPA_MAX_VERTS;
/// Capacity of the horizon edge list built while one vertex is added.
const EPA_MAX_EDGES: usize = 256;

/// A face of the expanding polytope: vertex indices (counter-clockwise seen from outside),
/// outward unit normal, and signed distance of its plane from the origin.
#[derive(Clone, Copy, Debug)]
struct Face {
    v: [u16; 3],
    n: Vec3,
    d: f64,
}

/// Penetration depth and direction of two intersecting hulls by the expanding polytope
/// algorithm (EPA), started from the GJK simplex that encloses the origin.
///
/// Returns `None` when the hulls are separated (GJK does not report `intersecting`) or when
/// EPA cannot converge within its fixed capacity or hits a numerically degenerate face;
/// callers then fall back to treating the pair as touching. Touching hulls give a depth of
/// (nearly) zero. The depth is accurate to about `cfg.abs_tol`.
pub fn penetration<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
) -> Option<Penetration> {
    let (_, state) = distance_with_state(a, b, cfg);
    penetration_from(a, b, cfg, &state)
}

/// The end of a cold-start GJK query, kept so that [`penetration_from`] can continue from it
/// instead of repeating the query. Opaque, plain data.
#[derive(Clone, Copy, Debug)]
pub struct GjkState {
    prox: Proximity,
    simplex: Simplex,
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
    let (prox, simplex) = gjk(a, b, cfg, start);
    (prox, GjkState { prox, simplex })
}

/// [`penetration`] of the pair `state` was computed for by [`distance_with_state`] (same `a`,
/// `b`, `cfg`), without repeating its GJK query: the same result bit for bit.
pub fn penetration_from<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    state: &GjkState,
) -> Option<Penetration> {
    let (prox, mut simplex) = (state.prox, state.simplex);
    if !prox.intersecting {
        return None;
    }
    if let Some(flat_normal) = inflate_to_tetrahedron(a, b, cfg, &mut simplex) {
        // K is flat around the origin, so the origin is on its boundary: zero depth, and
        // the flat direction separates.
        return Some(Penetration {
            depth: 0.0,
            normal: flat_normal,
            p1: prox.p1,
            p2: prox.p2,
        });
    }
    epa(a, b, cfg, &simplex)
}

/// Grow the GJK simplex (which contains or touches the origin) to a non-degenerate
/// tetrahedron of support points. Returns the direction in which `K` is flat if that is
/// impossible.
fn inflate_to_tetrahedron<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    s: &mut Simplex,
) -> Option<Vec3> {
    let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
    while s.len < 4 {
        let w0 = s.v[0].w;
        // Candidate directions out of the simplex's affine hull, and the hull's extent
        // measure along them.
        let mut dirs = [Vec3::zeros(); 3];
        let ndirs = match s.len {
            1 => {
                dirs = axes;
                3
            }
            2 => {
                let e = s.v[1].w - w0;
                // Cross with the axis least aligned with e for a well-conditioned normal.
                let k = e.iamin();
                let d1 = e.cross(&axes[k]).normalize();
                dirs[0] = d1;
                dirs[1] = e.cross(&d1).normalize();
                2
            }
            _ => {
                dirs[0] = (s.v[1].w - w0).cross(&(s.v[2].w - w0)).normalize();
                1
            }
        };
        let mut best: Option<(f64, Vertex, Vec3)> = None;
        for d in dirs.iter().take(ndirs) {
            for dir in [*d, -*d] {
                let w = support_k(a, b, &dir);
                let ext = dir.dot(&(w.w - w0));
                if ext.is_finite() && best.map_or(true, |(e, _, _)| ext > e) {
                    best = Some((ext, w, dir));
                }
            }
        }
        match best {
            Some((ext, w, _)) if ext > cfg.abs_tol && s.push_unique(w) => {}
            Some((_, _, dir)) => return Some(dir),
            None => return Some(Vec3::x()),
        }
    }
    None
}

/// Plane of the triangle `(i, j, k)` of `verts`, oriented counter-clockwise from outside.
fn make_face(verts: &[Vertex], i: u16, j: u16, k: u16) -> Option<Face> {
    let (a, b, c) = (
        verts[usize::from(i)].w,
        verts[usize::from(j)].w,
        verts[usize::from(k)].w,
    );
    let n = (b - a).cross(&(c - a));
    let nn = n.norm();
    if !(nn.is_finite() && nn > 0.0) {
        return None;
    }
    let n = n / nn;
    Some(Face {
        v: [i, j, k],
        n,
        d: n.dot(&a),
    })
}

fn epa<A: SupportMap + ?Sized, B: SupportMap + ?Sized>(
    a: &A,
    b: &B,
    cfg: &GjkConfig,
    simplex: &Simplex,
) -> Option<Penetration> {
    let mut verts = [simplex.v[0]; EPA_MAX_VERTS];
    verts[..4].copy_from_slice(&simplex.v);
    let mut nverts: usize = 4;
    let blank = Face {
        v: [0; 3],
        n: Vec3::zeros(),
        d: 0.0,
    };
    let mut faces = [blank; EPA_MAX_FACES];
    let mut nfaces = 0;
    let centroid = (verts[0].w + verts[1].w + verts[2].w + verts[3].w) * 0.25;
    for (i, j, k) in [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)] {
        let mut f = make_face(&verts, i, j, k)?;
        if f.n.dot(&(verts[usize::from(i)].w - centroid)) < 0.0 {
            f = make_face(&verts, i, k, j)?;
        }
        faces[nfaces] = f;
        nfaces += 1;
    }

    let max_iter = (cfg.max_iterations as usize).min(EPA_MAX_VERTS - 4);
    let mut edges = [(0u16, 0u16); EPA_MAX_EDGES];
    for _ in 0..=max_iter {
        let mut fi = 0;
        for i in 1..nfaces {
            if faces[i].d < faces[fi].d {
                fi = i;
            }
        }
        let face = faces[fi];
        let w = support_k(a, b, &face.n);
        let gap = face.n.dot(&w.w) - face.d;
        let repeated = verts[..nverts].iter().any(|v| v.w == w.w);
        let tol = cfg.abs_tol.max(cfg.rel_tol * face.d.abs());
        if gap <= tol || repeated {
            return Some(face_penetration(
                &verts[..nverts],
                &faces[..nfaces],
                &face,
                tol,
            ));
        }
        if nverts >= EPA_MAX_VERTS || !gap.is_finite() {
            return None;
        }
        let iw = nverts as u16;
        verts[nverts] = w;
        nverts += 1;

        // Remove every face the new point sees; the edges they do not share with each other
        // form the horizon that the new point is joined to.
        let mut nedges = 0;
        let mut i = 0;
        while i < nfaces {
            let f = faces[i];
            if f.n.dot(&(w.w - verts[usize::from(f.v[0])].w)) > 0.0 {
                for e in 0..3 {
                    let (p, q) = (f.v[e], f.v[(e + 1) % 3]);
                    if let Some(k) = edges[..nedges].iter().position(|&x| x == (q, p)) {
                        edges[k] = edges[nedges - 1];
                        nedges -= 1;
                    } else if nedges < EPA_MAX_EDGES {
                        edges[nedges] = (p, q);
                        nedges += 1;
                    } else {
                        return None;
                    }
                }
                faces[i] = faces[nfaces - 1];
                nfaces -= 1;
            } else {
                i += 1;
            }
        }
        for &(p, q) in &edges[..nedges] {
            if nfaces >= EPA_MAX_FACES {
                return None;
            }
            faces[nfaces] = make_face(&verts, p, q, iw)?;
            nfaces += 1;
        }
        if nfaces == 0 {
            return None;
        }
    }
    None
}

/// Result from the face of the polytope nearest the origin: the origin's projection onto it
/// is the shortest separating translation, and its barycentric weights give the witnesses.
///
/// Flat regions of `K` (parallel box faces) are triangulated into several coplanar faces
/// whose distances tie up to rounding, and the nearest by rounding need not contain the
/// projection. So the witness face is the coplanar one that contains it best.
fn face_penetration(verts: &[Vertex], faces: &[Face], best: &Face, tol: f64) -> Penetration {
    let p = best.n * best.d;
    let weights = |f: &Face| {
        let [a, b, c] = f.v.map(|i| verts[usize::from(i)].w);
        let area = |x: &Vec3, y: &Vec3, z: &Vec3| (y - x).cross(&(z - x)).dot(&f.n);
        let total = area(&a, &b, &c);
        [
            area(&p, &b, &c) / total,
            area(&a, &p, &c) / total,
            area(&a, &b, &p) / total,
        ]
    };
    let min3 = |l: &[f64; 3]| l[0].min(l[1]).min(l[2]);
    let mut face = best;
    let mut lam = weights(best);
    for f in faces {
        if (f.d - best.d).abs() <= tol && f.n.dot(&best.n) >= 1.0 - 1e-9 {
            let l = weights(f);
            if min3(&l) > min3(&lam) {
                face = f;
                lam = l;
            }
        }
    }
    // Clamp rounding-level negatives so the witnesses stay inside the hulls.
    let mut lam = lam.map(|l| l.max(0.0));
    let sum = lam[0] + lam[1] + lam[2];
    if sum > 0.0 && sum.is_finite() {
        lam = lam.map(|l| l / sum);
    } else {
        lam = [1.0, 0.0, 0.0];
    }
    let mut p1 = Vec3::zeros();
    let mut p2 = Vec3::zeros();
    for (idx, l) in face.v.into_iter().zip(lam) {
        p1 += verts[usize::from(idx)].a * l;
        p2 += verts[usize::from(idx)].b * l;
    }
    Penetration {
        depth: best.d.max(0.0),
        normal: best.n,
        p1,
        p2,
    }
}
