//! The handle behind an `fmi2Component` / `fmi3Instance`: what every FMU's instance has (the
//! master's logger, the state, the time, the FMI version: [`Core`]) and the model behind it
//! ([`Model`]), plus the FMU-state handle ([`FmuState`]).

use super::description::Variables;
use super::logging::{Cat, Logger};
use super::state::Phase;
use super::{Refusal, Status, Version};
use std::any::Any;
use std::ffi::c_int;

/// What every instance has, whatever its model: the layers own it, the model reads it (the
/// state, for what may be set when; the logger, for its events) and advances the time.
pub struct Core {
    /// The master's logger for this instance.
    pub log: Logger,
    /// State of the standard's state machine.
    pub phase: Phase,
    /// Current communication point.
    pub time: f64,
    /// The version the instance was made through (the names in its messages).
    pub version: Version,
}

impl Core {
    /// A freshly instantiated instance's core.
    pub fn new(log: Logger, version: Version) -> Self {
        Self {
            log,
            phase: Phase::Instantiated,
            time: 0.0,
            version,
        }
    }

    /// A `logFmiCall` trace, formatted only when somebody receives it.
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.log.wants(Status::Ok, Cat::FmiCall) {
            self.log.log(Status::Ok, Cat::FmiCall, &message());
        }
    }
}

/// Booleans as the master's array holds them: FMI 2.0's `fmi2Boolean` (a C `int`) or FMI 3.0's
/// `fmi3Boolean` (a C `bool`, read as its byte so that a byte other than 0 or 1 from a master is
/// a value, not undefined behaviour). The model reads and writes them in place, without a
/// buffer.
pub enum Bools<'a> {
    /// `fmi2Boolean[]`: 0 is false, anything else true.
    Int(&'a mut [c_int]),
    /// `fmi3Boolean[]` as bytes: 0 is false, anything else true; written as 0 or 1.
    Bool(&'a mut [u8]),
}

impl Bools<'_> {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            Bools::Int(v) => v.len(),
            Bools::Bool(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Element `i` (false past the end).
    pub fn get(&self, i: usize) -> bool {
        match self {
            Bools::Int(v) => v.get(i).is_some_and(|&x| x != 0),
            Bools::Bool(v) => v.get(i).is_some_and(|&x| x != 0),
        }
    }

    /// Sets element `i` (ignored past the end); FMI 2.0 writes `fmi2True` = 1.
    pub fn set(&mut self, i: usize, x: bool) {
        match self {
            Bools::Int(v) => {
                if let Some(d) = v.get_mut(i) {
                    *d = c_int::from(x);
                }
            }
            Bools::Bool(v) => {
                if let Some(d) = v.get_mut(i) {
                    *d = u8::from(x);
                }
            }
        }
    }
}

/// Booleans the master gives, in its array's type (see [`Bools`]).
#[derive(Clone, Copy)]
pub enum BoolsIn<'a> {
    /// `fmi2Boolean[]`: 0 is false, anything else true.
    Int(&'a [c_int]),
    /// `fmi3Boolean[]` as bytes (see [`Bools`]).
    Bool(&'a [u8]),
}

impl BoolsIn<'_> {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            BoolsIn::Int(v) => v.len(),
            BoolsIn::Bool(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Element `i` (false past the end).
    pub fn get(&self, i: usize) -> bool {
        match self {
            BoolsIn::Int(v) => v.get(i).is_some_and(|&x| x != 0),
            BoolsIn::Bool(v) => v.get(i).is_some_and(|&x| x != 0),
        }
    }
}

/// A model behind an FMU: its variables by scalar value reference, initialization, the step,
/// reset and the FMU state. See the [module documentation of the glue](super) for how a model
/// plugs in. Every method that can refuse returns a [`Refusal`] naming the function (`f`, the
/// entry point's name) and the variable or argument at fault, and changes nothing when it
/// refuses.
pub trait Model {
    /// The variables (both versions' XML and the FMI 3.0 array layer read them).
    fn variables(&self) -> &Variables;

    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0) the instance was made for; serialized
    /// states carry it.
    fn token(&self) -> &str;

    /// Back to the state after instantiation (the layer has set the state and time).
    fn reset(&mut self, core: &mut Core);

    /// Initialization mode begins (the layer has set the state).
    fn enter_initialization(&mut self, core: &mut Core);

    /// Initialization mode ends: apply the parameters, compute the initial outputs. On `Ok` the
    /// layer moves to `StepComplete` / Step Mode.
    fn exit_initialization(&mut self, core: &mut Core) -> Result<(), Refusal>;

    /// One communication step from `t` (= `core.time`, checked) over `h` (> 0, checked); the
    /// model sets `core.time` to `t + h` when it succeeds.
    fn do_step(&mut self, core: &mut Core, f: &str, t: f64, h: f64) -> Result<(), Refusal>;

    /// Reals of scalar value references `vrs` into `out` (same length).
    fn get_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<(), Refusal>;

    /// Integers of `vrs` into `out`.
    fn get_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [i32],
    ) -> Result<(), Refusal>;

    /// Booleans of `vrs` into `out`.
    fn get_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: Bools<'_>,
    ) -> Result<(), Refusal>;

    /// Sets reals of `vrs` to `vals`, all or nothing.
    fn set_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[f64],
    ) -> Result<(), Refusal>;

    /// Sets integers.
    fn set_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[i32],
    ) -> Result<(), Refusal>;

    /// Sets booleans.
    fn set_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: BoolsIn<'_>,
    ) -> Result<(), Refusal>;

    /// A snapshot of everything a restore needs (the core's state and time included). Mutable
    /// so that a model can first compute what it computes lazily (the guard's pair slots).
    fn snapshot(&mut self, core: &Core) -> Box<dyn Any>;

    /// Restores `state` (one of this model type's snapshots, else refused), the core's state and
    /// time included.
    fn restore(&mut self, core: &mut Core, f: &str, state: &dyn Any) -> Result<(), Refusal>;

    /// The bytes of `state` (portable; carrying [`Model::token`]).
    fn serialize(&self, core: &Core, f: &str, state: &dyn Any) -> Result<Vec<u8>, Refusal>;

    /// A snapshot from [`Model::serialize`]'s bytes, refusing those of another FMU, version or
    /// with any byte corrupted.
    fn deserialize(&self, core: &Core, f: &str, bytes: &[u8]) -> Result<Box<dyn Any>, Refusal>;

    /// The model as `Any`, for the layers' tests and tools that know its type.
    fn as_any(&self) -> &dyn Any;
}

