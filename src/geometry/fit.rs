// TEMP (not committed)
use crate::geometry::primitives::{Coarse, Sphere};
use crate::geometry::shape::Shape;
use crate::robot::chain::Pose;
pub fn coarse_model(shape: &Shape, origin: &Pose) -> Coarse {
    let pts = shape.sample_points(64);
    let c = origin.trans;
    let r = pts
        .iter()
        .map(|p| (origin.apply(p) - c).norm())
        .fold(0.0, f64::max)
        * 1.1
        + 1e-9;
    Coarse::Sphere(Sphere {
        center: c,
        radius: r,
    })
}
