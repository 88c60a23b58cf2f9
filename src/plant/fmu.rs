//! The plant FMU `Puma560Arm`: one PUMA 560 arm in closed loop with its tracking controller
//! ([`TrackedArm`]) as an FMI 2.0 co-simulation model behind the crate's FMI glue
//! ([`crate::fmi`]), shipped in the same binary as the guard and told apart by its GUID.
//!
//! [`ROWS`] is the variable table, the one source of the value references, of
//! `modelDescription/Puma560Arm.xml` and of the GUID. Value references are consecutive from 0
//! in row order:
//!
//! * input `dtau[1..6]`: the torque correction (the guard's `arm1.dtau` or `arm2.dtau`), held
//!   over each communication step;
//! * outputs `q`, `dq` (the state at the communication point) and `qd` (the plan there);
//! * fixed parameters: the plan (`q0`, the initial and held pose; per joint
//!   `plan.profile` 0 = hold `q0`, 1 = ramp, 2 = quintic, from `plan.from` to `plan.to` between
//!   `plan.start` and `plan.end`, times from the start of the experiment), the controller's
//!   `kp`, `kd`, the drives' `friction`, `apply_dtau` (false: the correction is ignored, as in
//!   the harness's unguarded runs) and the integration step `dt`.
//!
//! `fmi2DoStep(t, h)` integrates `h / dt` steps (`h` must be a whole number of them) with the
//! controller sampled at every one, exactly as the co-simulation harness steps an arm, so an
//! SSP of two of these and the guard reproduces the harness's runs. In initialization mode the
//! outputs are the initial state from the parameters set so far (`q0`, at rest, the plan at
//! the start).

use super::arm::{ArmConfig, TrackedArm};
use super::controller::TrackingGains;
use super::dynamics::Puma560Plant;
use super::plan::{JointMotion, Plan, Profile};
use crate::fmi::description::{self, Array, ModelInfo, Scalar};
use crate::fmi::instance::{Bools, BoolsIn, Core, Model};
use crate::fmi::registry::{Registration, Request};
use crate::fmi::state::Phase;
use crate::fmi::{Causality, Kind, Refusal, Variability, Variables};
use crate::robot::puma560::DOF;
use std::any::Any;
use std::sync::OnceLock;

/// The model identifier (and model name) of the plant FMU.
pub const MODEL_IDENTIFIER: &str = "Puma560Arm";

/// What a row of the table is to the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Torque correction input (N·m).
    Dtau,
    /// Joint angles (rad).
    Q,
    /// Joint velocities (rad/s).
    Dq,
    /// Planned joint angles (rad).
    Qd,
    /// Initial and held pose (rad).
    Q0,
    /// Controller stiffness.
    Kp,
    /// Controller damping.
    Kd,
    /// Per joint: 0 hold, 1 ramp, 2 quintic.
    Profile,
    /// Motion start angle.
    From,
    /// Motion end angle.
    To,
    /// Motion start time.
    Start,
    /// Motion end time.
    End,
    /// Drive friction on.
    Friction,
    /// Correction applied.
    Apply,
    /// Integration step.
    Dt,
}

/// One row: a scalar or a joint vector of 6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Name (joint vectors: `name[1]` … `name[6]` in FMI 2.0).
    pub name: &'static str,
    /// What it is.
    pub role: Role,
    /// 6 (per joint) or 1.
    pub len: u32,
    /// Type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Unit.
    pub unit: Option<&'static str>,
    /// Start value (inputs and parameters), every element.
    pub start: Option<f64>,
    /// Smallest allowed value.
    pub min: Option<f64>,
    /// Largest allowed value.
    pub max: Option<f64>,
    /// Description (joint vectors get ", joint i" appended).
    pub description: &'static str,
}

const JOINTS: u32 = DOF as u32;

const PARAM: Row = Row {
    name: "",
    role: Role::Q0,
    len: JOINTS,
    kind: Kind::Real,
    causality: Causality::Parameter,
    unit: Some("rad"),
    start: Some(0.0),
    min: None,
    max: None,
    description: "",
};

const OUT: Row = Row {
    causality: Causality::Output,
    start: None,
    ..PARAM
};

