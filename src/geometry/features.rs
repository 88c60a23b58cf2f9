//! The features of two separated convex polytopes that are about as close as their closest
//! points: vertex–surface and edge–edge pairs, each with its own distance and witness points.
//!
//! GJK's witness points are unique only where the closest features are: where two faces (or a
//! face and an edge, or two edges) pass through parallel, the closest points jump from one end
//! of the features to the other between two samples, and a force applied at them jumps with
//! them, although the distance and its direction do not. Every feature's own distance and
//! witness points are continuous, and the minimum over them is the polytopes' distance (the
//! closest points of two polytopes lie on a vertex and a face, or on two edges). A blend over
//! the features within a small reach of the minimum — what the guard does with
//! [`for_each_near`] — is therefore continuous, and equals the witness-point answer where one
//! feature pair is the closest by more than that reach.
//!
//! Only features near the polytopes' supporting planes at the closest points can be within
//! reach: with `n` the unit normal from A to B and `d` their distance, A lies in
//! `n·x ≤ h_A` and B in `n·x ≥ h_A + d`, so a feature whose points are `g_A` and `g_B` inside
//! those planes is at least `d + g_A + g_B` apart.

use super::polytope::{closest_on_triangle, Facets};
use super::segment::closest_points;
use crate::Vec3;

/// Below this `sin²` of the angle between two edges their closest points are no longer unique
/// enough to follow (they jump along the edges as the edges pass through parallel), so an
/// edge–edge feature's weight fades as `sin²θ / PARALLEL_FADE_SIN2` under it. Parallel edges at
/// the same distance always have a vertex feature at that distance too (an end of their
/// overlap), which takes over. `sin²(3°)`.
pub const PARALLEL_FADE_SIN2: f64 = 2.739_052_315_863_355e-3;

/// One feature pair: its points on A and B, their distance, and a weight factor in `[0, 1]`
/// (below 1 only for near-parallel edges).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feature {
    /// Point on A.
    pub p1: Vec3,
    /// Point on B.
    pub p2: Vec3,
    /// `|p2 − p1|`.
    pub distance: f64,
    /// See [`PARALLEL_FADE_SIN2`].
    pub fade: f64,
}

/// Scratch for [`for_each_near`]: room for the vertex indices of the largest body, and a mark
/// per triangle so that a vertex meets each triangle of the other body once (a triangle has up
/// to three near vertices, and face-to-face all of them are near).
#[derive(Debug, Clone, Default)]
pub struct NearScratch {
    a: Vec<u32>,
    b: Vec<u32>,
    seen: Vec<u32>,
    stamp: u32,
    /// B's edges at its near vertices, each once, with what the edge–edge test needs of them:
    /// gathered once rather than for every edge of A.
    edges_b: Vec<NearEdge>,
}

/// An edge at a near vertex: its ends, the smaller gap of its ends to the support plane, its
/// midpoint and half length.
#[derive(Debug, Clone, Copy)]
struct NearEdge {
    ends: [Vec3; 2],
    gap: f64,
    mid: Vec3,
    half: f64,
}

impl NearScratch {
    /// Scratch for bodies of at most `vertices` vertices (more is refused by
    /// [`for_each_near`], which then reports nothing rather than allocate).
    pub fn new(vertices: usize) -> Self {
        Self {
            a: Vec::with_capacity(vertices),
            b: Vec::with_capacity(vertices),
            // A closed triangulated surface of V vertices has 2V − 4 triangles.
            seen: vec![0; 2 * vertices],
            stamp: 0,
            // A closed triangulated surface of V vertices has 3V − 6 edges.
            edges_b: Vec::with_capacity(3 * vertices),
        }
    }
}

