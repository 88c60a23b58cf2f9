//! Where two overlapping convex polytopes push on each other: the part of each one's boundary
//! that lies inside the other, summarised as an area-weighted normal and a centroid.
//!
//! With `P = A ∩ B` and `N = ∫_{∂A ∩ B} n_A dS` (A's outward normals over the part of A's
//! surface inside B), translating B by `t u` changes the overlap's volume at the rate
//! `dV/dt = −u·N` (the divergence theorem over the closed surface of `P`, whose other part is
//! `∂B ∩ A`, gives `∫_{∂B ∩ A} n_B dS = −N`). So `N` is the direction that separates the
//! bodies fastest, and unlike the least-penetration direction (EPA's), whose face of the
//! Minkowski difference can switch from one sample to the next, `N` is continuous in the
//! bodies' poses: every clipped face's area varies continuously, and faces enter and leave with
//! zero area. Its size is the contact's area (projected), so summing `N` over several touching
//! pairs weighs each by how much it overlaps. The same holds for the centroid of those surface
//! patches, where the two bodies' contact forces are applied.

use super::polytope::Facets;
use crate::Vec3;

/// Most vertices a clipped triangle may have: a triangle cut by `k` planes has at most
/// `3 + k`. A piece that would need more (only hulls with many faces cutting one triangle) is
/// left out of the patch.
pub const MAX_POLYGON: usize = 64;

/// The surface of one body inside the other, and its mirror.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPatch {
    /// `(∫_{∂A ∩ B} n_A dS − ∫_{∂B ∩ A} n_B dS) / 2` (m²): from A towards B; the two integrals
    /// agree in exact arithmetic, and their mean is symmetric in the bodies.
    pub normal_area: Vec3,
    /// Area-weighted centroid of both patches (m).
    pub centroid: Vec3,
    /// Total area of both patches (m²).
    pub area: f64,
}

/// One planar piece of a body's surface inside the other body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Whether the piece is on A's surface (else B's).
    pub on_a: bool,
    /// Its area centroid (m).
    pub centroid: Vec3,
    /// Its area times its body's outward normal (m²).
    pub area_normal: Vec3,
}

/// Scratch for [`contact_pieces`]: the other body's planes, and the two polygon buffers the
/// clipping alternates between (kept here: zeroing 3 KB of buffers on the stack for every
/// body pair in contact was a visible share of the step).
#[derive(Debug, Clone)]
pub struct PatchScratch {
    planes: Vec<(Vec3, f64)>,
    polygons: Box<[[Vec3; MAX_POLYGON]; 2]>,
}

impl Default for PatchScratch {
    fn default() -> Self {
        Self::new(0)
    }
}

impl PatchScratch {
    /// Room for bodies of at most `faces` distinct faces ([`Facets::faces`]).
    pub fn new(faces: usize) -> Self {
        Self {
            planes: Vec::with_capacity(faces),
            polygons: Box::new([[Vec3::zeros(); MAX_POLYGON]; 2]),
        }
    }
}

/// The contact patch of polytopes `a` and `b` (world-frame vertices with their [`Facets`]),
/// piece by piece into `f`, and its summary; `None` when they do not overlap with positive
/// area, or when a body has more faces than `scratch` has room for (nothing is reported then).
///
/// A body's velocity field is affine in the point, so over a planar piece
/// `∫ J(x)ᵀ n dS = J(centroid)ᵀ (area · n)`: summing [`Piece::area_normal`] at the pieces'
/// centroids through a body's Jacobian gives the overlap volume's exact gradient in that body's
/// coordinates (up to sign), which is how the guard turns the patch into joint torques.
pub fn contact_pieces(
    a: &[Vec3],
    fa: &Facets,
    b: &[Vec3],
    fb: &Facets,
    scratch: &mut PatchScratch,
    mut f: impl FnMut(Piece),
) -> Option<ContactPatch> {
    if fa.faces.len() > scratch.planes.capacity() || fb.faces.len() > scratch.planes.capacity() {
        return None;
    }
    let PatchScratch { planes, polygons } = scratch;
    let (na, ca, sa) = inside_surface(a, fa, b, fb, planes, polygons, |c, n| {
        f(Piece {
            on_a: true,
            centroid: c,
            area_normal: n,
        })
    });
    let (nb, cb, sb) = inside_surface(b, fb, a, fa, planes, polygons, |c, n| {
        f(Piece {
            on_a: false,
            centroid: c,
            area_normal: n,
        })
    });
    let area = sa + sb;
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    Some(ContactPatch {
        normal_area: (na - nb) * 0.5,
        centroid: (ca + cb) / area,
        area,
    })
}