/// The table, in value-reference order. Later additions go at the end so that no VR moves.
pub const ROWS: [Row; 15] = [
    Row {
        name: "dtau",
        role: Role::Dtau,
        causality: Causality::Input,
        unit: Some("N.m"),
        description: "Joint torque correction added to the commanded torque (the guard's arm1.dtau or arm2.dtau), held over the communication step",
        ..PARAM
    },
    Row {
        name: "q",
        role: Role::Q,
        description: "Joint angle",
        ..OUT
    },
    Row {
        name: "dq",
        role: Role::Dq,
        unit: Some("rad/s"),
        description: "Joint velocity",
        ..OUT
    },
    Row {
        name: "qd",
        role: Role::Qd,
        description: "Planned joint angle at the communication point",
        ..OUT
    },
    Row {
        name: "q0",
        role: Role::Q0,
        description: "Initial joint angle, held by joints without a motion",
        ..PARAM
    },
    Row {
        name: "kp",
        role: Role::Kp,
        unit: Some("N.m/rad"),
        start: Some(100.0),
        min: Some(0.0),
        description: "Tracking controller stiffness (N.m/rad): tau_cmd = g(q) + kp (qd - q) + kd (dqd - dq)",
        ..PARAM
    },
    Row {
        name: "kd",
        role: Role::Kd,
        unit: Some("N.m.s/rad"),
        start: Some(20.0),
        min: Some(0.0),
        description: "Tracking controller damping (N.m.s/rad)",
        ..PARAM
    },
    Row {
        name: "plan.profile",
        role: Role::Profile,
        kind: Kind::Integer,
        unit: None,
        min: Some(0.0),
        max: Some(2.0),
        description: "Planned motion: 0 = none (hold q0), 1 = ramp (constant velocity), 2 = quintic (zero velocity and acceleration at both ends)",
        ..PARAM
    },
    Row {
        name: "plan.from",
        role: Role::From,
        description: "Planned motion's start angle, held before plan.start",
        ..PARAM
    },
    Row {
        name: "plan.to",
        role: Role::To,
        description: "Planned motion's end angle, held after plan.end",
        ..PARAM
    },
    Row {
        name: "plan.start",
        role: Role::Start,
        unit: Some("s"),
        description: "Planned motion's start time, from the start of the experiment",
        ..PARAM
    },
    Row {
        name: "plan.end",
        role: Role::End,
        unit: Some("s"),
        start: Some(1.0),
        description: "Planned motion's end time (> plan.start), from the start of the experiment",
        ..PARAM
    },
    Row {
        name: "friction",
        role: Role::Friction,
        len: 1,
        kind: Kind::Boolean,
        unit: None,
        description: "Whether the plant includes the drives' viscous and Coulomb joint friction",
        ..PARAM
    },
    Row {
        name: "apply_dtau",
        role: Role::Apply,
        len: 1,
        kind: Kind::Boolean,
        unit: None,
        start: Some(1.0),
        description: "Whether dtau is added to the commanded torque (false: it is ignored, the guard only measures)",
        ..PARAM
    },
    Row {
        name: "dt",
        role: Role::Dt,
        len: 1,
        unit: Some("s"),
        start: Some(1e-3),
        min: Some(1e-6),
        description: "Integration step and controller sample period; the communication step must be a whole number of them",
        ..PARAM
    },
];

/// The first value reference of each row.
const fn first_vrs() -> [u32; ROWS.len()] {
    let mut out = [0; ROWS.len()];
    let mut i = 1;
    while i < ROWS.len() {
        out[i] = out[i - 1] + ROWS[i - 1].len;
        i += 1;
    }
    out
}

const FIRST: [u32; ROWS.len()] = first_vrs();

/// Number of scalar variables.
pub const VARIABLE_COUNT: usize = (FIRST[ROWS.len() - 1] + ROWS[ROWS.len() - 1].len) as usize;

/// The first value reference of the row of `role`.
pub const fn vr(role: Role) -> u32 {
    let mut i = 0;
    while i < ROWS.len() {
        if ROWS[i].role as u8 == role as u8 {
            return FIRST[i];
        }
        i += 1;
    }
    panic!("every role has a row")
}

fn row_of(vr: u32) -> Option<(usize, &'static Row)> {
    let i = FIRST.iter().rposition(|&f| f <= vr)?;
    let r = &ROWS[i];
    (vr < FIRST[i] + r.len).then_some((i, r))
}

fn variability(r: &Row) -> Variability {
    match (r.causality, r.kind) {
        (Causality::Parameter, _) => Variability::Fixed,
        (_, Kind::Real) => Variability::Continuous,
        _ => Variability::Discrete,
    }
}

