//! One FMU instance: the variable values, the guard's model and workspace, the FMI state and
//! FMU-state snapshots. Speaks safe Rust; [`super::functions`] turns C calls into these
//! methods and their [`Refusal`]s into statuses and log lines.

use super::logging::{Cat, Logger};
use super::state_machine::Phase;
use super::types::fmi2Status;
use super::variables::{
    lookup, name_of, Causality, Kind, Role, Signal, DEFAULT_CONFIG, SIGNALS, VARIABLE_COUNT,
};
use crate::guard::{self, Data, DistanceMode, GuardConfig, ImpedanceState, Model, Output};

/// Why a call was not carried out: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// `fmi2Discard` or `fmi2Error`.
    pub status: fmi2Status,
    /// Why, naming the variable or argument at fault.
    pub message: String,
}

impl Refusal {
    /// An `fmi2Error` refusal.
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: fmi2Status::fmi2Error,
            message: message.into(),
        }
    }

    /// An `fmi2Discard` refusal.
    pub fn discard(message: impl Into<String>) -> Self {
        Self {
            status: fmi2Status::fmi2Discard,
            message: message.into(),
        }
    }
}

/// The value of every variable, indexed by value reference; only the array of a variable's
/// [`Kind`] is meaningful for it. Plain data, so a snapshot is a copy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Values {
    /// Real variables.
    pub real: [f64; VARIABLE_COUNT],
    /// Integer variables.
    pub integer: [i32; VARIABLE_COUNT],
    /// Boolean variables.
    pub boolean: [bool; VARIABLE_COUNT],
}

impl Values {
    /// Start values from the table; outputs 0 / false until first computed.
    pub fn start() -> Self {
        let mut v = Self {
            real: [0.0; VARIABLE_COUNT],
            integer: [0; VARIABLE_COUNT],
            boolean: [false; VARIABLE_COUNT],
        };
        for s in &SIGNALS {
            let start = s.start.unwrap_or(0.0);
            for vr in s.vr as usize..(s.vr + s.len) as usize {
                match s.kind {
                    Kind::Real => v.real[vr] = start,
                    Kind::Integer => v.integer[vr] = start as i32,
                    Kind::Boolean => v.boolean[vr] = start != 0.0,
                }
            }
        }
        v
    }

    fn signal(role: Role) -> &'static Signal {
        SIGNALS
            .iter()
            .find(|s| s.role == role)
            .expect("every role has a signal in the table")
    }

    fn reals(&self, role: Role) -> &[f64] {
        let s = Self::signal(role);
        &self.real[s.vr as usize..(s.vr + s.len) as usize]
    }

    fn real(&self, role: Role) -> f64 {
        self.real[Self::signal(role).vr as usize]
    }

    fn set_reals(&mut self, role: Role, v: &[f64]) {
        let s = Self::signal(role);
        self.real[s.vr as usize..(s.vr + s.len) as usize].copy_from_slice(v);
    }

    /// The guard configuration the parameters describe (everything else at the defaults).
    pub fn config(&self) -> GuardConfig {
        let mut c = DEFAULT_CONFIG;
        c.gains.k1 = self.real(Role::K1);
        c.gains.k2 = self.real(Role::K2);
        c.gains.k3 = self.real(Role::K3);
        c.d0 = self.real(Role::D0);
        c.force_cap = self.real(Role::ForceCap);
        c.ddf_time_constant = self.real(Role::DdfTimeConstant);
        c.mass_ratio_limit = self.real(Role::MassRatioLimit);
        c.base2.position = [
            self.real(Role::Base2X),
            self.real(Role::Base2Y),
            self.real(Role::Base2Z),
        ];
        c.base2.yaw = self.real(Role::Base2Yaw);
        c.mode = match self.integer[Self::signal(Role::DistanceMode).vr as usize] {
            1 => DistanceMode::AllPairs,
            _ => DistanceMode::Hierarchical,
        };
        c
    }

    fn write_outputs(&mut self, o: &Output) {
        self.set_reals(Role::Dtau1, &o.dtau1);
        self.set_reals(Role::Dtau2, &o.dtau2);
        self.set_reals(Role::Distance, &[o.distance]);
        self.set_reals(Role::P1, &o.p1);
        self.set_reals(Role::P2, &o.p2);
        self.set_reals(Role::Force, &[o.repulsion.force]);
        self.set_reals(Role::DampingScale, &[o.repulsion.damping_scale]);
        self.set_reals(Role::InertiaScale, &[o.repulsion.inertia_scale]);
        self.integer[Self::signal(Role::BlendedPairs).vr as usize] = o.blended_pairs as i32;
        self.integer[Self::signal(Role::Link1).vr as usize] = o.link1 as i32;
        self.integer[Self::signal(Role::Link2).vr as usize] = o.link2 as i32;
        self.integer[Self::signal(Role::GjkCalls).vr as usize] =
            o.gjk_calls.min(i32::MAX as u32) as i32;
        self.boolean[Self::signal(Role::Collision).vr as usize] = o.collision;
        self.boolean[Self::signal(Role::LimitWarning).vr as usize] = o.limit_warning;
    }

    fn flag(&self, role: Role) -> bool {
        self.boolean[Self::signal(role).vr as usize]
    }
}

