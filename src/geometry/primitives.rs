//! Coarse link models: elliptic cylinders and spheres (paper §II.1), and the safe lower bound on
//! the distance between two of them (`docs/method.md` §3, eq. (3.2)).
//!
//! The paper subtracts each surface's *radial* offset along the shortest vector between the two
//! principal axes. That is not a bound: an ellipse can reach further along a direction than its
//! radius in that direction. The support value `h(n) = √(l² (n·e1)² + s² (n·e2)²)` is the exact
//! reach of an elliptic disc along `n`, and because a cylinder is its axis ⊕ its disc,
//! `dist ≥ |c2 − c1| − h1(n) − h2(n)` holds for any two cylinders whose axes' closest points are
//! `c1`, `c2` (the vector `c2 − c1` separates the two segments). Each link polytope lies inside
//! its cylinder, so the bound is also a lower bound on the polytope distance.

use crate::geometry::segment;
use crate::Vec3;

/// Semi-axes of the least-area ellipse enclosing a rectangle with half-sides `a`, `b` (eq. 1-4).
///
/// Minimising `A = π l s` subject to `a²/l² + b²/s² = 1` (the rectangle's corner on the
/// ellipse) with a Lagrange multiplier gives `a²/l² = b²/s² = ½`, i.e. `l = √2 a`, `s = √2 b`:
/// the corner splits the constraint evenly between the two axes.
pub fn least_area_ellipse(a: f64, b: f64) -> (f64, f64) {
    let k = std::f64::consts::SQRT_2;
    (k * a, k * b)
}

/// The paper's "maximum model error" of an elliptic cylinder: how far the long semi-axis reaches
/// past the rectangle it encloses, `l − a`.
pub fn max_model_error(a: f64, l: f64) -> f64 {
    l - a
}

/// An elliptic cylinder: the principal axis segment `p0 → p1` swept by an elliptic disc with unit
/// axes `e1`, `e2` (both perpendicular to the segment) and semi-axes `l ≥ s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipticCylinder {
    /// Start of the principal axis.
    pub p0: Vec3,
    /// End of the principal axis.
    pub p1: Vec3,
    /// Unit direction of the long semi-axis.
    pub e1: Vec3,
    /// Unit direction of the short semi-axis.
    pub e2: Vec3,
    /// Long semi-axis (m).
    pub l: f64,
    /// Short semi-axis (m).
    pub s: f64,
}

/// A sphere (the wrist + gripper model): the degenerate case whose axis is a single point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (m).
    pub radius: f64,
}

/// A coarse link model, in whichever frame its fields are expressed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coarse {
    /// Elliptic cylinder around a segment.
    Cylinder(EllipticCylinder),
    /// Sphere around a point.
    Sphere(Sphere),
}

impl Coarse {
    /// The principal axis as a segment (a point repeated for a sphere).
    #[inline]
    pub fn axis(&self) -> (Vec3, Vec3) {
        match self {
            Coarse::Cylinder(c) => (c.p0, c.p1),
            Coarse::Sphere(s) => (s.center, s.center),
        }
    }

    /// Support value of the cross-section along unit `n`: how far the surface reaches from the
    /// axis in direction `n`. Symmetric in `n`.
    #[inline]
    pub fn reach(&self, n: &Vec3) -> f64 {
        match self {
            Coarse::Cylinder(c) => {
                let u = c.l * n.dot(&c.e1);
                let v = c.s * n.dot(&c.e2);
                (u * u + v * v).sqrt()
            }
            Coarse::Sphere(s) => s.radius,
        }
    }

    /// The largest reach in any direction (the long semi-axis, or the radius).
    #[inline]
    pub fn max_reach(&self) -> f64 {
        match self {
            Coarse::Cylinder(c) => c.l.max(c.s),
            Coarse::Sphere(s) => s.radius,
        }
    }

    /// Whether `p` lies in this model grown by `tol ≥ 0` (used to verify fitted models).
    ///
    /// Assumes the struct's invariants: `e1`, `e2` unit, orthogonal to each other and to the
    /// segment (a zero-length segment is a flat disc with normal `e1 × e2`). A point is accepted
    /// when its coordinate along the axis is within `tol` of the segment and its cross-section
    /// coordinates are inside the ellipse with semi-axes `l + tol`, `s + tol`; that ellipse lies
    /// inside the disc's `tol`-neighbourhood (its support `|(l+t)n₁, (s+t)n₂|` is at most
    /// `|(l n₁, s n₂)| + t` by the triangle inequality), so an accepted point is within `√2·tol`
    /// of the model and `tol = 0` is the exact membership test. NaN is never inside.
    pub fn contains(&self, p: &Vec3, tol: f64) -> bool {
        let tol = if tol > 0.0 { tol } else { 0.0 };
        match self {
            Coarse::Sphere(s) => scaled_norm(&(p - s.center)) <= s.radius + tol,
            Coarse::Cylinder(c) => {
                let d = c.p1 - c.p0;
                let len = scaled_norm(&d);
                let u = if len > 0.0 {
                    d / len
                } else {
                    c.e1.cross(&c.e2)
                };
                let r = p - c.p0;
                let a = r.dot(&u);
                if !(a >= -tol && a <= len + tol) {
                    return false;
                }
                let q = r - u * a.clamp(0.0, len);
                let (x, y) = (q.dot(&c.e1), q.dot(&c.e2));
                let (l, s) = (c.l + tol, c.s + tol);
                if l > 0.0 && s > 0.0 {
                    let (xl, ys) = (x / l, y / s);
                    xl * xl + ys * ys <= 1.0
                } else if l > 0.0 {
                    y == 0.0 && x.abs() <= l
                } else if s > 0.0 {
                    x == 0.0 && y.abs() <= s
                } else {
                    x == 0.0 && y == 0.0
                }
            }
        }
    }

