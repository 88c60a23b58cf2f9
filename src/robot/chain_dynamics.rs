// TEMP (not committed)
use crate::robot::chain::{Chain, ChainFrames};
pub fn inverse_effective_mass(_c: &Chain, _f: &ChainFrames, _w: &[f64], _s: &mut [f64]) -> f64 {
    f64::INFINITY
}
