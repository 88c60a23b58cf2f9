//! Convex polytopes with vertex adjacency, whose support map climbs the hull's edge graph
//! instead of scanning every vertex.
//!
//! On a convex polytope a vertex that does not maximise `v·d` always has a hull neighbour with
//! a larger product, so steepest ascent along hull edges ends at a maximiser. From a start
//! vertex precomputed for the query direction's cell of a cube map (1536 directions), a
//! 256-vertex hull is usually climbed in a step or two of ~6 neighbours each, instead of 256
//! products: the lever for GJK past a few dozen vertices (below that, the brute-force scan of
//! `[Vec3]` is as fast).
//!
//! The adjacency comes from an incremental convex hull built once, at construction, in
//! whatever frame the vertices are given; it is invariant under rigid motions, so
//! [`HullTopology`] can be kept with a body and paired with its moving world-frame vertices
//! ([`HullView`]). Construction refuses (returns `None`) flat or degenerate point sets and any
//! hull that fails its own consistency checks; callers then use the brute-force support.
//!
//! Ties: where several vertices share the largest product (parallel faces) the climb may stop
//! at a different one than the brute-force scan (which takes the first index), so GJK results
//! can differ from the `[Vec3]` support map by rounding, and witness points on parallel faces
//! can be different points of the same face. Deterministic for identical input.

use super::horizon;
use super::support_map::SupportMap;
use crate::Vec3;

/// Cells per edge of each cube face of the start table: `6·GRID²` = 1536 directions, 12 kB.
///
/// A cell spans at most ~7° of directions, so for hulls of a few hundred vertices its
/// precomputed extreme vertex is usually the maximiser itself or one step from it, and a
/// climb costs one look-up and a neighbourhood or two of products. Measured on the reference
/// classes (16 to 256 vertices): 16 climbs 7% faster than 8 on 256 vertices and is no slower
/// on the smaller ones; 4 is 19% slower on 256 vertices; a table scaled to the vertex count
/// (about 4 directions per vertex) was slower on every class.
const GRID: usize = 16;
const CELLS: usize = 6 * GRID * GRID;

/// The cell of the start table's cube map that `d` points into: the face of `d`'s largest
/// component (by sign), then the other two components over it, each `[-1, 1]` cut into
/// [`GRID`] intervals.
///
/// Always in range: the float-to-int casts saturate, so a zero, infinite or NaN `d` lands
/// on some cell (the climb from there still ends at a maximiser for any finite `d`).
#[inline]
fn start_cell(d: &Vec3) -> usize {
    let (ax, ay, az) = (d.x.abs(), d.y.abs(), d.z.abs());
    let (face, m, u, v) = if ax >= ay && ax >= az {
        (usize::from(d.x < 0.0), ax, d.y, d.z)
    } else if ay >= az {
        (2 + usize::from(d.y < 0.0), ay, d.z, d.x)
    } else {
        (4 + usize::from(d.z < 0.0), az, d.x, d.y)
    };
    let half = 0.5 * GRID as f64 / m;
    let cell = |t: f64| (((t * half) + 0.5 * GRID as f64) as usize).min(GRID - 1);
    (face * GRID + cell(u)) * GRID + cell(v)
}

/// The direction through the centre of cell `c` of the start table (inverse of
/// [`start_cell`] up to the cell's extent).
fn cell_direction(c: usize) -> Vec3 {
    let (face, i, j) = (c / (GRID * GRID), (c / GRID) % GRID, c % GRID);
    let centre = |k: usize| (k as f64 + 0.5) * 2.0 / GRID as f64 - 1.0;
    let (u, v) = (centre(i), centre(j));
    let s = if face % 2 == 0 { 1.0 } else { -1.0 };
    match face / 2 {
        0 => Vec3::new(s, u, v),
        1 => Vec3::new(v, s, u),
        _ => Vec3::new(u, v, s),
    }
}

/// The hull's edge graph and the start table, independent of the frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HullTopology {
    /// The edge graph as rows: the row of vertex `i`, at some offset `o`, is its degree
    /// `rows[o]` followed by one `(neighbour, offset of the neighbour's row)` pair per hull
    /// neighbour, ascending by neighbour.
    ///
    /// Carrying the neighbour's row offset along means a step of the climb needs no look-up of
    /// where the next row starts: the climb is bound by memory latency once the hulls do not
    /// all fit in cache, and that look-up was one more dependent load per step.
    rows: Vec<u32>,
    /// `(vertex, offset of its row)` to start from for each cell of [`start_cell`], in the
    /// construction frame: the first maximiser of the cell's centre direction among the hull
    /// vertices.
    start: Vec<[u32; 2]>,
    /// Vertices (construction order) that lie inside the hull, never returned by the climb.
    interior: usize,
}