/// The plant FMU's variables, as the XML writers and the glue read them (built once).
pub fn variables() -> &'static Variables {
    static VARS: OnceLock<Variables> = OnceLock::new();
    VARS.get_or_init(|| {
        let mut arrays = Vec::with_capacity(ROWS.len());
        let mut scalars = Vec::with_capacity(VARIABLE_COUNT);
        for (i, r) in ROWS.iter().enumerate() {
            let display_unit = description::display_unit(r.unit);
            arrays.push(Array {
                name: r.name.to_string(),
                vr: FIRST[i],
                len: r.len,
                dimensioned: r.len > 1,
                kind: r.kind,
                causality: r.causality,
                variability: variability(r),
                description: r.description.to_string(),
                unit: r.unit,
                display_unit,
                start: r.start,
                min: r.min,
                max: r.max,
            });
            for e in 0..r.len {
                let (name, description) = if r.len > 1 {
                    (
                        format!("{}[{}]", r.name, e + 1),
                        format!("{}, joint {}", r.description, e + 1),
                    )
                } else {
                    (r.name.to_string(), r.description.to_string())
                };
                scalars.push(Scalar {
                    name,
                    vr: FIRST[i] + e,
                    array: i,
                    description,
                    unit: r.unit,
                    display_unit,
                });
            }
        }
        Variables::new(arrays, scalars).expect("the plant's table is consecutive from VR 0")
    })
}

/// The GUID: a hash of the model's name and every attribute of every variable, so the binary
/// refuses a `modelDescription.xml` of another table.
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| {
        description::token_of(&format!(
            "{MODEL_IDENTIFIER};fmi2;plant;{}",
            description::canon(variables())
        ))
    })
}

/// The model's one-line description (the XML's `description`).
pub const DESCRIPTION: &str = "One PUMA 560 arm (rigid-body dynamics, motor inertia, optional \
     drive friction) with its joint-space tracking controller on a planned motion; input: a \
     joint torque correction such as the DualArmGuard FMU's";

/// `DefaultExperiment`: the paper's 20 s scenarios at the guard's 1 kHz.
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 20.0, 1e-3);

/// The plant FMU's `modelDescription.xml`.
pub fn model_description() -> String {
    crate::fmi2::model_description::xml_of_model(&ModelInfo {
        model_name: MODEL_IDENTIFIER,
        model_identifier: MODEL_IDENTIFIER.to_string(),
        description: DESCRIPTION,
        token: guid(),
        generated_from: "src/plant/fmu.rs".to_string(),
        variables: variables(),
        default_experiment: DEFAULT_EXPERIMENT,
        generation_date: None,
    })
}

/// The registration of the plant in the glue's registry.
pub const PLANT: Registration = Registration {
    name: "PUMA 560 arm with tracking controller (Puma560Arm)",
    instantiate,
};

fn instantiate(req: &Request<'_>) -> Option<Result<Box<dyn Model>, String>> {
    (req.token == guid()).then(|| Ok(Box::new(PlantModel::new()) as Box<dyn Model>))
}

/// One plant instance: every variable's value (booleans and integers as numbers, by VR) and,
/// once initialized, the arm.
pub struct PlantModel {
    values: [f64; VARIABLE_COUNT],
    arm: Option<TrackedArm<Puma560Plant>>,
}

/// A saved state: the values, the arm's step count and state, the core's phase and time.
#[derive(Debug, Clone, PartialEq)]
struct Snapshot {
    phase: Phase,
    time: f64,
    values: [f64; VARIABLE_COUNT],
    arm: Option<(u64, [f64; DOF], [f64; DOF])>,
}

const Q: usize = vr(Role::Q) as usize;
const DQ: usize = vr(Role::Dq) as usize;
const QD: usize = vr(Role::Qd) as usize;
const DTAU: usize = vr(Role::Dtau) as usize;

impl Default for PlantModel {
    fn default() -> Self {
        Self::new()
    }
}

impl PlantModel {
    /// An instance with every variable at its start value, not yet initialized.
    pub fn new() -> Self {
        let mut values = [0.0; VARIABLE_COUNT];
        for (i, r) in ROWS.iter().enumerate() {
            for e in 0..r.len {
                values[(FIRST[i] + e) as usize] = r.start.unwrap_or(0.0);
            }
        }
        let mut m = Self { values, arm: None };
        m.preview_outputs();
        m
    }

    fn joints(&self, role: Role) -> [f64; DOF] {
        let v = vr(role) as usize;
        std::array::from_fn(|j| self.values[v + j])
    }