    /// This model moved by the rigid transform `x ↦ R x + o`.
    #[inline]
    pub fn transformed(&self, r: &crate::Mat3, o: &Vec3) -> Coarse {
        match self {
            Coarse::Cylinder(c) => Coarse::Cylinder(EllipticCylinder {
                p0: r * c.p0 + o,
                p1: r * c.p1 + o,
                e1: r * c.e1,
                e2: r * c.e2,
                l: c.l,
                s: c.s,
            }),
            Coarse::Sphere(s) => Coarse::Sphere(Sphere {
                center: r * s.center + o,
                radius: s.radius,
            }),
        }
    }
}

/// `|v|` without overflow or underflow of the squares (coordinates up to `f64::MAX`).
#[inline]
fn scaled_norm(v: &Vec3) -> f64 {
    let m = v.amax();
    if m > 0.0 && m.is_finite() {
        (v / m).norm() * m
    } else {
        // 0, or non-finite (then the norm is ∞ or NaN either way).
        v.norm()
    }
}

/// Result of the coarse stage for one pair of models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseBound {
    /// Lower bound on the distance between the two solids (m); ≤ 0 when the axes come closer
    /// than the surfaces' reach, in which case the pair must be checked exactly.
    pub bound: f64,
    /// Closest point on the first axis.
    pub c1: Vec3,
    /// Closest point on the second axis.
    pub c2: Vec3,
}

/// Lower bound on the distance between two coarse models (both in the same frame).
///
/// When the axes meet (`|c2 − c1| = 0`) no direction is defined; the bound then falls back to
/// `−(max reach 1 + max reach 2)`, still a valid (if useless) lower bound, so the pair is checked.
#[inline(always)]
pub fn coarse_bound(m1: &Coarse, m2: &Coarse) -> CoarseBound {
    let (a0, a1) = m1.axis();
    let (b0, b1) = m2.axis();
    let sc = segment::closest_points(&a0, &a1, &b0, &b1);
    CoarseBound {
        bound: bound_from_axes(m1, m2, &(sc.c2 - sc.c1), sc.distance_sq),
        c1: sc.c1,
        c2: sc.c2,
    }
}

/// The second half of [`coarse_bound`], for callers that batch the closest points of many
/// pairs first: the bound from the vector `toward = c2 − c1` between the axes' closest points
/// and its squared length (the `distance_sq` of [`segment::closest_points`]). The same
/// operations as [`coarse_bound`], so the same bits.
#[inline(always)]
pub fn bound_from_axes(m1: &Coarse, m2: &Coarse, toward: &Vec3, distance_sq: f64) -> f64 {
    let dist = distance_sq.sqrt();
    if dist > 0.0 {
        match (m1, m2) {
            // Two spheres reach their radii in every direction: no direction to normalise.
            (Coarse::Sphere(s1), Coarse::Sphere(s2)) => dist - s1.radius - s2.radius,
            _ => {
                let n = toward / dist;
                dist - m1.reach(&n) - m2.reach(&n)
            }
        }
    } else {
        -(m1.max_reach() + m2.max_reach())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_area_rule_is_the_constrained_minimum() {
        // Independent check: scan the constraint curve a²/l² + b²/s² = 1 for the least area.
        let (a, b) = (0.16, 0.06);
        let (l, s) = least_area_ellipse(a, b);
        let mut best = (f64::INFINITY, 0.0);
        for i in 1..200_000 {
            let l_try = a * (1.0 + 2.0 * i as f64 / 200_000.0);
            let s_try = b / (1.0 - a * a / (l_try * l_try)).sqrt();
            let area = l_try * s_try;
            if area < best.0 {
                best = (area, l_try);
            }
        }
        assert!((best.1 - l).abs() < 1e-5, "{} vs {}", best.1, l);
        assert!((a * a / (l * l) + b * b / (s * s) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn reach_matches_sampled_ellipse() {
        let c = Coarse::Cylinder(EllipticCylinder {
            p0: Vec3::zeros(),
            p1: Vec3::z(),
            e1: Vec3::x(),
            e2: Vec3::y(),
            l: 0.3,
            s: 0.1,
        });
        for k in 0..64 {
            let phi = k as f64 * 0.1;
            let n = Vec3::new(phi.cos(), phi.sin() * 0.8, 0.6 * phi.sin()).normalize();
            let sampled = (0..20_000)
                .map(|i| {
                    let t = i as f64 * std::f64::consts::TAU / 20_000.0;
                    n.dot(&Vec3::new(0.3 * t.cos(), 0.1 * t.sin(), 0.0))
                })
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((c.reach(&n) - sampled).abs() < 1e-6);
        }
    }
}
