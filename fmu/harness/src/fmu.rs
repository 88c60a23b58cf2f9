//! The guard as an FMU: `fmu/DualArmGuard.fmu` loaded through the `fmi` crate as an FMI 2.0
//! co-simulation slave, put in the loop through [`GuardBackend`].
//!
//! Value references are looked up by name in the FMU's own `modelDescription.xml`, as any
//! importer would, so the harness also checks that the packaged XML names what the binary does.

use crate::{GuardBackend, GuardSample};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use std::path::Path;

/// Names of the inputs, in the order `step` sets them: q1, dq1, q2, dq2.
fn input_names() -> Vec<String> {
    ["arm1.q", "arm1.dq", "arm2.q", "arm2.dq"]
        .iter()
        .flat_map(|s| (1..=6).map(move |j| format!("{s}[{j}]")))
        .collect()
}

/// Names of the Real outputs read after each step: dtau1, dtau2, distance, force.
fn real_output_names() -> Vec<String> {
    let mut v: Vec<String> = ["arm1.dtau", "arm2.dtau"]
        .iter()
        .flat_map(|s| (1..=6).map(move |j| format!("{s}[{j}]")))
        .collect();
    v.extend(["distance".into(), "force".into()]);
    v
}

/// A loaded FMU instance. Fields drop in order: the instance (and its library handle) before
/// the import, whose temporary directory holds the unpacked binary.
pub struct FmuGuard {
    instance: InstanceCS,
    import: Fmi2Import,
    inputs: Vec<u32>,
    reals: Vec<u32>,
    links: [u32; 2],
    collision: u32,
    parameters: Vec<(u32, f64)>,
    started: bool,
}

fn fmi_err(what: &str) -> impl Fn(fmi::fmi2::Fmi2Error) -> String + '_ {
    move |e| format!("{what}: {e}")
}

impl FmuGuard {
    /// Loads the FMU at `path` and instantiates it; `parameters` (name, value) are applied when
    /// the first step initializes the instance.
    pub fn load(path: &Path, parameters: &[(&str, f64)]) -> Result<Self, String> {
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let md = import.model_description();
        let vr = |name: &str| {
            md.model_variable_by_name(name)
                .map(|v| v.value_reference)
                .map_err(|e| format!("{}: no variable {name}: {e}", path.display()))
        };
        let inputs = input_names()
            .iter()
            .map(|n| vr(n))
            .collect::<Result<_, _>>()?;
        let reals = real_output_names()
            .iter()
            .map(|n| vr(n))
            .collect::<Result<_, _>>()?;
        let links = [vr("link1")?, vr("link2")?];
        let collision = vr("collision")?;
        let parameters = parameters
            .iter()
            .map(|(n, x)| Ok((vr(n)?, *x)))
            .collect::<Result<_, String>>()?;
        let instance = import
            .instantiate_cs("dual-arm-guard", false, false)
            .map_err(|e| format!("fmi2Instantiate: {e}"))?;
        Ok(Self {
            instance,
            import,
            inputs,
            reals,
            links,
            collision,
            parameters,
            started: false,
        })
    }

    /// The parsed `modelDescription.xml` of the loaded FMU.
    pub fn model_description(&self) -> &fmi::fmi2::schema::Fmi2ModelDescription {
        self.import.model_description()
    }

    /// Initialization at the first sample's time, with the parameters given to `load`.
    fn start(&mut self, t: f64) -> Result<(), String> {
        let i = &mut self.instance;
        i.setup_experiment(None, t, None)
            .map_err(fmi_err("fmi2SetupExperiment"))?;
        i.enter_initialization_mode()
            .map_err(fmi_err("fmi2EnterInitializationMode"))?;
        let (vrs, vals): (Vec<u32>, Vec<f64>) = self.parameters.iter().copied().unzip();
        i.set_real(&vrs, &vals)
            .map_err(fmi_err("fmi2SetReal (parameters)"))?;
        i.exit_initialization_mode()
            .map_err(fmi_err("fmi2ExitInitializationMode"))?;
        self.started = true;
        Ok(())
    }
}

impl GuardBackend for FmuGuard {
    /// Sets the inputs for `t`, runs `fmi2DoStep(t, dt)` and reads the outputs: the guard's
    /// response to these inputs (the FMU is a sampled system, see its documentation).
    fn step(
        &mut self,
        t: f64,
        dt: f64,
        q1: &[f64; 6],
        dq1: &[f64; 6],
        q2: &[f64; 6],
        dq2: &[f64; 6],
    ) -> Result<GuardSample, String> {
        if !self.started {
            self.start(t)?;
        }
        let u: Vec<f64> = [q1, dq1, q2, dq2].into_iter().flatten().copied().collect();
        let i = &mut self.instance;
        i.set_real(&self.inputs, &u)
            .map_err(fmi_err("fmi2SetReal"))?;
        i.do_step(t, dt, true).map_err(fmi_err("fmi2DoStep"))?;
        let mut r = vec![0.0; self.reals.len()];
        i.get_real(&self.reals, &mut r)
            .map_err(fmi_err("fmi2GetReal"))?;
        let mut links = [0; 2];
        i.get_integer(&self.links, &mut links)
            .map_err(fmi_err("fmi2GetInteger"))?;
        let mut collision = [0];
        i.get_boolean(&[self.collision], &mut collision)
            .map_err(fmi_err("fmi2GetBoolean"))?;
        let mut s = GuardSample {
            distance: r[12],
            force: r[13],
            link1: u8::try_from(links[0]).map_err(|e| format!("link1: {e}"))?,
            link2: u8::try_from(links[1]).map_err(|e| format!("link2: {e}"))?,
            collision: collision[0] != 0,
            ..GuardSample::default()
        };
        s.dtau1.copy_from_slice(&r[0..6]);
        s.dtau2.copy_from_slice(&r[6..12]);
        Ok(s)
    }
}