    fn flag(&self, role: Role) -> bool {
        self.values[vr(role) as usize] != 0.0
    }

    /// The arm's configuration from the parameters, or why they do not make one.
    pub fn config(&self) -> Result<ArmConfig, String> {
        let (profile, from, to) = (
            self.joints(Role::Profile),
            self.joints(Role::From),
            self.joints(Role::To),
        );
        let (start, end) = (self.joints(Role::Start), self.joints(Role::End));
        let mut motions = Vec::new();
        for j in 0..DOF {
            let profile = match profile[j] as i32 {
                0 => continue,
                1 => Profile::Ramp,
                _ => Profile::Quintic,
            };
            motions.push(JointMotion {
                joint: j,
                from: from[j],
                to: to[j],
                start: start[j],
                end: end[j],
                profile,
            });
        }
        Ok(ArmConfig {
            plan: Plan::new(self.joints(Role::Q0).to_vec(), motions)?,
            gains: TrackingGains {
                kp: self.joints(Role::Kp).to_vec(),
                kd: self.joints(Role::Kd).to_vec(),
            },
            dt: self.values[vr(Role::Dt) as usize],
            apply_correction: self.flag(Role::Apply),
        })
    }

    /// Outputs before initialization ends: `q0` at rest, and the plan at the start where the
    /// parameters make one (else `q0`).
    fn preview_outputs(&mut self) {
        let q0 = self.joints(Role::Q0);
        let mut qd = q0;
        let mut dqd = [0.0; DOF];
        if let Ok(c) = self.config() {
            c.plan.eval_into(0.0, &mut qd, &mut dqd);
        }
        self.values[Q..Q + DOF].copy_from_slice(&q0);
        self.values[DQ..DQ + DOF].fill(0.0);
        self.values[QD..QD + DOF].copy_from_slice(&qd);
    }

    fn write_outputs(&mut self) {
        if let Some(arm) = &self.arm {
            self.values[Q..Q + DOF].copy_from_slice(arm.q());
            self.values[DQ..DQ + DOF].copy_from_slice(arm.dq());
            self.values[QD..QD + DOF].copy_from_slice(arm.planned_q());
        }
    }

    fn resolve(core: &Core, f: &str, vr: u32, kind: Kind) -> Result<&'static Row, Refusal> {
        let name = || {
            variables()
                .scalars()
                .get(vr as usize)
                .map_or(String::new(), |s| format!(" ({})", s.name))
        };
        match row_of(vr) {
            None => Err(Refusal::error(format!("{f}: unknown value reference {vr}"))),
            Some((_, r)) if r.kind != kind => Err(Refusal::error(format!(
                "{f}: value reference {vr}{} is a {}, not a {}",
                name(),
                core.version.type_name(r.kind),
                core.version.type_name(kind)
            ))),
            Some((_, r)) => Ok(r),
        }
    }

    fn get(&self, core: &Core, f: &str, vrs: &[u32], kind: Kind) -> Result<(), Refusal> {
        for &v in vrs {
            Self::resolve(core, f, v, kind)?;
        }
        Ok(())
    }

    /// Checks that every `(vr, value)` may be set now, then sets them all.
    fn set(
        &mut self,
        core: &Core,
        f: &str,
        vrs: &[u32],
        value: impl Fn(usize) -> f64,
        kind: Kind,
    ) -> Result<(), Refusal> {
        let before_init = matches!(core.phase, Phase::Instantiated | Phase::InitializationMode);
        for (i, &v) in vrs.iter().enumerate() {
            let r = Self::resolve(core, f, v, kind)?;
            let name = &variables().scalars()[v as usize].name;
            let x = value(i);
            match r.causality {
                Causality::Output => {
                    return Err(Refusal::error(format!("{f}: {name} is an output")))
                }
                Causality::Parameter if !before_init => {
                    return Err(Refusal::error(format!(
                        "{f}: {name} is a fixed parameter: set it before {}",
                        core.version.exit_initialization()
                    )))
                }
                _ => {}
            }
            if !x.is_finite() {
                return Err(Refusal::error(format!("{f}: {name} = {x} is not finite")));
            }
            if r.min.is_some_and(|m| x < m) || r.max.is_some_and(|m| x > m) {
                return Err(Refusal::error(format!(
                    "{f}: {name} = {x} is outside [{}, {}]",
                    r.min.unwrap_or(f64::NEG_INFINITY),
                    r.max.unwrap_or(f64::INFINITY)
                )));
            }
        }
        for (i, &v) in vrs.iter().enumerate() {
            self.values[v as usize] = value(i);
        }
        if self.arm.is_none() {
            self.preview_outputs();
        }
        Ok(())
    }

    fn snapshot_of(&self, core: &Core) -> Snapshot {
        Snapshot {
            phase: core.phase,
            time: core.time,
            values: self.values,
            arm: self.arm.as_ref().map(|a| {
                let (mut q, mut dq) = ([0.0; DOF], [0.0; DOF]);
                q.copy_from_slice(a.q());
                dq.copy_from_slice(a.dq());
                (a.steps(), q, dq)
            }),
        }
    }
}