impl HullTopology {
    /// The edge graph of `conv(vertices)`, or `None` for fewer than 4 points, a flat or
    /// otherwise degenerate set, or a hull that fails its consistency checks.
    pub fn new(vertices: &[Vec3]) -> Option<Self> {
        let faces = incremental_hull(vertices)?;
        let n = vertices.len();
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(faces.len() * 6);
        for f in &faces {
            for e in 0..3 {
                let (a, b) = (f[e], f[(e + 1) % 3]);
                edges.push((a, b));
                edges.push((b, a));
            }
        }
        edges.sort_unstable();
        edges.dedup();
        // A closed triangulated surface: every directed edge once per face, so E = 3F/2 and
        // Euler's V − E + F = 2 over the vertices the faces use.
        let used: Vec<bool> = {
            let mut u = vec![false; n];
            for f in &faces {
                for &v in f {
                    u[v as usize] = true;
                }
            }
            u
        };
        let v_used = used.iter().filter(|&&u| u).count();
        let e = edges.len() / 2;
        if faces.len() * 3 != e * 2 || v_used + faces.len() != e + 2 {
            return None;
        }
        let mut degree = vec![0usize; n];
        for &(a, _) in &edges {
            degree[a as usize] += 1;
        }
        let mut offset = vec![0u32; n];
        let mut total = 0usize;
        for (o, d) in offset.iter_mut().zip(&degree) {
            *o = u32::try_from(total).ok()?;
            total += 1 + 2 * d;
        }
        u32::try_from(total).ok()?;
        let mut rows = vec![0u32; total];
        for (&o, &d) in offset.iter().zip(&degree) {
            rows[o as usize] = d as u32;
        }
        // Edges are sorted, so each row fills in ascending neighbour order.
        let mut filled = vec![0usize; n];
        for &(a, b) in &edges {
            let (a, b) = (a as usize, b as usize);
            let at = offset[a] as usize + 1 + 2 * filled[a];
            rows[at] = b as u32;
            rows[at + 1] = offset[b];
            filled[a] += 1;
        }
        let mut start = vec![[0u32; 2]; CELLS];
        for (c, s) in start.iter_mut().enumerate() {
            let d = cell_direction(c);
            let mut best = (f64::NEG_INFINITY, 0u32);
            for (i, v) in vertices.iter().enumerate() {
                if used[i] && v.dot(&d) > best.0 {
                    best = (v.dot(&d), i as u32);
                }
            }
            *s = [best.1, offset[best.1 as usize]];
        }
        Some(Self {
            rows,
            start,
            interior: n - v_used,
        })
    }

    /// Number of input points that are not hull vertices.
    pub fn interior_points(&self) -> usize {
        self.interior
    }

    /// Steepest ascent of `v·dir` over the edge graph, for `vertices` = the construction
    /// vertices moved by a rotation `rot` (so the start table is looked up in the
    /// construction frame as `rotᵀ dir`).
    #[inline]
    fn climb(&self, vertices: &[Vec3], dir: &Vec3, local_dir: &Vec3) -> usize {
        // In range: `start` has CELLS entries and `start_cell` is below CELLS.
        let [v, row] = self.start[start_cell(local_dir)];
        self.climb_from(vertices, dir, v as usize, row as usize)
    }

    /// Steepest ascent from hull vertex `cur`, whose row starts at `row`.
    #[inline]
    fn climb_from(&self, vertices: &[Vec3], dir: &Vec3, mut cur: usize, mut row: usize) -> usize {
        let mut cur_dot = vertices[cur].dot(dir);
        loop {
            let (mut next, mut next_row) = (cur, row);
            let degree = self.rows[row] as usize;
            for nb in self.rows[row + 1..row + 1 + 2 * degree].chunks_exact(2) {
                let d = vertices[nb[0] as usize].dot(dir);
                if d > cur_dot {
                    cur_dot = d;
                    next = nb[0] as usize;
                    next_row = nb[1] as usize;
                }
            }
            if next == cur {
                return cur;
            }
            cur = next;
            row = next_row;
        }
    }
}

/// A convex polytope that owns its vertices and topology (for polytopes fixed in one frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexHull {
    vertices: Vec<Vec3>,
    topology: HullTopology,
}

impl ConvexHull {
    /// See [`HullTopology::new`]; `None` where it refuses.
    pub fn new(vertices: Vec<Vec3>) -> Option<Self> {
        let topology = HullTopology::new(&vertices)?;
        Some(Self { vertices, topology })
    }

    /// The vertices, in the order given.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The topology, to pair with moved copies of the vertices in a [`HullView`].
    pub fn topology(&self) -> &HullTopology {
        &self.topology
    }
}

