//! What the guard carries from one sample to the next to do less work, never to answer
//! differently: each pair's GJK end state, where its next query starts.
//!
//! At 1 kHz consecutive samples are nearly the same configuration, so the last simplex usually
//! passes GJK's optimality test at once. A cleared state is a cold start; the distance, the pair
//! and the torques do not depend on it beyond rounding, and since a warm start changes the last
//! bits, a saved FMU state carries it ([`encode`], [`decode`]) so that a restore replays a run
//! bit for bit.
//!
//! The last sample's pair order is not kept: the search takes pairs best first from a heap of
//! bounds built in linear time, so a start from the last order would save nothing measurable,
//! while the full re-sort it needed on a configuration far from the last one (a cell's 256
//! pairs out of order) was a third of the step.

use crate::geometry::gjk::WarmStart;
use crate::geometry::support_map::NOT_A_VERTEX;

/// Bytes of one pair's encoded warm start: simplex size, 4 + 4 vertex indices (`u32`), 4
/// barycentric weights and the last `ν` (`f64`), little-endian.
pub const WARM_START_BYTES: usize = 1 + 8 * 4 + 7 * 8;

/// Appends `w`'s encoding to `out`. A vertex index that does not fit 32 bits (none does on a
/// body the guard accepts; [`NOT_A_VERTEX`] marks a curved primitive's support point) is
/// written as `u32::MAX`, which decodes to [`NOT_A_VERTEX`].
pub fn encode(w: &WarmStart, out: &mut Vec<u8>) {
    out.push(w.len.min(4) as u8);
    for &i in w.a.iter().chain(&w.b) {
        out.extend_from_slice(&u32::try_from(i).unwrap_or(u32::MAX).to_le_bytes());
    }
    for x in w.lambda.iter().chain(&w.dir) {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// Decodes [`encode`]'s bytes; `None` for a wrong length, a simplex of more than 4 vertices or
/// non-finite numbers (no query could have left them).
pub fn decode(b: &[u8]) -> Option<WarmStart> {
    if b.len() != WARM_START_BYTES || b[0] > 4 {
        return None;
    }
    let mut w = WarmStart {
        len: b[0] as usize,
        ..WarmStart::default()
    };
    let index = |k: usize| -> Option<usize> {
        let v = u32::from_le_bytes(b.get(1 + 4 * k..5 + 4 * k)?.try_into().ok()?);
        Some(if v == u32::MAX {
            NOT_A_VERTEX
        } else {
            v as usize
        })
    };
    for k in 0..4 {
        w.a[k] = index(k)?;
        w.b[k] = index(4 + k)?;
    }
    let real = |k: usize| -> Option<f64> {
        let at = 33 + 8 * k;
        Some(f64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?)).filter(|x| x.is_finite())
    };
    for k in 0..4 {
        w.lambda[k] = real(k)?;
    }
    for k in 0..3 {
        w.dir[k] = real(4 + k)?;
    }
    Some(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_warm_start_round_trips_through_bytes() {
        let w = WarmStart {
            len: 3,
            a: [7, 0, 3, NOT_A_VERTEX],
            b: [1, 5, NOT_A_VERTEX, 0],
            lambda: [0.25, 0.5, 0.25, 0.0],
            dir: [1e-3, -2.5, 3.0e10],
        };
        let mut b = Vec::new();
        encode(&w, &mut b);
        assert_eq!(b.len(), WARM_START_BYTES);
        assert_eq!(decode(&b), Some(w));
        // What no query leaves is refused, not trusted.
        let mut bad = b.clone();
        bad[0] = 5;
        assert_eq!(decode(&bad), None);
        let mut nan = b.clone();
        nan[33..41].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(decode(&nan), None);
        assert_eq!(decode(&b[1..]), None);
    }
}