/// Serialized state: tag, format version, GUID, phase, time, values, the arm, FNV-1a checksum.
const TAG: &[u8; 8] = b"DAGPLNT1";
const FORMAT: u32 = 1;

fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn serial_size() -> usize {
    TAG.len() + 4 + guid().len() + 2 + 8 + 8 * VARIABLE_COUNT + 1 + 8 + 16 * DOF + 8
}

impl Model for PlantModel {
    fn variables(&self) -> &Variables {
        variables()
    }

    fn token(&self) -> &str {
        guid()
    }

    fn reset(&mut self, _core: &mut Core) {
        *self = Self::new();
    }

    fn enter_initialization(&mut self, _core: &mut Core) {
        self.preview_outputs();
    }

    fn exit_initialization(&mut self, core: &mut Core) -> Result<(), Refusal> {
        let f = core.version.exit_initialization();
        let arm = self
            .config()
            .and_then(|c| TrackedArm::new(Puma560Plant::new(self.flag(Role::Friction)), c))
            .map_err(|e| Refusal::error(format!("{f}: the parameters make no arm: {e}")))?;
        self.arm = Some(arm);
        self.write_outputs();
        Ok(())
    }

    fn do_step(&mut self, core: &mut Core, f: &str, t: f64, h: f64) -> Result<(), Refusal> {
        let Some(arm) = self.arm.as_mut() else {
            return Err(Refusal::error(format!(
                "{f}: the instance is not initialized"
            )));
        };
        let dtau: [f64; DOF] = std::array::from_fn(|j| self.values[DTAU + j]);
        arm.step(h, &dtau)
            .map_err(|e| Refusal::error(format!("{f}: at t = {t} s: {e}")))?;
        self.write_outputs();
        core.time = t + h;
        Ok(())
    }

    fn get_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<(), Refusal> {
        self.get(core, f, vrs, Kind::Real)?;
        for (o, &v) in out.iter_mut().zip(vrs) {
            *o = self.values[v as usize];
        }
        Ok(())
    }

