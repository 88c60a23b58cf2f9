//! The signed-volumes sub-algorithm of GJK (Montanari, Petrinic & Barbieri 2017): the point of
//! a 1-, 2- or 3-simplex closest to the origin, with its barycentric weights, and the smallest
//! face that holds it. See [`super::gjk`] for why signed volumes and not Johnson's method.

use crate::Vec3;

/// Output of the sub-algorithm: indices into the input points of the minimal subset, their
/// weights, and the closest point `v = Σ lam[i] w[idx[i]]`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Reduced {
    pub(super) idx: [usize; 4],
    pub(super) lam: [f64; 4],
    pub(super) len: usize,
    pub(super) v: Vec3,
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
    #[inline]
    fn closer(self, other: Self) -> Self {
        if other.v.norm_squared() < self.v.norm_squared() {
            other
        } else {
            self
        }
    }
}

/// Closest point to the origin of the simplex `w[..len]`.
///
/// With `ANCHORED` the closest point `v` is formed so that its rounding error scales with the
/// simplex points near it rather than with the farthest one: a segment's point from its
/// endpoint nearer the origin, a triangle's as the origin's projection onto its plane. The
/// weights are the same either way. That matters when one point is far away (a polytope with
/// a vertex at 1e7 next to unit-size features): GJK's duality gap multiplies the error of `v`
/// by that far point's magnitude, and with `v` anchored at the far point the gap cannot get
/// below the tolerance, so the query stalls at a wrong distance. Without it `v` is formed as
/// it always has been (the guard's traces are pinned to those bits; for metre-scale bodies
/// the difference is an ulp).
pub(super) fn closest_of<const ANCHORED: bool>(w: &[Vec3; 4], len: usize) -> Reduced {
    match len {
        0 | 1 => Reduced::point(w, 0),
        2 => s1d::<ANCHORED>(w, 0, 1),
        3 => s2d::<ANCHORED>(w, 0, 1, 2),
        _ => s3d::<ANCHORED>(w),
    }
}

/// Relative size below which a triangle (twice its area over the squared longest edge) or a
/// tetrahedron (six times its volume over the cubed longest edge) is treated as flat.
///
/// Below it the projection onto the affine hull is ill-conditioned; falling back to the
/// faces loses at most this fraction of the simplex size in distance (≈1e-13 m here), while
/// above it the signed volumes still carry several correct digits.
///
/// Measured against the longest edge, a simplex with one short edge (sizes 1 and 1e-7 in one
/// query, as a polytope with one far vertex gives) looks flat although it is not, and
/// falling back to its faces then misses an origin inside it (GJK stalled at a distance of
/// 0.45 for two overlapping boxes). So a simplex that fails this test is tried again against
/// the lengths of the edges at its best-conditioned vertex (`thin_triangle_normal`,
/// `thin_tetrahedron_volume`), and only one that fails that too is flat. A simplex that passes
/// the first test is treated exactly as before.
const FLAT_REL: f64 = 1e-13;

/// Segment `w[i] w[j]`.
#[inline]
fn s1d<const ANCHORED: bool>(w: &[Vec3; 4], i: usize, j: usize) -> Reduced {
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
    } else if ANCHORED && w[j].norm_squared() < w[i].norm_squared() {
        // The weight of w[i] directly (not as 1 − mu, which has lost its low digits when it
        // is small), and the point from w[j].
        let nu = w[j].dot(&t) / tt;
        Reduced {
            idx: [i, j, 0, 0],
            lam: [nu, 1.0 - nu, 0.0, 0.0],
            len: 2,
            v: w[j] - t * nu,
        }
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
#[inline]
fn s2d<const ANCHORED: bool>(w: &[Vec3; 4], i: usize, j: usize, k: usize) -> Reduced {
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
                let r = s1d::<ANCHORED>(w, p, q);
                best = Some(match best {
                    Some(b) => b.closer(r),
                    None => r,
                });
            }
        }
        best.unwrap_or_else(|| Reduced::point(w, i))
    };
    let (n, nn) = if nn.is_nan() || nn <= FLAT_REL * FLAT_REL * l2 * l2 {
        // Flat relative to the longest edge, which is also what a triangle with one short
        // edge looks like (a simplex spanning 1 and 1e-7). Its area is then still accurate
        // when taken from the two shorter edges, so judge it by those before giving up.
        match thin_triangle_normal(
            w,
            [i, j, k],
            [e3.norm_squared(), e2.norm_squared(), e1.norm_squared()],
        ) {
            Some(n) => (n, n.norm_squared()),
            None => return edges([true; 3]),
        }
    } else {
        (n, nn)
    };
    // Origin projected onto the plane of the triangle (anchored: the plane's offset taken at
    // the vertex nearest the origin, so its rounding scales with that vertex).
    let o = if ANCHORED {
        let (ni, nj, nk) = (
            w[i].norm_squared(),
            w[j].norm_squared(),
            w[k].norm_squared(),
        );
        if ni <= nj && ni <= nk {
            i
        } else if nj <= nk {
            j
        } else {
            k
        }
    } else {
        i
    };
    let p = n * (w[o].dot(&n) / nn);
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
            v: if ANCHORED {
                p
            } else {
                w[i] * lam[0] + w[j] * lam[1] + w[k] * lam[2]
            },
        }
    } else {
        edges([!inside[0], !inside[1], !inside[2]])
    }
}

