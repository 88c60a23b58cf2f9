//! Robot models: PUMA 560 kinematics (standard DH, Corke's convention), its collision geometry,
//! and its rigid-body dynamics.

pub mod chain;
pub mod chain_dynamics;
pub mod dynamics;
pub mod links;
pub mod puma560;

pub use puma560::{BasePose, Frames};