/// One FMU instance: the [`Core`] (reached through `Deref`) and its model.
pub struct Instance {
    core: Core,
    model: Box<dyn Model>,
    /// Scalar value references of the current FMI 3.0 call (reused, so a sample allocates
    /// nothing).
    scratch: Vec<u32>,
}

impl std::ops::Deref for Instance {
    type Target = Core;
    fn deref(&self) -> &Core {
        &self.core
    }
}

impl std::ops::DerefMut for Instance {
    fn deref_mut(&mut self) -> &mut Core {
        &mut self.core
    }
}

impl Instance {
    /// A freshly instantiated instance of `model`.
    pub fn new(log: Logger, version: Version, model: Box<dyn Model>) -> Self {
        let scratch = Vec::with_capacity(model.variables().scalars().len());
        Self {
            core: Core::new(log, version),
            model,
            scratch,
        }
    }

    /// The model.
    pub fn model(&self) -> &dyn Model {
        &*self.model
    }

    /// The model as `M`, if it is one.
    pub fn model_as<M: 'static>(&self) -> Option<&M> {
        self.model.as_any().downcast_ref()
    }

    /// The reusable buffer of scalar value references, emptied (an FMI 3.0 call expands its
    /// arrays into it, so a sample allocates nothing); give it back with
    /// [`Instance::put_scratch`].
    pub fn take_scratch(&mut self) -> Vec<u32> {
        let mut v = std::mem::take(&mut self.scratch);
        v.clear();
        v
    }

    /// Returns the buffer [`Instance::take_scratch`] gave.
    pub fn put_scratch(&mut self, v: Vec<u32>) {
        self.scratch = v;
    }

    /// The core and the model, for calling a model method.
    pub fn parts(&mut self) -> (&mut Core, &mut dyn Model) {
        (&mut self.core, &mut *self.model)
    }

    /// Reset: back to the state after instantiation (debug-logging settings kept).
    pub fn reset(&mut self) {
        self.core.phase = Phase::Instantiated;
        self.core.time = 0.0;
        self.model.reset(&mut self.core);
    }

    /// Sets the start time (`fmi2SetupExperiment`, `fmi3EnterInitializationMode`).
    pub fn set_start_time(&mut self, start_time: f64) -> Result<(), Refusal> {
        if !start_time.is_finite() {
            return Err(Refusal::error(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        self.core.time = start_time;
        Ok(())
    }

    /// Enters initialization mode.
    pub fn enter_initialization(&mut self) {
        self.core.phase = Phase::InitializationMode;
        self.model.enter_initialization(&mut self.core);
    }

    /// Exits initialization mode (to `StepComplete` / Step Mode when the model accepts).
    pub fn exit_initialization(&mut self) -> Result<(), Refusal> {
        self.model.exit_initialization(&mut self.core)?;
        self.core.phase = Phase::StepComplete;
        Ok(())
    }

    /// Terminate.
    pub fn terminate(&mut self) {
        self.core.phase = Phase::Terminated;
    }

    /// One step from `t` over `h` after the standard's checks of both (named by `f`).
    pub fn do_step(&mut self, f: &str, t: f64, h: f64) -> Result<(), Refusal> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Refusal::error(format!(
                "{f}: communicationStepSize = {h} must be finite and > 0"
            )));
        }
        // Relative slack for masters that accumulate time differently from `t + h`.
        let now = self.core.time;
        if !t.is_finite() || (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(Refusal::error(format!(
                "{f}: currentCommunicationPoint = {t} but the instance is at {now}"
            )));
        }
        self.model.do_step(&mut self.core, f, t, h)
    }

    /// A new FMU state of the instance as it is now.
    pub fn snapshot(&mut self) -> FmuState {
        FmuState {
            magic: SNAPSHOT_MAGIC,
            state: self.model.snapshot(&self.core),
        }
    }

    /// Restores `s`.
    pub fn restore(&mut self, f: &str, s: &FmuState) -> Result<(), Refusal> {
        self.model.restore(&mut self.core, f, &*s.state)
    }

    /// The bytes of `s`.
    pub fn serialize(&self, f: &str, s: &FmuState) -> Result<Vec<u8>, Refusal> {
        self.model.serialize(&self.core, f, &*s.state)
    }

    /// An FMU state from serialized bytes.
    pub fn deserialize(&self, f: &str, bytes: &[u8]) -> Result<FmuState, Refusal> {
        Ok(FmuState {
            magic: SNAPSHOT_MAGIC,
            state: self.model.deserialize(&self.core, f, bytes)?,
        })
    }
}

/// A saved FMU state (`fmi2FMUstate` / `fmi3FMUState` points to one).
pub struct FmuState {
    magic: u64,
    state: Box<dyn Any>,
}

/// Marks a live [`FmuState`], so a stale or foreign pointer is caught in the common cases (a
/// freed or never-filled one) instead of being read as state.
const SNAPSHOT_MAGIC: u64 = u64::from_le_bytes(*b"DAGfmu2s");

impl FmuState {
    /// Whether this looks like a live state.
    pub fn is_live(&self) -> bool {
        self.magic == SNAPSHOT_MAGIC
    }

    /// Marks it dead before it is freed.
    pub fn kill(&mut self) {
        self.magic = 0;
    }

    /// The model's snapshot inside.
    pub fn state(&self) -> &dyn Any {
        &*self.state
    }
}