/// The guard's immutable model and workspace, built when initialization ends.
struct Guard {
    model: Model,
    data: Data,
}

impl Guard {
    fn new(config: GuardConfig) -> Result<Self, Refusal> {
        let model =
            Model::new(config).map_err(|e| Refusal::error(format!("parameters rejected: {e}")))?;
        let data = Data::new(&model);
        Ok(Self { model, data })
    }

    /// One guard step on the current inputs. With `commit` false the impedance memory is
    /// restored afterwards: initialization shows the response to the start inputs without
    /// counting it as a sample, so the first `fmi2DoStep` matches the Rust API's first step.
    fn step(&mut self, v: &Values, dt: f64, commit: bool) -> Result<Output, Refusal> {
        let kept = self.data.impedance;
        let out = guard::step(
            &self.model,
            &mut self.data,
            dt,
            v.reals(Role::Q1),
            v.reals(Role::Dq1),
            v.reals(Role::Q2),
            v.reals(Role::Dq2),
        )
        .map_err(|e| Refusal::error(format!("guard step refused: {e}")))?;
        if !commit {
            self.data.impedance = kept;
        }
        Ok(out)
    }
}

/// The step size of the uncommitted initialization step: the default experiment's. With an
/// unprimed impedance memory (as at initialization) only the bound on the damper term depends
/// on it (`mass_ratio_limit`), and the master has not said its step yet.
pub const INIT_DT: f64 = super::model_description::DEFAULT_EXPERIMENT.2;

/// A saved FMU state (`fmi2FMUstate` points to one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    magic: u64,
    phase: Phase,
    time: f64,
    values: Values,
    impedance: ImpedanceState,
    dirty: bool,
}

/// Marks a live [`Snapshot`], so a stale or foreign `fmi2FMUstate` pointer is caught in the
/// common cases (a freed or never-filled one) instead of being read as state.
const SNAPSHOT_MAGIC: u64 = u64::from_le_bytes(*b"DAGfmu2s");

/// Prefix of a serialized state (checks that the bytes came from this FMU and table).
const SERIAL_MAGIC: &[u8; 8] = b"DAGFMU2\x01";

/// One FMU instance.
pub struct Instance {
    /// The master's logger for this instance.
    pub log: Logger,
    /// State of the standard's state machine.
    pub phase: Phase,
    /// Current communication point.
    pub time: f64,
    values: Values,
    guard: Option<Guard>,
    /// Inputs or parameters changed since the outputs were last computed in initialization.
    dirty: bool,
}

impl Instance {
    /// A freshly instantiated instance.
    pub fn new(log: Logger) -> Self {
        Self {
            log,
            phase: Phase::Instantiated,
            time: 0.0,
            values: Values::start(),
            guard: None,
            dirty: true,
        }
    }

    /// The values, for reading in tests and the entry layer.
    pub fn values(&self) -> &Values {
        &self.values
    }

