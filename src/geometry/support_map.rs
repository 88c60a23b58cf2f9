//! Support maps: the only access GJK and EPA have to a convex set, and the brute-force
//! kernel for vertex lists (the guard's boxes and the reference polytopes).

use crate::Vec3;

/// The index a support map returns with a point that is not one of its indexed vertices (a
/// curved primitive's support point, or the origin for an empty vertex list). [`SupportMap::vertex`]
/// answers `None` for it, so a warm start holding it falls back to a cold start.
pub const NOT_A_VERTEX: usize = usize::MAX;

/// Support map of a convex set.
pub trait SupportMap {
    /// A point of the set farthest along `dir`, and an index identifying it (the vertex
    /// index for polytopes, [`NOT_A_VERTEX`] where the point is not a vertex). Need not be
    /// unique; must be deterministic.
    fn support(&self, dir: &Vec3) -> (Vec3, usize);

    /// The point with the given index, if the set has indexed vertices.
    ///
    /// Used only by [`distance_warm`](super::gjk::distance_warm) to rebuild the previous
    /// simplex; the default (`None`) makes warm starts fall back to the previous search
    /// direction.
    fn vertex(&self, index: usize) -> Option<Vec3> {
        let _ = index;
        None
    }
}

impl SupportMap for [Vec3] {
    /// Brute-force maximum over the vertices, first one on ties. An empty slice returns the
    /// origin with [`NOT_A_VERTEX`] (callers validate their polytopes beforehand).
    #[inline(always)]
    fn support(&self, dir: &Vec3) -> (Vec3, usize) {
        match argmax_dot(self, dir).and_then(|i| Some((*self.get(i)?, i))) {
            Some(found) => found,
            None => (Vec3::zeros(), NOT_A_VERTEX),
        }
    }

    #[inline]
    fn vertex(&self, index: usize) -> Option<Vec3> {
        self.get(index).copied()
    }
}

/// Vertices per block of [`argmax_dot`]: the guard's boxes are one block.
const BLOCK: usize = 8;

/// Index of the first vertex with the largest `v·dir`, `None` for an empty slice.
///
/// NaN products never win, except that a NaN at index 0 keeps index 0 (the first vertex is
/// taken before any comparison).
///
/// A running compare-and-select over the vertices is one long dependency chain. Instead, per
/// block of [`BLOCK`] vertices: the products into a small array (independent of each other),
/// their maximum over four interleaved accumulators, and only if it beats the best so far the
/// first index attaining it, from a bit mask. The maximum ignores NaN as the sequential loop
/// does (`d > m` is false for NaN), blocks are taken in order and must beat the best strictly,
/// and within a block the lowest index attaining the maximum wins: exactly the index of the
/// sequential first-maximum scan. The products are `x·dx + y·dy + z·dz` in nalgebra's order,
/// so they are the same bits as `v.dot(dir)`.
#[inline(always)]
fn argmax_dot(v: &[Vec3], dir: &Vec3) -> Option<usize> {
    let first = v.first()?;
    let d0 = first.dot(dir);
    if d0.is_nan() {
        // Nothing compares greater than a NaN best: the sequential scan keeps index 0.
        return Some(0);
    }
    let (mut best, mut best_dot) = (0, d0);
    if v.len() <= BLOCK {
        // Up to one block (the guard's boxes) a plain running maximum measured faster than
        // both the block's bookkeeping and two interleaved maxima.
        for (i, p) in v.iter().enumerate().skip(1) {
            let d = p.dot(dir);
            if d > best_dot {
                best_dot = d;
                best = i;
            }
        }
        return Some(best);
    }
    let (dx, dy, dz) = (dir.x, dir.y, dir.z);
    for (c, chunk) in v.chunks(BLOCK).enumerate() {
        // Padding with −∞ never wins: the best is at least −∞ already and must be beaten.
        let mut d = [f64::NEG_INFINITY; BLOCK];
        for (slot, p) in d.iter_mut().zip(chunk) {
            *slot = p.x * dx + p.y * dy + p.z * dz;
        }
        let mut m = [f64::NEG_INFINITY; 4];
        for (k, &x) in d.iter().enumerate() {
            let j = k % 4;
            m[j] = if x > m[j] { x } else { m[j] };
        }
        let m01 = if m[1] > m[0] { m[1] } else { m[0] };
        let m23 = if m[3] > m[2] { m[3] } else { m[2] };
        let mb = if m23 > m01 { m23 } else { m01 };
        if mb > best_dot {
            let mut mask = 0u32;
            for (k, &x) in d.iter().enumerate() {
                mask |= u32::from(x == mb) << k;
            }
            // mb is one of the block's products, so the mask is not empty.
            best = c * BLOCK + mask.trailing_zeros() as usize;
            best_dot = mb;
        }
    }
    Some(best)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The sequential first-maximum scan the blocked one must reproduce.
    fn reference(v: &[Vec3], dir: &Vec3) -> Option<usize> {
        let mut best = (0, v.first()?.dot(dir));
        for (i, p) in v.iter().enumerate().skip(1) {
            if p.dot(dir) > best.1 {
                best = (i, p.dot(dir));
            }
        }
        Some(best.0)
    }

    #[test]
    fn blocked_argmax_is_the_sequential_first_maximum() {
        let mut s = 99u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s >> 33
        };
        // Few distinct values, so ties are frequent; some NaN, infinite and signed zeros.
        let values = [
            -1.0,
            0.0,
            -0.0,
            1.0,
            2.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for n in 0..40 {
            for _ in 0..300 {
                let v: Vec<Vec3> = (0..n)
                    .map(|_| {
                        let mut c = || values[(next() % 8) as usize];
                        Vec3::new(c(), c(), c())
                    })
                    .collect();
                let dir = Vec3::new(
                    [1.0, 0.0, -1.0][(next() % 3) as usize],
                    [1.0, 0.5, 0.0][(next() % 3) as usize],
                    [0.25, 0.0, -2.0][(next() % 3) as usize],
                );
                assert_eq!(argmax_dot(&v, &dir), reference(&v, &dir), "{v:?} {dir:?}");
            }
        }
    }
}