impl SupportMap for ConvexHull {
    #[inline]
    fn support(&self, dir: &Vec3) -> (Vec3, usize) {
        let i = self.topology.climb(&self.vertices, dir, dir);
        (self.vertices[i], i)
    }

    #[inline]
    fn vertex(&self, index: usize) -> Option<Vec3> {
        self.vertices.get(index).copied()
    }
}

/// Borrowed vertices `R v + o` of a polytope whose topology was built on `v`, with `R` given so
/// the start table can be used in the construction frame.
#[derive(Debug, Clone, Copy)]
pub struct HullView<'a> {
    /// Moved vertices, in construction order.
    pub vertices: &'a [Vec3],
    /// The construction-frame topology.
    pub topology: &'a HullTopology,
    /// The rotation that moved them.
    pub rotation: &'a crate::Mat3,
}

impl SupportMap for HullView<'_> {
    #[inline]
    fn support(&self, dir: &Vec3) -> (Vec3, usize) {
        let local = self.rotation.tr_mul(dir);
        let i = self.topology.climb(self.vertices, dir, &local);
        (self.vertices[i], i)
    }

    #[inline]
    fn vertex(&self, index: usize) -> Option<Vec3> {
        self.vertices.get(index).copied()
    }
}

/// Indices (ascending) of the points of `points` that are vertices of their convex hull, or
/// `None` where [`HullTopology::new`] refuses (fewer than 4 points, a flat or degenerate set, a
/// hull that fails its consistency checks). Reduces a mesh to the points its support map needs.
///
/// Points closer than the hull's tolerance (1e-10 of the largest coordinate) to a face are
/// dropped, so the hull of the result may be smaller than the input's by that much.
pub fn hull_vertex_indices(points: &[Vec3]) -> Option<Vec<usize>> {
    let faces = incremental_hull(points)?;
    let mut used = vec![false; points.len()];
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(faces.len() * 3);
    for f in &faces {
        for e in 0..3 {
            let (a, b) = (f[e], f[(e + 1) % 3]);
            used[a as usize] = true;
            edges.push((a.min(b), a.max(b)));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let indices: Vec<usize> = (0..points.len()).filter(|&i| used[i]).collect();
    // The same closed-surface check as the topology's: E = 3F/2 and V − E + F = 2.
    if faces.len() * 3 != edges.len() * 2 || indices.len() + faces.len() != edges.len() + 2 {
        return None;
    }
    Some(indices)
}

/// Distance from a face, relative to the largest coordinate, within which a point counts as on
/// the hull rather than outside it. Far above the ~1e-15 relative rounding of a face plane, so
/// near-coplanar mesh points (a tessellated flat face) do not split faces into slivers, and
/// small enough that dropping them moves the hull by a negligible 1e-10 of its size.
const HULL_REL_TOL: f64 = 1e-10;
/// Floor of that scale, so an all-zero point set gets a positive tolerance (and is then refused
/// as degenerate) instead of comparing against zero.
const HULL_MIN_SCALE: f64 = 1e-300;

/// Triangular faces (outward, counter-clockwise) of the convex hull of `p`, by incremental
/// insertion; `None` for degenerate input or an inconsistent result.
fn incremental_hull(p: &[Vec3]) -> Option<Vec<[u32; 3]>> {
    let n = p.len();
    if n < 4 || n > u32::MAX as usize || p.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
        return None;
    }
    let scale = p
        .iter()
        .map(|v| v.amax())
        .fold(0.0, f64::max)
        .max(HULL_MIN_SCALE);
    let eps = HULL_REL_TOL * scale;
    // Initial tetrahedron from extreme points, so it is as well-conditioned as the set allows.
    let i0 = 0;
    let i1 = (0..n).max_by(|&a, &b| {
        (p[a] - p[i0])
            .norm_squared()
            .total_cmp(&(p[b] - p[i0]).norm_squared())
    })?;
    let axis = p[i1] - p[i0];
    if axis.norm() <= eps {
        return None;
    }
    let i2 = (0..n).max_by(|&a, &b| {
        axis.cross(&(p[a] - p[i0]))
            .norm_squared()
            .total_cmp(&axis.cross(&(p[b] - p[i0])).norm_squared())
    })?;
    let normal = axis.cross(&(p[i2] - p[i0]));
    if normal.norm() <= eps * axis.norm() {
        return None;
    }
    let nn = normal.normalize();
    let i3 = (0..n).max_by(|&a, &b| {
        nn.dot(&(p[a] - p[i0]))
            .abs()
            .total_cmp(&nn.dot(&(p[b] - p[i0])).abs())
    })?;
    if nn.dot(&(p[i3] - p[i0])).abs() <= eps {
        return None;
    }

    #[derive(Clone, Copy)]
    struct F {
        v: [u32; 3],
        n: Vec3,
        d: f64,
    }
    let face = |a: u32, b: u32, c: u32| -> Option<F> {
        let (pa, pb, pc) = (p[a as usize], p[b as usize], p[c as usize]);
        let n = (pb - pa).cross(&(pc - pa));
        let len = n.norm();
        // Also refuses NaN.
        if len.is_nan() || len <= 0.0 {
            return None;
        }
        let n = n / len;
        Some(F {
            v: [a, b, c],
            n,
            d: n.dot(&pa),
        })
    };
    let centroid = (p[i0] + p[i1] + p[i2] + p[i3]) * 0.25;
    let tet = [i0, i1, i2, i3].map(|i| i as u32);
    let mut faces: Vec<F> = Vec::new();
    for (a, b, c) in [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)] {
        let (a, b, c) = (tet[a], tet[b], tet[c]);
        let mut f = face(a, b, c)?;
        if f.n.dot(&centroid) - f.d > 0.0 {
            f = face(a, c, b)?;
        }
        faces.push(f);
    }
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for (i, pi) in p.iter().enumerate() {
        if tet.contains(&(i as u32)) {
            continue;
        }
        horizon::add_point(
            &mut faces,
            &mut edges,
            |f: &F| f.v,
            |f| f.n.dot(pi) - f.d > eps,
            |a, b| face(a, b, i as u32),
        )?;
    }
    // Every point must be inside (to tolerance) the final hull, and the hull closed.
    for f in &faces {
        if p.iter().any(|v| f.n.dot(v) - f.d > 2.0 * eps) {
            return None;
        }
    }
    Some(faces.into_iter().map(|f| f.v).collect())
}

