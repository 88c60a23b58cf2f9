//! Co-simulation harness: two PUMA 560 arms integrated with their rigid-body dynamics, a
//! joint-space tracking controller, and the collision guard in the loop — loaded as the FMU
//! through the `fmi` crate, or called through the Rust API for comparison.
//!
//! The simulation only ever talks to the guard through [`GuardBackend`], so the FMU and the
//! Rust API are interchangeable: [`backend::create`] picks one for each run.

pub mod backend;
pub mod controller;
pub mod plot;
pub mod report;
pub mod rust_guard;
pub mod scenario;
pub mod sim;

/// A collision guard the simulation can put in the loop: the FMU or the Rust API.
pub trait GuardBackend {
    /// One sample: joint angles and velocities of both arms in, torque corrections out.
    fn step(
        &mut self,
        t: f64,
        dt: f64,
        q1: &[f64; 6],
        dq1: &[f64; 6],
        q2: &[f64; 6],
        dq2: &[f64; 6],
    ) -> Result<GuardSample, String>;
}

/// What the simulation reads back from the guard each sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardSample {
    /// Torque corrections of arm 1 (N·m).
    pub dtau1: [f64; 6],
    /// Torque corrections of arm 2 (N·m).
    pub dtau2: [f64; 6],
    /// Minimum distance (m).
    pub distance: f64,
    /// Link of arm 1 nearest arm 2.
    pub link1: u8,
    /// Link of arm 2 nearest arm 1.
    pub link2: u8,
    /// Repulsion magnitude (N).
    pub force: f64,
    /// Whether the arms touch.
    pub collision: bool,
}
pub mod fmu;