    fn get_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [i32],
    ) -> Result<(), Refusal> {
        self.get(core, f, vrs, Kind::Integer)?;
        for (o, &v) in out.iter_mut().zip(vrs) {
            *o = self.values[v as usize] as i32;
        }
        Ok(())
    }

    fn get_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        mut out: Bools<'_>,
    ) -> Result<(), Refusal> {
        self.get(core, f, vrs, Kind::Boolean)?;
        for (i, &v) in vrs.iter().enumerate() {
            out.set(i, self.values[v as usize] != 0.0);
        }
        Ok(())
    }

    fn set_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[f64],
    ) -> Result<(), Refusal> {
        self.set(core, f, vrs, |i| vals[i], Kind::Real)
    }

    fn set_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[i32],
    ) -> Result<(), Refusal> {
        self.set(core, f, vrs, |i| f64::from(vals[i]), Kind::Integer)
    }

    fn set_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: BoolsIn<'_>,
    ) -> Result<(), Refusal> {
        self.set(
            core,
            f,
            vrs,
            |i| f64::from(u8::from(vals.get(i))),
            Kind::Boolean,
        )
    }

    fn snapshot(&mut self, core: &Core) -> Box<dyn Any> {
        Box::new(self.snapshot_of(core))
    }

    fn restore(&mut self, core: &mut Core, f: &str, state: &dyn Any) -> Result<(), Refusal> {
        let s = state
            .downcast_ref::<Snapshot>()
            .ok_or_else(|| Refusal::error(format!("{f}: the state is not a Puma560Arm state")))?;
        let arm = match s.arm {
            None => None,
            Some((steps, q, dq)) => {
                let probe = Self {
                    values: s.values,
                    arm: None,
                };
                let arm = probe
                    .config()
                    .and_then(|c| TrackedArm::new(Puma560Plant::new(probe.flag(Role::Friction)), c))
                    .and_then(|mut a| a.set_state(steps, &q, &dq).map(|()| a))
                    .map_err(|e| Refusal::error(format!("{f}: the state: {e}")))?;
                Some(arm)
            }
        };
        self.values = s.values;
        self.arm = arm;
        core.phase = s.phase;
        core.time = s.time;
        Ok(())
    }

    fn serialize(&self, _core: &Core, f: &str, state: &dyn Any) -> Result<Vec<u8>, Refusal> {
        let s = state
            .downcast_ref::<Snapshot>()
            .ok_or_else(|| Refusal::error(format!("{f}: the state is not a Puma560Arm state")))?;
        let mut b = Vec::with_capacity(serial_size());
        b.extend_from_slice(TAG);
        b.extend_from_slice(&FORMAT.to_le_bytes());
        b.extend_from_slice(guid().as_bytes());
        b.extend_from_slice(&s.phase.bit().to_le_bytes());
        b.extend_from_slice(&s.time.to_le_bytes());
        for v in &s.values {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let (has, steps, q, dq) = match s.arm {
            Some((steps, q, dq)) => (1u8, steps, q, dq),
            None => (0u8, 0, [0.0; DOF], [0.0; DOF]),
        };
        b.push(has);
        b.extend_from_slice(&steps.to_le_bytes());
        for v in q.iter().chain(&dq) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let sum = fnv1a64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        Ok(b)
    }

    fn deserialize(&self, _core: &Core, f: &str, bytes: &[u8]) -> Result<Box<dyn Any>, Refusal> {
        let bad = |why: &str| Refusal::error(format!("{f}: not a Puma560Arm state: {why}"));
        if bytes.len() != serial_size() {
            return Err(bad(&format!(
                "{} bytes, {} expected",
                bytes.len(),
                serial_size()
            )));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a64(body).to_le_bytes() != sum {
            return Err(bad("checksum mismatch"));
        }
        let mut at = 0;
        let mut take = |n: usize| {
            let s = &body[at..at + n];
            at += n;
            s
        };
        if take(TAG.len()) != TAG {
            return Err(bad("wrong tag"));
        }
        if take(4) != FORMAT.to_le_bytes() {
            return Err(bad("another format version"));
        }
        if take(guid().len()) != guid().as_bytes() {
            return Err(bad("another GUID"));
        }
        let f64_at = |s: &[u8]| f64::from_le_bytes(s.try_into().expect("8 bytes"));
        let phase = Phase::from_bit(u16::from_le_bytes(take(2).try_into().expect("2 bytes")))
            .ok_or_else(|| bad("unknown state"))?;
        let time = f64_at(take(8));
        let mut values = [0.0; VARIABLE_COUNT];
        for v in &mut values {
            *v = f64_at(take(8));
        }
        let has = take(1)[0];
        let steps = u64::from_le_bytes(take(8).try_into().expect("8 bytes"));
        let q: [f64; DOF] = std::array::from_fn(|_| 0.0);
        let (mut q, mut dq) = (q, q);
        for x in q.iter_mut().chain(dq.iter_mut()) {
            *x = f64_at(take(8));
        }
        if !(time.is_finite() && values.iter().chain(&q).chain(&dq).all(|x| x.is_finite())) {
            return Err(bad("non-finite values"));
        }
        let arm = match has {
            0 => None,
            1 => Some((steps, q, dq)),
            _ => return Err(bad("corrupt arm flag")),
        };
        Ok(Box::new(Snapshot {
            phase,
            time,
            values,
            arm,
        }))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

#[cfg(test)]
mod tests {
    //! The plant FMU through the exported FMI 2.0 functions (the same binary as the guard's),
    //! against the [`TrackedArm`] it wraps.

    use super::*;
    use crate::fmi2::functions::*;
    use crate::fmi2::types::*;
    use std::ffi::CString;

    #[test]
    fn committed_model_description_matches_the_table() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/modelDescription/Puma560Arm.xml"
        );
        let committed = std::fs::read_to_string(path).expect("modelDescription/ is committed");
        assert!(
            committed == model_description(),
            "modelDescription/Puma560Arm.xml differs from the plant's table: run `cargo fmu`"
        );
    }

    #[test]
    fn value_references_are_consecutive_and_named_once() {
        let s = variables().scalars();
        assert_eq!(s.len(), VARIABLE_COUNT);
        assert_eq!(VARIABLE_COUNT, 6 * 12 + 3);
        let mut names: Vec<&str> = s.iter().map(|v| v.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), VARIABLE_COUNT);
        assert_eq!(vr(Role::Dtau), 0);
        assert_eq!(variables().scalars()[vr(Role::Dt) as usize].name, "dt");
        assert_ne!(guid(), crate::fmi2::variables::guid());
    }

    /// An instance made through `fmi2Instantiate` with the plant's GUID, no logger.
    struct Slave(fmi2Component);

    impl Drop for Slave {
        fn drop(&mut self) {
            unsafe { fmi2FreeInstance(self.0) }
        }
    }

    const CALLBACKS: fmi2CallbackFunctions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };

    impl Slave {
        fn new() -> Self {
            let (name, guid) = (CString::new("arm").unwrap(), CString::new(guid()).unwrap());
            let c = unsafe {
                fmi2Instantiate(
                    name.as_ptr(),
                    FMI2_CO_SIMULATION,
                    guid.as_ptr(),
                    std::ptr::null(),
                    &CALLBACKS,
                    FMI2_FALSE,
                    FMI2_FALSE,
                )
            };
            assert!(!c.is_null(), "the plant's GUID instantiates");
            let s = Slave(c);
            assert_eq!(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }, OK);
            assert_eq!(unsafe { fmi2EnterInitializationMode(c) }, OK);
            s
        }
        fn set_real(&self, vrs: &[u32], v: &[f64]) -> fmi2Status {
            unsafe { fmi2SetReal(self.0, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
        }
        fn set_integer(&self, vrs: &[u32], v: &[i32]) -> fmi2Status {
            unsafe { fmi2SetInteger(self.0, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
        }
        fn get_real(&self, vrs: &[u32]) -> Vec<f64> {
            let mut out = vec![f64::NAN; vrs.len()];
            let s = unsafe { fmi2GetReal(self.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
            assert_eq!(s, OK);
            out
        }
        fn state(&self) -> Vec<f64> {
            let vrs: Vec<u32> = (vr(Role::Q)..vr(Role::Qd) + 6).collect();
            self.get_real(&vrs)
        }
        fn exit(&self) -> fmi2Status {
            unsafe { fmi2ExitInitializationMode(self.0) }
        }
        fn step(&self, t: f64, h: f64) -> fmi2Status {
            unsafe { fmi2DoStep(self.0, t, h, FMI2_TRUE) }
        }
    }

    const OK: fmi2Status = fmi2Status::fmi2OK;
    const ERROR: fmi2Status = fmi2Status::fmi2Error;

    fn joints(role: Role) -> Vec<u32> {
        (vr(role)..vr(role) + 6).collect()
    }

    /// Joint 1 ramps from 0 to 90° over 2 s; the others hold `Q0`; the paper's gains.
    const Q0: [f64; 6] = [0.0, 0.3, -3.0, 0.1, 0.2, 0.0];
    const KP: [f64; 6] = [100.0, 150.0, 40.0, 12.0, 11.0, 12.0];
    const KD: [f64; 6] = [28.0, 36.0, 8.0, 2.1, 1.9, 2.1];

    fn configure(s: &Slave) {
        assert_eq!(s.set_real(&joints(Role::Q0), &Q0), OK);
        assert_eq!(s.set_real(&joints(Role::Kp), &KP), OK);
        assert_eq!(s.set_real(&joints(Role::Kd), &KD), OK);
        assert_eq!(s.set_integer(&[vr(Role::Profile)], &[1]), OK);
        let m = [vr(Role::From), vr(Role::To), vr(Role::Start), vr(Role::End)];
        assert_eq!(s.set_real(&m, &[0.0, 1.5, 0.0, 2.0]), OK);
    }

    fn reference() -> TrackedArm<Puma560Plant> {
        let plan = Plan::new(
            Q0.to_vec(),
            vec![JointMotion {
                joint: 0,
                from: 0.0,
                to: 1.5,
                start: 0.0,
                end: 2.0,
                profile: Profile::Ramp,
            }],
        )
        .unwrap();
        let config = ArmConfig {
            plan,
            gains: TrackingGains {
                kp: KP.to_vec(),
                kd: KD.to_vec(),
            },
            dt: 1e-3,
            apply_correction: true,
        };
        TrackedArm::new(Puma560Plant::new(false), config).unwrap()
    }

    #[test]
    fn the_fmu_steps_exactly_as_the_arm_it_wraps() {
        let s = Slave::new();
        configure(&s);
        // Initialization mode shows the start: q0 at rest.
        assert_eq!(s.get_real(&joints(Role::Q)), Q0);
        assert_eq!(s.exit(), OK);
        let mut arm = reference();
        let h = 4e-3;
        for k in 0..500 {
            let dtau: Vec<f64> = (0..6).map(|j| ((k + j) as f64 * 0.37).sin()).collect();
            assert_eq!(s.set_real(&joints(Role::Dtau), &dtau), OK);
            assert_eq!(s.step(k as f64 * h, h), OK);
            arm.step(h, &dtau).unwrap();
            let got = s.state();
            assert_eq!(&got[..6], arm.q(), "step {k}");
            assert_eq!(&got[6..12], arm.dq(), "step {k}");
            assert_eq!(&got[12..], arm.planned_q(), "step {k}");
        }
        // The plan ends at 2 s: the arm has followed it (the disturbance aside).
        assert!((arm.q()[0] - 1.5).abs() < 0.05, "{:?}", arm.q());
    }

    #[test]
    fn refused_calls_return_error_and_change_nothing() {
        let s = Slave::new();
        configure(&s);
        // An output, a wrong type, an unknown VR, a non-finite value, a bound.
        assert_eq!(s.set_real(&[vr(Role::Q)], &[1.0]), ERROR);
        let s = Slave::new();
        assert_eq!(s.set_real(&[vr(Role::Profile)], &[1.0]), ERROR);
        let s = Slave::new();
        assert_eq!(s.set_real(&[VARIABLE_COUNT as u32], &[1.0]), ERROR);
        let s = Slave::new();
        assert_eq!(s.set_real(&joints(Role::Q0)[..2], &[0.1, f64::NAN]), ERROR);
        let s = Slave::new();
        assert_eq!(s.set_integer(&[vr(Role::Profile)], &[3]), ERROR);
        assert_eq!(s.set_real(&[vr(Role::Kp)], &[-1.0]), ERROR);
        // A motion ending before it starts makes no arm.
        let s = Slave::new();
        configure(&s);
        assert_eq!(s.set_real(&[vr(Role::End)], &[-1.0]), OK);
        assert_eq!(s.exit(), ERROR);
        // After initialization: parameters are fixed, steps must be whole integration steps.
        let s = Slave::new();
        configure(&s);
        assert_eq!(s.exit(), OK);
        assert_eq!(s.set_real(&[vr(Role::Kp)], &[1.0]), ERROR);
        let s = Slave::new();
        configure(&s);
        assert_eq!(s.exit(), OK);
        let before = s.state();
        assert_eq!(s.step(0.0, 1.5e-3), ERROR);
        assert_eq!(s.state(), before);
        let s = Slave::new();
        configure(&s);
        assert_eq!(s.exit(), OK);
        assert_eq!(s.set_real(&[vr(Role::Dtau)], &[f64::INFINITY]), ERROR);
    }

    #[test]
    fn a_serialized_state_replays_the_run_and_others_are_refused() {
        let s = Slave::new();
        configure(&s);
        assert_eq!(s.exit(), OK);
        let h = 1e-3;
        for k in 0..300 {
            assert_eq!(s.step(k as f64 * h, h), OK);
        }
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(s.0, &mut state) }, OK);
        let mut size = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(s.0, state, &mut size) },
            OK
        );
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(s.0, state, bytes.as_mut_ptr(), size) },
            OK
        );
        let run = |s: &Slave| {
            for k in 300..600 {
                assert_eq!(s.step(k as f64 * h, h), OK);
            }
            s.state()
        };
        let first = run(&s);
        // A fresh instance restored from the bytes continues identically.
        let t = Slave::new();
        let mut back: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi2DeSerializeFMUstate(t.0, bytes.as_ptr(), size, &mut back) },
            OK
        );
        assert_eq!(unsafe { fmi2SetFMUstate(t.0, back) }, OK);
        assert_eq!(run(&t), first);
        // Every corrupted byte is refused.
        for i in 0..size {
            let mut bad = bytes.clone();
            bad[i] ^= 0x10;
            let mut out: fmi2FMUstate = std::ptr::null_mut();
            let u = Slave::new();
            assert_eq!(
                unsafe { fmi2DeSerializeFMUstate(u.0, bad.as_ptr(), size, &mut out) },
                ERROR,
                "byte {i}"
            );
        }
        unsafe {
            fmi2FreeFMUstate(s.0, &mut state);
            fmi2FreeFMUstate(t.0, &mut back);
        }
    }
}