/// Tetrahedron `w[0..4]`.
fn s3d<const ANCHORED: bool>(w: &[Vec3; 4]) -> Reduced {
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
    let mut flat = mu.is_nan() || mu.abs() <= FLAT_REL * l2 * l2.sqrt();
    let mut mu = mu;
    if flat {
        // As for triangles: flat relative to the longest edge may only mean short edges
        // elsewhere; the volume from the vertex with the shortest incident edges decides.
        if let Some(m) = thin_tetrahedron_volume(w) {
            mu = m;
            flat = false;
        }
    }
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
            let f = s2d::<ANCHORED>(w, p, q, r);
            best = Some(match best {
                Some(b) => b.closer(f),
                None => f,
            });
        }
    }
    best.unwrap_or_else(|| Reduced::point(w, 0))
}

/// The normal `(w[j] − w[i]) × (w[k] − w[i])` (orientation of `i, j, k`) recomputed from the
/// vertex opposite the longest edge, or `None` if even there the triangle is flat.
///
/// `sq[m]` is the squared length of the edge opposite vertex `m`. The cross product of the
/// two edges at that vertex is accurate to a few ulps of the product of their lengths,
/// whatever the longest edge is, so the triangle is flat only when `|n|` is below
/// [`FLAT_REL`] times that product.
fn thin_triangle_normal(w: &[Vec3; 4], t: [usize; 3], sq: [f64; 3]) -> Option<Vec3> {
    let m = if sq[0] >= sq[1] && sq[0] >= sq[2] {
        0
    } else if sq[1] >= sq[2] {
        1
    } else {
        2
    };
    // Cyclic order keeps the orientation.
    let (a, b, c) = (t[m], t[(m + 1) % 3], t[(m + 2) % 3]);
    let n = (w[b] - w[a]).cross(&(w[c] - w[a]));
    let nn = n.norm_squared();
    let short = sq[(m + 1) % 3] * sq[(m + 2) % 3];
    if nn.is_finite() && nn > FLAT_REL * FLAT_REL * short {
        Some(n)
    } else {
        None
    }
}

/// Six times the signed volume of `w[0..4]` (orientation as `(w1−w0)·((w2−w0)×(w3−w0))`)
/// recomputed from the vertex whose three edges have the smallest length product, or `None`
/// if even there the tetrahedron is flat (see [`thin_triangle_normal`]).
fn thin_tetrahedron_volume(w: &[Vec3; 4]) -> Option<f64> {
    let sq = |p: usize, q: usize| (w[p] - w[q]).norm_squared();
    let prod = |b: usize| {
        let mut x = 1.0;
        for o in 0..4 {
            if o != b {
                x *= sq(b, o);
            }
        }
        x
    };
    let mut base = 0;
    let mut best = prod(0);
    for b in 1..4 {
        let p = prod(b);
        if p < best {
            base = b;
            best = p;
        }
    }
    let others: [usize; 3] = match base {
        0 => [1, 2, 3],
        1 => [0, 2, 3],
        2 => [0, 1, 3],
        _ => [0, 1, 2],
    };
    let [e1, e2, e3] = others.map(|o| w[o] - w[base]);
    // Moving row `base` of the 4×4 orientation determinant to the top takes `base` swaps.
    let sign = if base % 2 == 0 { 1.0 } else { -1.0 };
    let mu = sign * e1.dot(&e2.cross(&e3));
    if mu.is_finite() && mu * mu > FLAT_REL * FLAT_REL * best {
        Some(mu)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron with a long edge of 1e8 and unit-size others around the origin: flat by
    /// the longest-edge test, not flat by its short edges; the origin is inside.
    #[test]
    fn a_thin_tetrahedron_around_the_origin_is_not_flat() {
        let w = [
            Vec3::new(1e8, 0.0, 0.0),
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, 0.0, 1.0),
        ];
        for anchored in [false, true] {
            let r = if anchored {
                closest_of::<true>(&w, 4)
            } else {
                closest_of::<false>(&w, 4)
            };
            assert_eq!(r.len, 4, "anchored {anchored}: {r:?}");
            assert!(r.lam.iter().all(|&l| l > 0.0));
            assert!(r.v.norm() < 1e-7, "{r:?}");
        }
        // Six times the signed volume, by hand (shift x by 1, factor the common −(1e8 + 1) out
        // of the first column): −4·(1e8 + 1), with the orientation of the base-0 formula.
        let mu = thin_tetrahedron_volume(&w).expect("not flat");
        assert!((mu + 4.0 * (1e8 + 1.0)).abs() <= 1e-6 * 4e8, "{mu}");
    }

    #[test]
    fn a_thin_triangle_keeps_its_orientation_and_a_degenerate_one_is_flat() {
        let w = [
            Vec3::new(1e15, 0.0, 1.0),
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::zeros(),
        ];
        let sq = [
            (w[2] - w[1]).norm_squared(),
            (w[2] - w[0]).norm_squared(),
            (w[1] - w[0]).norm_squared(),
        ];
        let n0 = (w[1] - w[0]).cross(&(w[2] - w[0]));
        let n = thin_triangle_normal(&w, [0, 1, 2], sq).expect("not flat");
        assert!(n.dot(&n0) > 0.0 && (n.normalize() - n0.normalize()).norm() < 1e-9);
        // The closest point is the plane's foot (0, 0, 1), inside the triangle.
        let r = closest_of::<true>(&w, 3);
        assert_eq!(r.len, 3);
        assert!((r.v - Vec3::z()).norm() < 1e-9, "{r:?}");
        // Collinear points are flat whichever vertex the area is taken from.
        let line = [Vec3::x(), Vec3::x() * 2.0, Vec3::x() * 1e9, Vec3::zeros()];
        // (Only which edge is longest matters here.)
        let sq = [1e18, 1e18, 1.0];
        assert!(thin_triangle_normal(&line, [0, 1, 2], sq).is_none());
    }
}