/// Calls `f` for every vertex–surface and edge–edge feature of polytopes `a` and `b`
/// (world-frame vertices and their [`Facets`]) whose distance is at most `limit`, given their
/// distance `d > 0` and the unit normal `n` from A to B. Vertex–surface features are a vertex
/// and the nearest point of the other polytope's triangles near its supporting plane. Returns
/// false (having reported nothing) when a body has more vertices (or B more edges) than
/// `scratch` has room for.
/// Allocates nothing.
#[allow(clippy::too_many_arguments)]
pub fn for_each_near(
    a: &[Vec3],
    fa: &Facets,
    b: &[Vec3],
    fb: &Facets,
    n: &Vec3,
    d: f64,
    limit: f64,
    scratch: &mut NearScratch,
    mut f: impl FnMut(Feature),
) -> bool {
    if a.len() > scratch.a.capacity()
        || b.len() > scratch.b.capacity()
        || fb.edges.len() > scratch.edges_b.capacity()
    {
        return false;
    }
    let slack = limit - d;
    if slack.is_nan() || slack < 0.0 || a.is_empty() || b.is_empty() {
        return true;
    }
    let ha = a.iter().map(|v| n.dot(v)).fold(f64::NEG_INFINITY, f64::max);
    let hb = b.iter().map(|v| n.dot(v)).fold(f64::INFINITY, f64::min);
    let gap_a = |i: u32| a.get(i as usize).map_or(f64::INFINITY, |v| ha - n.dot(v));
    let gap_b = |i: u32| b.get(i as usize).map_or(f64::INFINITY, |v| n.dot(v) - hb);
    // Only vertices within the slack of their plane can carry a feature within reach.
    let NearScratch {
        a: na,
        b: nb,
        seen,
        stamp,
        edges_b,
    } = scratch;
    na.clear();
    nb.clear();
    na.extend((0..a.len() as u32).filter(|&i| gap_a(i) <= slack));
    nb.extend((0..b.len() as u32).filter(|&i| gap_b(i) <= slack));

    // A vertex against the other side's triangles at its near vertices (a triangle within
    // reach has a vertex within the slack), pruned by the ball each vertex's triangles lie in.
    let mut vertex_features =
        |vs: &[Vec3], near_v: &[u32], other: &[Vec3], fo: &Facets, near_o: &[u32], a_side: bool| {
            // Marks are stamps, so nothing is cleared between vertices; a body with more
            // triangles than the marks (none the scratch was sized for) is not deduplicated.
            let dedupe = fo.triangles.len() <= seen.len();
            for &i in near_v {
                let Some(v) = vs.get(i as usize) else {
                    continue;
                };
                *stamp = stamp.wrapping_add(1);
                if *stamp == 0 {
                    seen.fill(0);
                    *stamp = 1;
                }
                let mut best: Option<(f64, Vec3)> = None;
                for &j in near_o {
                    let (Some(o), Some(&r)) = (other.get(j as usize), fo.spread.get(j as usize))
                    else {
                        continue;
                    };
                    let bound = (o - v).norm() - r;
                    if bound > limit || best.is_some_and(|(bd, _)| bound * bound.abs() > bd) {
                        continue;
                    }
                    for &t in fo.triangles_at(j as usize) {
                        if dedupe {
                            match seen.get_mut(t as usize) {
                                Some(m) if *m == *stamp => continue,
                                Some(m) => *m = *stamp,
                                None => {}
                            }
                        }
                        let Some(tri) = fo.triangles.get(t as usize) else {
                            continue;
                        };
                        let [p, q, r] = tri.map(|k| other.get(k as usize).copied());
                        let (Some(p), Some(q), Some(r)) = (p, q, r) else {
                            continue;
                        };
                        let c = closest_on_triangle(v, &p, &q, &r);
                        let dc = (c - v).norm_squared();
                        if best.map_or(true, |(bd, _)| dc < bd) {
                            best = Some((dc, c));
                        }
                    }
                }
                if let Some((dc, c)) = best {
                    let g = dc.sqrt();
                    if g <= limit && g > 0.0 {
                        let (p1, p2) = if a_side { (*v, c) } else { (c, *v) };
                        f(Feature {
                            p1,
                            p2,
                            distance: g,
                            fade: 1.0,
                        });
                    }
                }
            }
        };
    vertex_features(a, na.as_slice(), b, fb, nb.as_slice(), true);
    vertex_features(b, nb.as_slice(), a, fa, na.as_slice(), false);

    // Edges at near vertices, each once: from its lower-index near endpoint.
    let edge_once = |fc: &Facets, v: u32, e: u32, gap: &dyn Fn(u32) -> f64| {
        fc.edges.get(e as usize).and_then(|&[p, q]| {
            let other = if p == v { q } else { p };
            (gap(other) > slack || v < other).then_some([p, q])
        })
    };
    edges_b.clear();
    for &vb in nb.iter() {
        for &eb in fb.edges_at(vb as usize) {
            let Some([j0, j1]) = edge_once(fb, vb, eb, &gap_b) else {
                continue;
            };
            let (Some(&b0), Some(&b1)) = (b.get(j0 as usize), b.get(j1 as usize)) else {
                continue;
            };
            // Within the capacity (checked above): every edge of B appears at most once.
            if edges_b.len() < edges_b.capacity() {
                edges_b.push(NearEdge {
                    ends: [b0, b1],
                    gap: gap_b(j0).min(gap_b(j1)),
                    mid: (b0 + b1) * 0.5,
                    half: (b1 - b0).norm() * 0.5,
                });
            }
        }
    }
    for &va in na.iter() {
        for &ea in fa.edges_at(va as usize) {
            let Some([i0, i1]) = edge_once(fa, va, ea, &gap_a) else {
                continue;
            };
            let (Some(a0), Some(a1)) = (a.get(i0 as usize), a.get(i1 as usize)) else {
                continue;
            };
            let ga = gap_a(i0).min(gap_a(i1));
            let (ma, ra) = ((a0 + a1) * 0.5, (a1 - a0).norm() * 0.5);
            for e in edges_b.iter() {
                if ga + e.gap > slack {
                    continue;
                }
                let [b0, b1] = &e.ends;
                // Two segments are at least their midpoints' distance less both half lengths
                // apart.
                if (ma - e.mid).norm() - ra - e.half > limit {
                    continue;
                }
                let (u, w) = (a1 - a0, b1 - b0);
                let (uu, ww) = (u.norm_squared(), w.norm_squared());
                if uu.is_nan() || ww.is_nan() || uu <= 0.0 || ww <= 0.0 {
                    continue;
                }
                let sin2 = u.cross(&w).norm_squared() / (uu * ww);
                let fade = (sin2 / PARALLEL_FADE_SIN2).min(1.0);
                if fade.is_nan() || fade <= 0.0 {
                    continue;
                }
                let c = closest_points(a0, a1, b0, b1);
                let g = c.distance_sq.sqrt();
                if g <= limit && g > 0.0 {
                    f(Feature {
                        p1: c.c1,
                        p2: c.c2,
                        distance: g,
                        fade,
                    });
                }
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::geometry::polytope::tests::cuboid;

    fn brute_distance(a: &[Vec3], b: &[Vec3]) -> f64 {
        // Dense samples of both boxes' surfaces are an upper bound that converges from above.
        let fa = Facets::new(a).unwrap();
        let fb = Facets::new(b).unwrap();
        let mut best = f64::INFINITY;
        for v in a {
            for t in &fb.triangles {
                let [p, q, r] = t.map(|k| b[k as usize]);
                best = best.min((closest_on_triangle(v, &p, &q, &r) - v).norm());
            }
        }
        for v in b {
            for t in &fa.triangles {
                let [p, q, r] = t.map(|k| a[k as usize]);
                best = best.min((closest_on_triangle(v, &p, &q, &r) - v).norm());
            }
        }
        for ea in &fa.edges {
            for eb in &fb.edges {
                let c = closest_points(
                    &a[ea[0] as usize],
                    &a[ea[1] as usize],
                    &b[eb[0] as usize],
                    &b[eb[1] as usize],
                );
                best = best.min(c.distance_sq.sqrt());
            }
        }
        best
    }

    #[test]
    fn the_nearest_feature_is_the_distance_and_all_are_at_least_it() {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.7);
        let a = cuboid(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.3));
        let b0 = cuboid(Vec3::new(-0.4, -0.2, -0.1), Vec3::new(0.4, 0.2, 0.1));
        for k in 0..50 {
            let off = Vec3::new(0.5 + 0.01 * k as f64, 0.3, 1.0 + 0.002 * k as f64);
            let b: Vec<Vec3> = b0.iter().map(|v| rot * v + off).collect();
            let d = brute_distance(&a, &b);
            let fa = Facets::new(&a).unwrap();
            let fb = Facets::new(&b).unwrap();
            // The true normal from the nearest feature.
            let mut nearest: Option<Feature> = None;
            let n = {
                let mut best = (f64::INFINITY, Vec3::z());
                for_each_near(
                    &a,
                    &fa,
                    &b,
                    &fb,
                    &Vec3::z(),
                    1e-9,
                    10.0,
                    &mut NearScratch::new(8),
                    |f| {
                        if f.distance < best.0 {
                            best = (f.distance, (f.p2 - f.p1) / f.distance);
                        }
                    },
                );
                best.1
            };
            let mut count = 0;
            for_each_near(
                &a,
                &fa,
                &b,
                &fb,
                &n,
                d,
                d + 0.01,
                &mut NearScratch::new(8),
                |f| {
                    assert!(f.distance >= d - 1e-12, "{f:?} closer than {d}");
                    count += 1;
                    if nearest.map_or(true, |m| f.distance < m.distance) {
                        nearest = Some(f);
                    }
                },
            );
            assert!(count > 0);
            let m = nearest.unwrap();
            assert!((m.distance - d).abs() < 1e-12, "{} vs {d}", m.distance);
        }
    }
}