/// The summary of [`contact_pieces`] alone.
pub fn contact_patch(a: &[Vec3], fa: &Facets, b: &[Vec3], fb: &Facets) -> Option<ContactPatch> {
    let mut scratch = PatchScratch::new(fa.faces.len().max(fb.faces.len()));
    contact_pieces(a, fa, b, fb, &mut scratch, |_| {})
}

/// `(∫ n dS, ∫ x dS, area)` over the part of `a`'s surface inside `b`, calling `piece` with
/// each clipped triangle's centroid and area vector.
fn inside_surface(
    a: &[Vec3],
    fa: &Facets,
    b: &[Vec3],
    fb: &Facets,
    planes: &mut Vec<(Vec3, f64)>,
    bufs: &mut [[Vec3; MAX_POLYGON]; 2],
    mut piece: impl FnMut(Vec3, Vec3),
) -> (Vec3, Vec3, f64) {
    let zero = (Vec3::zeros(), Vec3::zeros(), 0.0);
    planes.clear();
    for &k in &fb.faces {
        let Some(t) = fb.triangles.get(k as usize) else {
            return zero;
        };
        let [u, v, w] = t.map(|i| b.get(i as usize).copied());
        let (Some(u), Some(v), Some(w)) = (u, v, w) else {
            return zero;
        };
        let n = (v - u).cross(&(w - u));
        if n.norm_squared() > 0.0 && planes.len() < planes.capacity() {
            planes.push((n, n.dot(&u)));
        }
    }
    let (lo, hi) = bounds(b);
    let (mut n_sum, mut x_sum, mut area) = zero;
    'triangles: for t in &fa.triangles {
        let [p, q, r] = t.map(|i| a.get(i as usize).copied());
        let (Some(p), Some(q), Some(r)) = (p, q, r) else {
            continue;
        };
        let tlo = p.inf(&q).inf(&r);
        let thi = p.sup(&q).sup(&r);
        if (0..3).any(|k| tlo[k] > hi[k] || thi[k] < lo[k]) {
            continue;
        }
        let [b0, b1] = &mut *bufs;
        let (mut cur, mut nxt) = (b0, b1);
        cur[..3].copy_from_slice(&[p, q, r]);
        let mut len = 3;
        for (n, off) in planes.iter() {
            // A plane the polygon lies inside changes nothing; one it lies outside empties it.
            let (mut inside, mut outside) = (false, false);
            for x in &cur[..len] {
                if n.dot(x) <= *off {
                    inside = true;
                } else {
                    outside = true;
                }
            }
            if !outside {
                continue;
            }
            if !inside {
                continue 'triangles;
            }
            let Some(l) = clip(&cur[..len], n, *off, nxt) else {
                continue 'triangles;
            };
            len = l;
            std::mem::swap(&mut cur, &mut nxt);
            if len < 3 {
                continue 'triangles;
            }
        }
        // Fan from the first vertex: the polygon is convex and keeps the triangle's orientation.
        let (mut pn, mut px, mut ps) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        for k in 1..len - 1 {
            let (x0, x1, x2) = (cur[0], cur[k], cur[k + 1]);
            let av = (x1 - x0).cross(&(x2 - x0)) * 0.5;
            let s = av.norm();
            pn += av;
            px += (x0 + x1 + x2) * (s / 3.0);
            ps += s;
        }
        if ps > 0.0 {
            piece(px / ps, pn);
            n_sum += pn;
            x_sum += px;
            area += ps;
        }
    }
    (n_sum, x_sum, area)
}

