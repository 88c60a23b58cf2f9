//! A [`GuardBackend`] over the library's Rust API: the reference the FMU is compared with, and
//! what `cargo test` uses when no FMU has been built.

use crate::{GuardBackend, GuardSample};
use dual_arm_guard::guard::{self, Data, GuardConfig, Model};

/// The guard called in-process through [`guard::step`].
pub struct RustGuard {
    model: Model,
    data: Data,
}

impl RustGuard {
    /// A guard instance for `config`.
    pub fn new(config: &GuardConfig) -> Result<Self, String> {
        let model = Model::new(*config).map_err(|e| e.to_string())?;
        let data = Data::new(&model);
        Ok(Self { model, data })
    }
}

impl GuardBackend for RustGuard {
    fn step(
        &mut self,
        _t: f64,
        dt: f64,
        q1: &[f64; 6],
        dq1: &[f64; 6],
        q2: &[f64; 6],
        dq2: &[f64; 6],
    ) -> Result<GuardSample, String> {
        let out = guard::step(&self.model, &mut self.data, dt, q1, dq1, q2, dq2)
            .map_err(|e| e.to_string())?;
        Ok(GuardSample {
            dtau1: out.dtau1,
            dtau2: out.dtau2,
            distance: out.distance,
            link1: out.link1,
            link2: out.link2,
            force: out.repulsion.force,
            collision: out.collision,
        })
    }
}
