//! Robot models: PUMA 560 kinematics (standard DH, Corke's convention) and rigid-body dynamics.

pub mod dynamics;
pub mod puma560;

pub use puma560::{BasePose, Frames};
