//! Closest points between two 3-D segments (closed form).
//!
//! The clamping scheme is Ericson's (Real-Time Collision Detection, §5.1.9): solve for the
//! closest points of the infinite lines, clamp `s`, recompute the optimal `t` for that `s`,
//! and if `t` has to be clamped recompute `s` for the clamped `t`. That sequence is exact for
//! segments because the squared distance is a convex quadratic in `(s, t)`.
//!
//! One deviation from the book: the line–line denominator `a·e − b²` is computed as
//! `|d1 × d2|²`. The book's form cancels catastrophically for near-parallel segments (it only
//! resolves `sin θ` to about `1e-8`), while the cross product resolves it to about `1e-16`,
//! so near-parallel pairs get a line parameter that is accurate instead of arbitrary.

use crate::Vec3;

/// Clamp to `[0, 1]`. `f64::clamp` with constant bounds cannot panic and passes NaN through,
/// which is what callers that validate their input expect.
#[inline(always)]
fn clamp01(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

/// Squared length (m²) below which a segment is treated as a point.
///
/// A segment this short moves the closest point by at most `1e-15` m, far below anything the
/// guard resolves, and the threshold keeps the divisions by `a` and `e` away from zero.
const DEGENERATE_LEN_SQ: f64 = 1e-30;

/// Closest points between segment `P = [p0, p1]` and segment `Q = [q0, q1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentClosest {
    /// Parameter on `P`, in `[0, 1]`: `c1 = p0 + s (p1 − p0)`.
    pub s: f64,
    /// Parameter on `Q`, in `[0, 1]`: `c2 = q0 + t (q1 − q0)`.
    pub t: f64,
    /// Closest point on `P`.
    pub c1: Vec3,
    /// Closest point on `Q`.
    pub c2: Vec3,
    /// Squared distance `|c1 − c2|²`.
    pub distance_sq: f64,
}

/// Closest points between segments `[p0, p1]` and `[q0, q1]`.
///
/// Handles crossing, parallel (any `s` on the overlap is a minimum; the one returned is
/// deterministic), and zero-length segments on either or both sides. No allocation, no
/// branches that depend on anything but the input, no panics; NaN input yields NaN output.
///
/// Always inlined: the coarse stage calls it 16 times a step, and out of line its ten-value
/// result goes through memory and its degenerate-segment branches cannot fold with the
/// caller's knowledge of which side is a sphere.
#[inline(always)]
pub fn closest_points(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> SegmentClosest {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);

    let (s, t) = if a <= DEGENERATE_LEN_SQ && e <= DEGENERATE_LEN_SQ {
        (0.0, 0.0)
    } else if a <= DEGENERATE_LEN_SQ {
        (0.0, clamp01(f / e))
    } else {
        let c = d1.dot(&r);
        if e <= DEGENERATE_LEN_SQ {
            (clamp01(-c / a), 0.0)
        } else {
            let b = d1.dot(&d2);
            let n = d1.cross(&d2);
            let denom = n.dot(&n);
            // Parallel lines: every s on the overlap is optimal, so s = 0 is as good as any
            // and the t/s re-clamping below lands on a true minimum.
            let s_line = if denom > 0.0 {
                // s of the line–line closest point, (q0 − p0) × d2 · n / |n|²: same value as
                // the book's (b f − c e) / denom but without its cancellation.
                clamp01((-r).cross(&d2).dot(&n) / denom)
            } else {
                0.0
            };
            let t_num = b * s_line + f;
            if t_num < 0.0 {
                (clamp01(-c / a), 0.0)
            } else if t_num > e {
                (clamp01((b - c) / a), 1.0)
            } else {
                (s_line, t_num / e)
            }
        }
    };

    let c1 = p0 + d1 * s;
    let c2 = q0 + d2 * t;
    let diff = c1 - c2;
    SegmentClosest {
        s,
        t,
        c1,
        c2,
        distance_sq: diff.dot(&diff),
    }
}