/// The hull's triangles as vertex indices into `points`, each counter-clockwise seen from
/// outside (so `(b − a) × (c − a)` points out); `None` where [`hull_vertex_indices`] is `None`.
/// Coplanar faces come as several triangles.
pub fn hull_faces(points: &[Vec3]) -> Option<Vec<[u32; 3]>> {
    incremental_hull(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn climb_matches_brute_force_on_a_random_hull() {
        // Points on an ellipsoid, as the reference data's hull classes.
        let mut s = 12345u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<Vec3> = (0..200)
            .map(|_| {
                let (z, t) = (2.0 * u() - 1.0, std::f64::consts::TAU * u());
                let r = (1.0 - z * z).sqrt();
                Vec3::new(0.2 * r * t.cos(), 0.1 * r * t.sin(), 0.05 * z)
            })
            .collect();
        let hull = ConvexHull::new(pts.clone()).expect("hull");
        for _ in 0..2000 {
            let d = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
            let (h, _) = hull.support(&d);
            let (b, _) = pts[..].support(&d);
            assert!((h.dot(&d) - b.dot(&d)).abs() <= 1e-15, "{d:?}");
        }
    }

    #[test]
    fn hull_vertex_indices_of_a_cube_with_interior_points() {
        let mut pts = Vec::new();
        for k in 0..8 {
            let c = |b: usize| if k & b != 0 { 1.0 } else { -1.0 };
            pts.push(Vec3::new(c(1), c(2), c(4)));
            // An interior point, a face centre and an edge midpoint: only corners are extreme.
            pts.push(Vec3::new(0.5 * c(1), 0.1 * c(2), 0.0));
            pts.push(Vec3::new(c(1), 0.0, 0.0));
            pts.push(Vec3::new(c(1), c(2), 0.0));
        }
        let idx = hull_vertex_indices(&pts).expect("hull");
        // Every corner; never a point strictly inside (edge and face points may stay).
        for k in 0..8 {
            assert!(idx.contains(&(4 * k)), "{idx:?}");
            assert!(!idx.contains(&(4 * k + 1)), "{idx:?}");
        }
        assert!(idx.windows(2).all(|w| w[0] < w[1]));
        assert!(hull_vertex_indices(&pts[..3]).is_none());
    }

    #[test]
    fn every_cell_centre_maps_back_to_its_cell_and_any_direction_to_a_cell() {
        for c in 0..CELLS {
            assert_eq!(start_cell(&cell_direction(c)), c);
        }
        for d in [
            Vec3::zeros(),
            Vec3::new(f64::NAN, 1.0, 0.0),
            Vec3::new(f64::INFINITY, f64::NEG_INFINITY, 1.0),
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(0.0, -0.0, -1e-300),
        ] {
            assert!(start_cell(&d) < CELLS, "{d:?}");
        }
    }

    #[test]
    fn flat_sets_are_refused() {
        let square = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        assert!(HullTopology::new(&square).is_none());
    }
}