    /// `fmi2Reset`: back to the state after instantiation (debug-logging settings kept).
    pub fn reset(&mut self) {
        self.phase = Phase::Instantiated;
        self.time = 0.0;
        self.values = Values::start();
        self.guard = None;
        self.dirty = true;
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), Refusal> {
        if !start_time.is_finite() {
            return Err(Refusal::error(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        self.time = start_time;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) {
        self.phase = Phase::InitializationMode;
        self.dirty = true;
    }

    /// `fmi2ExitInitializationMode`: applies the parameters and computes the initial outputs.
    pub fn exit_initialization(&mut self) -> Result<(), Refusal> {
        let mut g = Guard::new(self.values.config())?;
        let out = g.step(&self.values, INIT_DT, false)?;
        self.values.write_outputs(&out);
        self.guard = Some(g);
        self.dirty = false;
        self.phase = Phase::StepComplete;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) {
        self.phase = Phase::Terminated;
    }

    /// Before a read in initialization mode: outputs for the inputs and parameters set so far
    /// (the `InitialUnknowns`). Elsewhere outputs change only in `fmi2DoStep`.
    fn refresh_initial_outputs(&mut self) -> Result<(), Refusal> {
        if self.phase != Phase::InitializationMode || !self.dirty {
            return Ok(());
        }
        let out = Guard::new(self.values.config())?.step(&self.values, INIT_DT, false)?;
        self.values.write_outputs(&out);
        self.dirty = false;
        Ok(())
    }

    fn resolve(vr: u32, kind: Kind, function: &str) -> Result<(&'static Signal, usize), Refusal> {
        let (s, _) = lookup(vr)
            .ok_or_else(|| Refusal::error(format!("{function}: unknown value reference {vr}")))?;
        if s.kind != kind {
            return Err(Refusal::error(format!(
                "{function}: value reference {vr} is {} of type {}, not {}",
                name_of(vr),
                s.kind.name(),
                kind.name()
            )));
        }
        Ok((s, vr as usize))
    }

    /// Reads variables of `kind` into `out` through `read`; all-or-nothing.
    fn get<T: Copy>(
        &mut self,
        kind: Kind,
        function: &str,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Values, usize) -> T,
    ) -> Result<(), Refusal> {
        for &vr in vrs {
            Self::resolve(vr, kind, function)?;
        }
        self.refresh_initial_outputs()?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = read(&self.values, vr as usize);
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Refusal> {
        self.get(Kind::Real, "fmi2GetReal", vrs, out, |v, i| v.real[i])
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Refusal> {
        self.get(Kind::Integer, "fmi2GetInteger", vrs, out, |v, i| {
            v.integer[i]
        })
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Refusal> {
        self.get(Kind::Boolean, "fmi2GetBoolean", vrs, out, |v, i| {
            v.boolean[i]
        })
    }

    /// Whether the variable of `s` may be set now.
    fn check_settable(&self, s: &Signal, vr: u32, function: &str) -> Result<(), Refusal> {
        match s.causality {
            Causality::Input => Ok(()),
            Causality::Output => Err(Refusal::error(format!(
                "{function}: {} (value reference {vr}) is an output and cannot be set",
                name_of(vr)
            ))),
            Causality::Parameter => match self.phase {
                Phase::Instantiated | Phase::InitializationMode => Ok(()),
                _ => Err(Refusal::error(format!(
                    "{function}: {} (value reference {vr}) is a fixed parameter: it can only be \
                     set before fmi2ExitInitializationMode",
                    name_of(vr)
                ))),
            },
        }
    }

    /// `fmi2SetReal`: all-or-nothing; a non-finite value is refused, naming the variable.
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), Refusal> {
        const F: &str = "fmi2SetReal";
        for (&vr, &x) in vrs.iter().zip(vals) {
            let (s, _) = Self::resolve(vr, Kind::Real, F)?;
            self.check_settable(s, vr, F)?;
            if !x.is_finite() {
                return Err(Refusal::error(format!(
                    "{F}: {} (value reference {vr}) = {x} is not a finite number; nothing was set \
                     and the outputs keep their last values",
                    name_of(vr)
                )));
            }
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            self.values.real[vr as usize] = x;
        }
        self.dirty = true;
        Ok(())
    }

    /// `fmi2SetInteger`: all-or-nothing; values outside `[min, max]` are refused.
    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> Result<(), Refusal> {
        const F: &str = "fmi2SetInteger";
        for (&vr, &x) in vrs.iter().zip(vals) {
            let (s, _) = Self::resolve(vr, Kind::Integer, F)?;
            self.check_settable(s, vr, F)?;
            let x = f64::from(x);
            if s.min.is_some_and(|m| x < m) || s.max.is_some_and(|m| x > m) {
                return Err(Refusal::error(format!(
                    "{F}: {} (value reference {vr}) = {x} is outside [{}, {}]",
                    name_of(vr),
                    s.min.unwrap_or(f64::NEG_INFINITY),
                    s.max.unwrap_or(f64::INFINITY)
                )));
            }
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            self.values.integer[vr as usize] = x;
        }
        self.dirty = true;
        Ok(())
    }

    /// `fmi2SetBoolean`: every Boolean is an output, so any value reference is refused.
    pub fn set_boolean(&mut self, vrs: &[u32]) -> Result<(), Refusal> {
        const F: &str = "fmi2SetBoolean";
        for &vr in vrs {
            let (s, _) = Self::resolve(vr, Kind::Boolean, F)?;
            self.check_settable(s, vr, F)?;
        }
        Ok(())
    }

    /// `fmi2DoStep`: the guard's response to the inputs set for `t`, over `h`; the outputs it
    /// writes are read at `t + h`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Refusal> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Refusal::error(format!(
                "fmi2DoStep: communicationStepSize = {h} must be finite and > 0"
            )));
        }
        // Relative slack for masters that accumulate time differently from `t + h`.
        if !t.is_finite() || (t - self.time).abs() > 1e-9 * self.time.abs().max(1.0) {
            return Err(Refusal::error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t} but the instance is at {}",
                self.time
            )));
        }
        let g = self
            .guard
            .as_mut()
            .ok_or_else(|| Refusal::error("fmi2DoStep: no guard (initialization not completed)"))?;
        let out = g.step(&self.values, h, true)?;
        let (was_colliding, was_limit) = (
            self.values.flag(Role::Collision),
            self.values.flag(Role::LimitWarning),
        );
        self.values.write_outputs(&out);
        self.time = t + h;
        // Formatting allocates: only build event messages somebody will receive.
        let events = self.log.wants(fmi2Status::fmi2OK, Cat::Events);
        if events && out.collision != was_colliding {
            let what = if out.collision { "begins" } else { "ends" };
            self.log.log(
                fmi2Status::fmi2OK,
                Cat::Events,
                &format!(
                    "t = {t}: contact {what} (links {} and {})",
                    out.link1, out.link2
                ),
            );
        }
        if events && out.limit_warning != was_limit {
            let what = if out.limit_warning {
                "beyond"
            } else {
                "back within"
            };
            self.log.log(
                fmi2Status::fmi2OK,
                Cat::Events,
                &format!(
                    "t = {t}: joints {what} their limits (arm 1 mask {:#08b}, arm 2 mask {:#08b})",
                    out.limit_mask1, out.limit_mask2
                ),
            );
        }
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase: self.phase,
            time: self.time,
            values: self.values,
            impedance: self
                .guard
                .as_ref()
                .map_or_else(ImpedanceState::default, |g| g.data.impedance),
            dirty: self.dirty,
        }
    }

    /// Whether `s` looks like a live snapshot.
    pub fn is_snapshot(s: &Snapshot) -> bool {
        s.magic == SNAPSHOT_MAGIC
    }

    /// Marks `s` dead before it is freed.
    pub fn kill_snapshot(s: &mut Snapshot) {
        s.magic = 0;
    }

    /// `fmi2SetFMUstate`: the instance as it was when `s` was taken, state-machine state
    /// included (the guard is rebuilt if `s` holds other parameters).
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), Refusal> {
        let initialized = !matches!(s.phase, Phase::Instantiated | Phase::InitializationMode);
        let guard = if initialized {
            let config = s.values.config();
            let mut g = match self.guard.take() {
                Some(g) if *g.model.config() == config => g,
                _ => Guard::new(config)?,
            };
            g.data.impedance = s.impedance;
            Some(g)
        } else {
            None
        };
        self.guard = guard;
        self.phase = s.phase;
        self.time = s.time;
        self.values = s.values;
        self.dirty = s.dirty;
        Ok(())
    }

    /// Size of [`Instance::serialize`]'s bytes.
    pub const SERIAL_SIZE: usize = SERIAL_MAGIC.len()
        + GUID_LEN
        + 2
        + 8
        + 1
        + VARIABLE_COUNT * (8 + 4 + 1)
        + ImpedanceState::BYTES;

    /// `fmi2SerializeFMUstate`: a portable little-endian encoding of `s`.
    pub fn serialize(s: &Snapshot) -> Vec<u8> {
        let mut b = Vec::with_capacity(Self::SERIAL_SIZE);
        b.extend_from_slice(SERIAL_MAGIC);
        b.extend_from_slice(guid_bytes().as_slice());
        b.extend_from_slice(&s.phase.bit().to_le_bytes());
        b.extend_from_slice(&s.time.to_le_bytes());
        b.push(s.dirty as u8);
        for x in &s.values.real {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for x in &s.values.integer {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend(s.values.boolean.iter().map(|&x| x as u8));
        b.extend_from_slice(&s.impedance.to_bytes());
        debug_assert_eq!(b.len(), Self::SERIAL_SIZE);
        b
    }

    /// `fmi2DeSerializeFMUstate`: decodes [`Instance::serialize`], refusing bytes of another
    /// size, FMU or variable table, and values no instance could hold.
    pub fn deserialize(b: &[u8]) -> Result<Snapshot, Refusal> {
        const F: &str = "fmi2DeSerializeFMUstate";
        if b.len() != Self::SERIAL_SIZE {
            return Err(Refusal::error(format!(
                "{F}: size = {} but a serialized state of this FMU has {} bytes",
                b.len(),
                Self::SERIAL_SIZE
            )));
        }
        let (head, rest) = b.split_at(SERIAL_MAGIC.len() + GUID_LEN);
        if head[..SERIAL_MAGIC.len()] != SERIAL_MAGIC[..]
            || head[SERIAL_MAGIC.len()..] != guid_bytes()[..]
        {
            return Err(Refusal::error(format!(
                "{F}: the bytes are not a state of this FMU (wrong header or GUID)"
            )));
        }
        let mut r = Reader(rest);
        let phase = Phase::from_bit(u16::from_le_bytes(r.take()))
            .ok_or_else(|| Refusal::error(format!("{F}: invalid state-machine state")))?;
        let time = f64::from_le_bytes(r.take());
        let dirty = r.take::<1>()[0];
        let mut values = Values::start();
        for x in &mut values.real {
            *x = f64::from_le_bytes(r.take());
        }
        for x in &mut values.integer {
            *x = i32::from_le_bytes(r.take());
        }
        let mut bools_ok = dirty <= 1;
        for x in &mut values.boolean {
            let v = r.take::<1>()[0];
            bools_ok &= v <= 1;
            *x = v == 1;
        }
        let impedance = ImpedanceState::from_bytes(r.0)
            .ok_or_else(|| Refusal::error(format!("{F}: invalid impedance state")))?;
        if !bools_ok || !time.is_finite() || values.real.iter().any(|x| !x.is_finite()) {
            return Err(Refusal::error(format!(
                "{F}: the bytes hold non-finite reals or invalid booleans"
            )));
        }
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase,
            time,
            values,
            impedance,
            dirty: dirty == 1,
        })
    }
}

const GUID_LEN: usize = 38;

fn guid_bytes() -> [u8; GUID_LEN] {
    let g = super::variables::guid();
    let mut b = [0u8; GUID_LEN];
    b.copy_from_slice(&g.as_bytes()[..GUID_LEN]);
    b
}

/// Reads fixed-size fields off the front of a byte slice whose length was checked already.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let (head, tail) = self.0.split_at(N);
        self.0 = tail;
        head.try_into().expect("split_at gave N bytes")
    }
}