/// Sutherland–Hodgman: the part of convex polygon `poly` where `n·x ≤ off`, into `out`.
fn clip(poly: &[Vec3], n: &Vec3, off: f64, out: &mut [Vec3; MAX_POLYGON]) -> Option<usize> {
    let mut len = 0;
    let mut push = |x: Vec3, len: &mut usize| -> Option<()> {
        *out.get_mut(*len)? = x;
        *len += 1;
        Some(())
    };
    for (i, cur) in poly.iter().enumerate() {
        let prev = &poly[(i + poly.len() - 1) % poly.len()];
        let (dc, dp) = (n.dot(cur) - off, n.dot(prev) - off);
        if dc <= 0.0 {
            if dp > 0.0 {
                push(prev + (cur - prev) * (dp / (dp - dc)), &mut len)?;
            }
            push(*cur, &mut len)?;
        } else if dp <= 0.0 {
            push(prev + (cur - prev) * (dp / (dp - dc)), &mut len)?;
        }
    }
    Some(len)
}

fn bounds(v: &[Vec3]) -> (Vec3, Vec3) {
    let inf = Vec3::repeat(f64::INFINITY);
    v.iter()
        .fold((inf, -inf), |(lo, hi), x| (lo.inf(x), hi.sup(x)))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::geometry::polytope::tests::cuboid;

    #[test]
    fn a_slab_overlap_pushes_along_the_slab_normal_with_the_face_area() {
        let a = cuboid(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(0.0, 1.0, 1.0));
        let b = cuboid(Vec3::new(-0.1, -0.5, -0.25), Vec3::new(2.0, 0.5, 0.25));
        let (fa, fb) = (Facets::new(&a).unwrap(), Facets::new(&b).unwrap());
        let p = contact_patch(&a, &fa, &b, &fb).unwrap();
        // A's face x = 0 inside B: 1 × 0.5; B's face x = −0.1 inside A: the same.
        assert!(
            (p.normal_area - Vec3::new(0.5, 0.0, 0.0)).norm() < 1e-12,
            "{p:?}"
        );
        // Both patches plus B's side faces inside A (2 × (0.1 × 0.5) + 2 × (0.1 × 1)).
        assert!((p.area - (0.5 + 0.5 + 0.1 + 0.2)).abs() < 1e-12, "{p:?}");
        assert!(p.centroid.y.abs() < 1e-12 && p.centroid.z.abs() < 1e-12);
    }

    #[test]
    fn the_normal_is_minus_the_volume_gradient() {
        // Finite difference of the overlap volume of two boxes (volume of an axis-aligned
        // box intersection is exact), moving B along each axis: dV/dt = −u·N.
        let a = cuboid(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 1.0));
        let lo = Vec3::new(0.7, 0.2, 0.4);
        let size = Vec3::new(1.0, 0.5, 0.3);
        let vol = |t: Vec3| {
            let (l, h) = (lo + t, lo + size + t);
            (0..3)
                .map(|k| (h[k].min(1.0) - l[k].max(0.0)).max(0.0))
                .product::<f64>()
        };
        let b = cuboid(lo, lo + size);
        let (fa, fb) = (Facets::new(&a).unwrap(), Facets::new(&b).unwrap());
        let p = contact_patch(&a, &fa, &b, &fb).unwrap();
        let h = 1e-6;
        for k in 0..3 {
            let mut u = Vec3::zeros();
            u[k] = h;
            let dv = (vol(u) - vol(-u)) / (2.0 * h);
            assert!(
                (dv + p.normal_area[k]).abs() < 1e-8,
                "axis {k}: {dv} vs {p:?}"
            );
        }
    }

    #[test]
    fn separated_bodies_have_no_patch() {
        let a = cuboid(Vec3::zeros(), Vec3::repeat(1.0));
        let b = cuboid(Vec3::repeat(1.5), Vec3::repeat(2.0));
        let (fa, fb) = (Facets::new(&a).unwrap(), Facets::new(&b).unwrap());
        assert!(contact_patch(&a, &fa, &b, &fb).is_none());
    }
}
