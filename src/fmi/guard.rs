//! The guard as an FMU model: the variable values (sized by its table: the PUMA's or a
//! cell's), the guard's model and workspace, and FMU-state snapshots. Speaks safe Rust; the FMI
//! layers turn C calls into these methods and their [`Refusal`]s into statuses and log lines.
//!
//! Both FMI versions share it: an FMI 3.0 instance is this model under the FMI 3.0 names (its
//! arrays are the same scalar value references), so the two versions' outputs agree bit for bit.

use super::description::Variables;
use super::instance::{Bools, BoolsIn, Core, Instance, Model as FmuModel};
use super::logging::{Cat, Logger};
use super::registry::{Made, Registration, Request, Resources};
use super::resources::{load_cell, load_cell_from_dir};
use super::state::Phase;
use super::variables::{
    is_tunable, Causality, CellTables, Kind, PairLayout, Role, Signal, Table, CELL_BASE_ROLES,
    DEFAULT_CONFIG, MAX_FMU_PAIRS,
};
use super::{Refusal, Status, Version};
use crate::cell::CellSpec;
use crate::geometry::gjk::WarmStart;
use crate::guard::pairs::{closest_pairs, ClosestPairs};
use crate::guard::warm::{self, WARM_START_BYTES};
use crate::guard::{self, Data, GuardConfig, ImpedanceState, Model, Output};
use crate::robot::chain::Pose;
use std::any::Any;
use std::sync::Arc;

/// The value of every variable, indexed by value reference; only the array of a variable's
/// [`Kind`] is meaningful for it. Sized from its [`Table`] once, so a sample never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    table: Arc<Table>,
    /// Real variables.
    pub real: Vec<f64>,
    /// Integer variables.
    pub integer: Vec<i32>,
    /// Boolean variables.
    pub boolean: Vec<bool>,
}

impl Values {
    /// The PUMA table's start values; outputs 0 / false until first computed.
    pub fn start() -> Self {
        Self::start_of(Table::puma())
    }

    /// Start values of `table`; outputs 0 / false until first computed.
    pub fn start_of(table: Arc<Table>) -> Self {
        let n = table.variable_count();
        let mut v = Self {
            real: vec![0.0; n],
            integer: vec![0; n],
            boolean: vec![false; n],
            table,
        };
        v.restart();
        v
    }

    /// Every variable back to its start value.
    fn restart(&mut self) {
        for s in self.table.signals() {
            let start = s.start.unwrap_or(0.0);
            for vr in s.vr as usize..(s.vr + s.len) as usize {
                match s.kind {
                    Kind::Real => self.real[vr] = start,
                    Kind::Integer => self.integer[vr] = start as i32,
                    Kind::Boolean => self.boolean[vr] = start != 0.0,
                }
            }
        }
    }

    /// The table these values belong to.
    pub fn table(&self) -> &Arc<Table> {
        &self.table
    }

    /// The value of a scalar signal `s` as a number (integers and flags too), if the table
    /// holds it.
    fn number(&self, s: &Signal) -> Option<f64> {
        let vr = s.vr as usize;
        match s.kind {
            Kind::Real => self.real.get(vr).copied(),
            Kind::Integer => self.integer.get(vr).map(|&x| f64::from(x)),
            Kind::Boolean => self.boolean.get(vr).map(|&x| f64::from(u8::from(x))),
        }
    }

    /// The first value of `role`'s signal, with its start value (its bits: see
    /// [`Values::bases`]), if the table has that signal.
    fn real_and_start(&self, role: Role) -> Option<(f64, Option<f64>)> {
        let r = self.table.range(role)?;
        let (s, _) = self.table.lookup(u32::try_from(r.start).ok()?)?;
        Some((*self.real.get(r.start)?, s.start))
    }

    fn set_reals(&mut self, role: Role, v: &[f64]) {
        if let Some(r) = self.table.range(role) {
            if let Some(dst) = self.real.get_mut(r) {
                dst.copy_from_slice(v);
            }
        }
    }

    fn set_integer(&mut self, role: Role, x: i32) {
        if let Some(dst) = self
            .table
            .range(role)
            .and_then(|r| self.integer.get_mut(r.start))
        {
            *dst = x;
        }
    }

    fn set_flag(&mut self, role: Role, x: bool) {
        if let Some(dst) = self
            .table
            .range(role)
            .and_then(|r| self.boolean.get_mut(r.start))
        {
            *dst = x;
        }
    }

    /// The guard configuration the parameters describe: every parameter signal's value
    /// through its row of the guard's parameter table, everything else at the defaults (a
    /// cell's table has no `GuardConfig` bases: see [`Values::bases`]). A distance-mode code
    /// that names no mode (only a deserialized state can hold one) leaves the default.
    pub fn config(&self) -> GuardConfig {
        let mut c = DEFAULT_CONFIG;
        for s in self.table.signals() {
            if let (Some(p), Some(x)) = (s.param, self.number(s)) {
                (p.set)(&mut c, x);
            }
        }
        c
    }

    /// A cell's arm bases from the base parameters. A base whose six parameters are still at
    /// their start values is the cell's own pose, bit for bit (the start values are that
    /// pose's `xyz rpy`, which need not reproduce its rotation to the last bit), so an FMU run
    /// with the defaults equals the Rust API's `Model::from_cell`.
    pub fn bases(&self, spec: &CellSpec) -> [Pose; 2] {
        std::array::from_fn(|a| {
            let mut p = [0.0; 6];
            let mut at_start = true;
            for (x, role) in p.iter_mut().zip(CELL_BASE_ROLES[a.min(1)]) {
                let (value, start) = self.real_and_start(role).unwrap_or((0.0, None));
                *x = value;
                at_start &= start.map(f64::to_bits) == Some(x.to_bits());
            }
            match spec.arms.get(a) {
                Some(arm) if at_start => arm.base,
                _ => Pose::from_xyz_rpy([p[0], p[1], p[2]], [p[3], p[4], p[5]]),
            }
        })
    }

    /// The inputs and the torque outputs as slices (q1, dq1, q2, dq2, dtau1, dtau2): the table
    /// puts the inputs below the torques, so they split without copying.
    fn step_slices(&mut self) -> Option<StepSlices<'_>> {
        let t = &self.table;
        let [q1, dq1, q2, dq2, t1, t2] = [
            Role::Q1,
            Role::Dq1,
            Role::Q2,
            Role::Dq2,
            Role::Dtau1,
            Role::Dtau2,
        ]
        .map(|r| t.range(r));
        let (q1, dq1, q2, dq2, t1, t2) = (q1?, dq1?, q2?, dq2?, t1?, t2?);
        let inputs_end = q1.end.max(dq1.end).max(q2.end).max(dq2.end);
        if inputs_end > t1.start || t1.end > t2.start || t2.end > self.real.len() {
            return None;
        }
        let (ins, rest) = self.real.split_at_mut(t1.start);
        let (a, b) = rest.split_at_mut(t2.start - t1.start);
        Some((
            [ins.get(q1)?, ins.get(dq1)?, ins.get(q2)?, ins.get(dq2)?],
            a.get_mut(..t1.end - t1.start)?,
            b.get_mut(..t2.end - t2.start)?,
        ))
    }

    fn write_outputs(&mut self, o: &Output) {
        self.set_reals(Role::Distance, &[o.distance]);
        self.set_reals(Role::P1, &o.p1);
        self.set_reals(Role::P2, &o.p2);
        self.set_reals(Role::Force, &[o.repulsion.force]);
        self.set_reals(Role::DampingScale, &[o.repulsion.damping_scale]);
        self.set_reals(Role::InertiaScale, &[o.repulsion.inertia_scale]);
        self.set_integer(
            Role::BlendedPairs,
            o.blended_pairs.min(i32::MAX as u32) as i32,
        );
        self.set_integer(Role::Link1, o.link1 as i32);
        self.set_integer(Role::Link2, o.link2 as i32);
        self.set_integer(Role::GjkCalls, o.gjk_calls.min(i32::MAX as u32) as i32);
        self.set_flag(Role::Collision, o.collision);
        self.set_flag(Role::LimitWarning, o.limit_warning);
    }

    /// Writes the ranked pairs into the `pair[k]` slots of `layout` (empty slots as
    /// [`ClosestPairs::write_flat`] leaves them: inactive).
    fn write_pairs(&mut self, layout: &PairLayout, ranked: &ClosestPairs) {
        let w = layout.width;
        for i in 0..layout.k {
            let at = layout.first + i * layout.stride;
            let (Some(slot), Some(links)) = (
                self.real.get_mut(at..at + PairLayout::JD + w),
                self.integer
                    .get_mut(at + PairLayout::JD + w..at + PairLayout::JD + w + 2),
            ) else {
                continue;
            };
            ranked.write_slot(i, slot);
            let p = ranked.pairs().get(i);
            links[0] = p.map_or(0, |p| i32::from(p.link1));
            links[1] = p.map_or(0, |p| i32::from(p.link2));
        }
        if let Some(n) = self.integer.get_mut(layout.count) {
            *n = ranked.len().min(layout.k) as i32;
        }
    }

    fn flag(&self, role: Role) -> bool {
        self.table
            .range(role)
            .and_then(|r| self.boolean.get(r.start))
            .copied()
            .unwrap_or(false)
    }
}

/// Joint inputs (q1, dq1, q2, dq2) and the torque outputs of arm 1 and arm 2.
type StepSlices<'a> = ([&'a [f64]; 4], &'a mut [f64], &'a mut [f64]);

/// The guard's immutable model and workspace, built when initialization ends.
struct Guard {
    model: Model,
    data: Data,
}

impl Guard {
    /// The guard for the parameters in `v`: the PUMA cell, or `cell` with its bases.
    fn new(v: &Values, cell: Option<&CellSpec>) -> Result<Self, Refusal> {
        let config = v.config();
        let model = match cell {
            None => Model::new(config),
            Some(spec) => Model::from_cell_with(spec, config, v.bases(spec)),
        }
        .map_err(|e| Refusal::error(format!("parameters rejected: {e}")))?;
        let mut data = Data::new(&model);
        // So that ranking the pair slots never allocates in a step.
        data.reserve_pairs(v.table().pair_slots());
        Ok(Self { model, data })
    }

    /// Whether this guard was built for the fixed parameters in `v` (so it can be kept: the
    /// tunable ones are applied by [`Guard::tune`] without rebuilding it).
    fn fits(&self, v: &Values, cell: Option<&CellSpec>) -> bool {
        let (mut have, want) = (*self.model.config(), v.config());
        have.gains = want.gains;
        have.d0 = want.d0;
        have.force_cap = want.force_cap;
        have == want
            && cell.map_or(true, |spec| {
                let b = v.bases(spec);
                self.model.base_pose(0) == b[0] && self.model.base_pose(1) == b[1]
            })
    }

    /// Applies the tunable parameters in `v` (the impedance law's) to the model, in place.
    fn tune(&mut self, v: &Values) -> Result<(), Refusal> {
        let (have, want) = (self.model.config(), v.config());
        if have.gains == want.gains && have.d0 == want.d0 && have.force_cap == want.force_cap {
            return Ok(());
        }
        self.model
            .retune(want.gains, want.d0, want.force_cap)
            .map_err(|e| Refusal::error(format!("parameters rejected: {e}")))
    }

    /// One guard step on the current inputs, writing the torques into `v`. With `commit`
    /// false the impedance memory is restored afterwards: initialization shows the response to
    /// the start inputs without counting it as a sample, so the first `fmi2DoStep` matches the
    /// Rust API's first step.
    fn step(&mut self, v: &mut Values, dt: f64, commit: bool) -> Result<Output, Refusal> {
        let kept = self.data.impedance;
        let ([q1, dq1, q2, dq2], t1, t2) = v
            .step_slices()
            .ok_or_else(|| Refusal::error("the variable table has no joint signals"))?;
        let out = guard::step_into(&self.model, &mut self.data, dt, q1, dq1, q2, dq2, t1, t2)
            .map_err(|e| Refusal::error(format!("guard step refused: {e}")))?;
        if !commit {
            // Uncommitted: nothing of it is memory, so the first committed step starts cold.
            self.data.impedance = kept;
            self.data.clear_warm_starts();
        }
        v.write_outputs(&out);
        Ok(out)
    }
}

/// The step size of the uncommitted initialization step: the default experiment's. With an
/// unprimed impedance memory (as at initialization) only the bound on the damper term depends
/// on it (`mass_ratio_limit`), and the master has not said its step yet.
pub const INIT_DT: f64 = super::variables::DEFAULT_EXPERIMENT.2;

/// A saved FMU state of the guard (inside the layers' FMU-state handle).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    phase: Phase,
    time: f64,
    values: Values,
    impedance: ImpedanceState,
    /// The guard's GJK warm starts, one per pair (empty before initialization).
    warm: Vec<WarmStart>,
    dirty: bool,
}

/// Prefix of a serialized state (checks that the bytes came from this FMU and table: the
/// GUID that follows it names the table, so a state of another cell is refused). FMI 3.0
/// instances write [`SERIAL_TAG_FMI3`] and their instantiation token.
const SERIAL_TAG: &[u8; 7] = b"DAGFMU2";

/// The FMI 3.0 counterpart of [`SERIAL_TAG`] (same layout).
const SERIAL_TAG_FMI3: &[u8; 7] = b"DAGFMU3";

/// Version of the serialized-state format, the byte after [`SERIAL_TAG`]. Bump it whenever the
/// layout changes: a blob of another version is refused by name.
/// Version 1 had no checksum; version 2 ends with one.
/// Version 3 carries the guard's GJK warm starts (after the impedance memory: a count, then
/// [`WARM_START_BYTES`] per pair), so that a restore replays a run bit for bit.
const SERIAL_VERSION: u8 = 3;

/// Bytes of the checksum that ends a serialized state.
const CHECKSUM_LEN: usize = 8;

/// FNV-1a, 64 bit: masters store and ship these blobs, and every single-byte change of the
/// input changes this hash (each step is a bijection of the running value), so a flipped byte
/// anywhere is always caught.
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The guard behind an FMU instance.
pub struct GuardFmu {
    values: Values,
    /// The cell read from the FMU's resources (`None` for the built-in PUMA cell).
    cell: Option<Arc<CellSpec>>,
    guard: Option<Guard>,
    /// Inputs or parameters changed since the outputs were last computed in initialization.
    dirty: bool,
    /// Tunable parameters changed since the last step: the next step applies them.
    retuned: bool,
    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0) of the table it was made for.
    token: String,
    /// The serialized-state tag of that version.
    tag: &'static [u8; 7],
    /// The `pair[k]` slots do not yet hold the last step's pairs: they are ranked when first
    /// read (or saved), so a master that does not read them pays nothing for them.
    pairs_stale: bool,
}

impl GuardFmu {
    /// A freshly instantiated guard of `table` (the PUMA's, or [`Table::for_cell`] of `cell`)
    /// for the FMI `version`.
    pub fn new(table: Arc<Table>, cell: Option<Arc<CellSpec>>, version: Version) -> Self {
        let (token, tag) = match version {
            Version::Fmi2 => (table.guid().to_string(), SERIAL_TAG),
            Version::Fmi3 => (table.token().to_string(), SERIAL_TAG_FMI3),
        };
        Self {
            values: Values::start_of(table),
            cell,
            guard: None,
            dirty: true,
            retuned: false,
            token,
            tag,
            pairs_stale: false,
        }
    }

    /// Ranks the last step's closest pairs into the `pair[k]` slots if they are stale. The
    /// ranking is a function of the step's configuration alone and changes nothing the next
    /// step uses, so when it runs does not change any value. Allocates nothing (the workspace
    /// reserved room for the slots).
    fn ensure_pairs(&mut self) {
        if !std::mem::take(&mut self.pairs_stale) {
            return;
        }
        let (Some(layout), Some(g)) = (self.values.table().pairs().copied(), self.guard.as_mut())
        else {
            return;
        };
        match closest_pairs(&g.model, &mut g.data, layout.k) {
            Ok(ranked) => self.values.write_pairs(&layout, ranked),
            // No step to rank (cannot follow a successful step): the slots say so.
            Err(_) => self.values.write_pairs(&layout, &ClosestPairs::default()),
        }
    }

    /// After a step: the slots hold an older step's pairs until [`GuardFmu::ensure_pairs`];
    /// after a refused one they are emptied (no pairs of a configuration the guard refused).
    fn stepped<T>(&mut self, r: Result<T, Refusal>) -> Result<T, Refusal> {
        match &r {
            Ok(_) => self.pairs_stale = true,
            Err(_) => {
                if let Some(layout) = self.values.table().pairs().copied() {
                    self.values.write_pairs(&layout, &ClosestPairs::default());
                }
                self.pairs_stale = false;
            }
        }
        r
    }

    /// The variable table.
    pub fn table(&self) -> &Arc<Table> {
        self.values.table()
    }

    /// The values.
    pub fn values(&self) -> &Values {
        &self.values
    }

    /// Before a read in initialization mode: outputs for the inputs and parameters set so far
    /// (the `InitialUnknowns`). Elsewhere outputs change only in a step.
    fn refresh_initial_outputs(&mut self, core: &Core) -> Result<(), Refusal> {
        if core.phase != Phase::InitializationMode || !self.dirty {
            return Ok(());
        }
        // Kept across reads while the parameters stay (a cell's model is costly to build);
        // its impedance memory is never committed here, so it stays fresh.
        let cell = self.cell.as_deref();
        let mut g = match self.guard.take() {
            Some(g) if g.fits(&self.values, cell) => g,
            _ => Guard::new(&self.values, cell)?,
        };
        g.tune(&self.values)?;
        g.data.reset();
        let stepped = g.step(&mut self.values, INIT_DT, false);
        self.guard = Some(g);
        self.stepped(stepped)?;
        self.dirty = false;
        Ok(())
    }

    fn resolve(
        table: &Table,
        version: Version,
        vr: u32,
        kind: Kind,
        function: &str,
    ) -> Result<Signal, Refusal> {
        let (s, _) = table
            .lookup(vr)
            .ok_or_else(|| Refusal::error(format!("{function}: unknown value reference {vr}")))?;
        if s.kind != kind {
            return Err(Refusal::error(format!(
                "{function}: value reference {vr} is {} of type {}, not {}",
                table.name_of(vr),
                version.type_name(s.kind),
                version.type_name(kind)
            )));
        }
        Ok(*s)
    }

    /// Reads variables of `kind` into `out` through `read`; every VR is checked before
    /// anything is written.
    fn get(
        &mut self,
        core: &Core,
        kind: Kind,
        function: &str,
        vrs: &[u32],
        mut write: impl FnMut(&Values, usize, usize) -> Option<()>,
    ) -> Result<(), Refusal> {
        for &vr in vrs {
            Self::resolve(self.values.table(), core.version, vr, kind, function)?;
        }
        self.refresh_initial_outputs(core)?;
        // The slots come after every other variable.
        if let Some(layout) = self.values.table().pairs() {
            if vrs.iter().any(|&vr| vr as usize >= layout.count) {
                self.ensure_pairs();
            }
        }
        for (i, &vr) in vrs.iter().enumerate() {
            // Values are sized from the table that resolved `vr`, so this always succeeds.
            write(&self.values, i, vr as usize).ok_or_else(|| {
                Refusal::error(format!("{function}: value reference {vr} holds no value"))
            })?;
        }
        Ok(())
    }

    /// Whether the variable of `s` may be set now.
    fn check_settable(
        &self,
        core: &Core,
        s: &Signal,
        vr: u32,
        function: &str,
    ) -> Result<(), Refusal> {
        let name_of = |vr| self.values.table().name_of(vr);
        match s.causality {
            Causality::Input => Ok(()),
            Causality::Output => Err(Refusal::error(format!(
                "{function}: {} (value reference {vr}) is an output and cannot be set",
                name_of(vr)
            ))),
            Causality::Parameter => match core.phase {
                Phase::Instantiated | Phase::InitializationMode => Ok(()),
                Phase::StepComplete if s.param.is_some_and(is_tunable) => Ok(()),
                _ => Err(Refusal::error(format!(
                    "{function}: {} (value reference {vr}) is a fixed parameter: it can only be \
                     set before {}",
                    name_of(vr),
                    core.version.exit_initialization()
                ))),
            },
        }
    }
}

impl GuardFmu {
    /// Between steps: refuses tunable values the guard would refuse (the configuration with
    /// every value of the call applied must validate), so a refused retune changes nothing, and
    /// marks the others for the next step.
    fn check_retune(&mut self, f: &str, vrs: &[u32], vals: &[f64]) -> Result<(), Refusal> {
        let table = self.values.table();
        // The inputs a master sets every step are no parameters: no configuration to build.
        let is_param = |vr: &u32| table.lookup(*vr).is_some_and(|(s, _)| s.param.is_some());
        if !vrs.iter().any(is_param) {
            return Ok(());
        }
        let mut config = self.values.config();
        let mut first = None;
        for (&vr, &x) in vrs.iter().zip(vals) {
            if let Some(p) = table.lookup(vr).and_then(|(s, _)| s.param) {
                (p.set)(&mut config, x);
                first.get_or_insert((vr, x));
            }
        }
        let Some((vr, x)) = first else {
            return Ok(());
        };
        config.validate().map_err(|e| {
            Refusal::error(format!(
                "{f}: {} (value reference {vr}) = {x}: the guard refuses the new parameters \
                 ({e}); nothing was set",
                table.name_of(vr)
            ))
        })?;
        self.retuned = true;
        Ok(())
    }
}

impl FmuModel for GuardFmu {
    fn variables(&self) -> &Variables {
        self.values.table().fmi()
    }

    fn token(&self) -> &str {
        &self.token
    }

    fn reset(&mut self, _: &mut Core) {
        self.values.restart();
        self.guard = None;
        self.dirty = true;
        self.retuned = false;
        self.pairs_stale = false;
    }

    fn enter_initialization(&mut self, _: &mut Core) {
        self.dirty = true;
    }

    fn exit_initialization(&mut self, _: &mut Core) -> Result<(), Refusal> {
        let cell = self.cell.as_deref();
        let mut g = match self.guard.take() {
            Some(g) if g.fits(&self.values, cell) => g,
            _ => Guard::new(&self.values, cell)?,
        };
        g.tune(&self.values)?;
        g.data.reset();
        let stepped = g.step(&mut self.values, INIT_DT, false);
        self.guard = Some(g);
        self.stepped(stepped)?;
        self.dirty = false;
        self.retuned = false;
        Ok(())
    }

    fn do_step(&mut self, core: &mut Core, f: &str, t: f64, h: f64) -> Result<(), Refusal> {
        let g = self.guard.as_mut().ok_or_else(|| {
            Refusal::error(format!("{f}: no guard (initialization not completed)"))
        })?;
        if self.retuned {
            // Validated when set, so this only fails on a guard bug; nothing is stepped then.
            g.tune(&self.values)
                .map_err(|r| Refusal::error(format!("{f}: {}", r.message)))?;
            self.retuned = false;
        }
        let (was_colliding, was_limit) = (
            self.values.flag(Role::Collision),
            self.values.flag(Role::LimitWarning),
        );
        let stepped = g.step(&mut self.values, h, true);
        let out = self.stepped(stepped)?;
        core.time = t + h;
        // Formatting allocates: only build event messages somebody will receive.
        let events = core.log.wants(Status::Ok, Cat::Events);
        if events && out.collision != was_colliding {
            let what = if out.collision { "begins" } else { "ends" };
            core.log.log(
                Status::Ok,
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
            core.log.log(
                Status::Ok,
                Cat::Events,
                &format!(
                    "t = {t}: joints {what} their limits (arm 1 mask {:#08b}, arm 2 mask {:#08b})",
                    out.limit_bits1, out.limit_bits2
                ),
            );
        }
        Ok(())
    }

    fn get_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<(), Refusal> {
        self.get(core, Kind::Real, f, vrs, |v, i, vr| {
            *out.get_mut(i)? = *v.real.get(vr)?;
            Some(())
        })
    }

    fn get_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        out: &mut [i32],
    ) -> Result<(), Refusal> {
        self.get(core, Kind::Integer, f, vrs, |v, i, vr| {
            *out.get_mut(i)? = *v.integer.get(vr)?;
            Some(())
        })
    }

    fn get_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        mut out: Bools<'_>,
    ) -> Result<(), Refusal> {
        self.get(core, Kind::Boolean, f, vrs, |v, i, vr| {
            out.set(i, *v.boolean.get(vr)?);
            Some(())
        })
    }

    /// All-or-nothing; a non-finite value is refused, naming the variable.
    fn set_real(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[f64],
    ) -> Result<(), Refusal> {
        for (&vr, &x) in vrs.iter().zip(vals) {
            let s = Self::resolve(self.values.table(), core.version, vr, Kind::Real, f)?;
            self.check_settable(core, &s, vr, f)?;
            if !x.is_finite() {
                return Err(Refusal::error(format!(
                    "{f}: {} (value reference {vr}) = {x} is not a finite number; nothing was set \
                     and the outputs keep their last values",
                    self.values.table().name_of(vr)
                )));
            }
        }
        let initialized = !matches!(core.phase, Phase::Instantiated | Phase::InitializationMode);
        if initialized {
            self.check_retune(f, vrs, vals)?;
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            if let Some(dst) = self.values.real.get_mut(vr as usize) {
                *dst = x;
            }
        }
        self.dirty = true;
        Ok(())
    }

    /// All-or-nothing; values outside `[min, max]` are refused.
    fn set_integer(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        vals: &[i32],
    ) -> Result<(), Refusal> {
        for (&vr, &x) in vrs.iter().zip(vals) {
            let s = Self::resolve(self.values.table(), core.version, vr, Kind::Integer, f)?;
            self.check_settable(core, &s, vr, f)?;
            let x = f64::from(x);
            if s.min.is_some_and(|m| x < m) || s.max.is_some_and(|m| x > m) {
                return Err(Refusal::error(format!(
                    "{f}: {} (value reference {vr}) = {x} is outside [{}, {}]",
                    self.values.table().name_of(vr),
                    s.min.unwrap_or(f64::NEG_INFINITY),
                    s.max.unwrap_or(f64::INFINITY)
                )));
            }
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            if let Some(dst) = self.values.integer.get_mut(vr as usize) {
                *dst = x;
            }
        }
        self.dirty = true;
        Ok(())
    }

    /// Every Boolean is an output, so any value reference is refused.
    fn set_boolean(
        &mut self,
        core: &mut Core,
        f: &str,
        vrs: &[u32],
        _: BoolsIn<'_>,
    ) -> Result<(), Refusal> {
        for &vr in vrs {
            let s = Self::resolve(self.values.table(), core.version, vr, Kind::Boolean, f)?;
            self.check_settable(core, &s, vr, f)?;
        }
        Ok(())
    }

    /// Ranks stale pair slots first, so that the state holds the last step's pairs (a
    /// restored guard no longer has that step's search to rank them from).
    fn snapshot(&mut self, core: &Core) -> Box<dyn Any> {
        self.ensure_pairs();
        Box::new(Snapshot {
            phase: core.phase,
            time: core.time,
            values: self.values.clone(),
            impedance: self
                .guard
                .as_ref()
                .map_or_else(ImpedanceState::default, |g| g.data.impedance),
            warm: self
                .guard
                .as_ref()
                .map_or_else(Vec::new, |g| g.data.warm_starts().to_vec()),
            dirty: self.dirty,
        })
    }

    /// The instance as it was when `s` was taken, state-machine state included (the guard is
    /// rebuilt if `s` holds other parameters). A state of another FMU (another table) is
    /// refused.
    fn restore(&mut self, core: &mut Core, f: &str, state: &dyn Any) -> Result<(), Refusal> {
        let s = state
            .downcast_ref::<Snapshot>()
            .ok_or_else(|| Refusal::error(format!("{f}: the state is not a state of this FMU")))?;
        if s.values.table().guid() != self.table().guid() {
            return Err(Refusal::error(format!(
                "{f}: the state belongs to the FMU with GUID {}, not this one ({})",
                s.values.table().guid(),
                self.table().guid()
            )));
        }
        let initialized = !matches!(s.phase, Phase::Instantiated | Phase::InitializationMode);
        let cell = self.cell.as_deref();
        let guard = if initialized {
            let mut g = match self.guard.take() {
                Some(g) if g.fits(&s.values, cell) => g,
                _ => Guard::new(&s.values, cell)?,
            };
            g.tune(&s.values)?;
            g.data.impedance = s.impedance;
            if s.warm.is_empty() {
                g.data.clear_warm_starts();
            } else {
                g.data.set_warm_starts(&s.warm).map_err(|e| {
                    Refusal::error(format!(
                        "{f}: the state's warm starts do not fit this guard: {e}"
                    ))
                })?;
            }
            Some(g)
        } else {
            None
        };
        self.guard = guard;
        self.retuned = false;
        core.phase = s.phase;
        core.time = s.time;
        // Same table, so same lengths: copies in place.
        self.values.real.copy_from_slice(&s.values.real);
        self.values.integer.copy_from_slice(&s.values.integer);
        self.values.boolean.copy_from_slice(&s.values.boolean);
        self.dirty = s.dirty;
        self.pairs_stale = false;
        Ok(())
    }

    /// A portable little-endian encoding of the snapshot.
    fn serialize(&self, _: &Core, f: &str, state: &dyn Any) -> Result<Vec<u8>, Refusal> {
        let s = state
            .downcast_ref::<Snapshot>()
            .ok_or_else(|| Refusal::error(format!("{f}: the state is not a state of this FMU")))?;
        let size = serial_size(s.values.table(), s.warm.len());
        let mut b = Vec::with_capacity(size);
        b.extend_from_slice(self.tag);
        b.push(SERIAL_VERSION);
        b.extend_from_slice(&token_bytes(&self.token));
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
        b.extend_from_slice(&(s.warm.len() as u32).to_le_bytes());
        for w in &s.warm {
            warm::encode(w, &mut b);
        }
        let sum = fnv1a64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        debug_assert_eq!(b.len(), size);
        Ok(b)
    }

    /// Decodes [`GuardFmu::serialize`], refusing bytes of another FMU or variable table (header
    /// and GUID, checked first), of another format version, of another size, whose checksum
    /// does not match (a corrupted blob), and values no instance could hold.
    fn deserialize(&self, _: &Core, f: &str, b: &[u8]) -> Result<Box<dyn Any>, Refusal> {
        let table = self.table();
        let tag = SERIAL_TAG.len();
        let head_len = tag + 1 + GUID_LEN;
        if let (Some(t), Some(g)) = (b.get(..tag), b.get(tag + 1..head_len)) {
            if t != self.tag || g != token_bytes(&self.token) {
                return Err(Refusal::error(format!(
                    "{f}: the bytes are not a state of this FMU (wrong header or GUID)"
                )));
            }
        }
        if let Some(&version) = b.get(tag).filter(|&&v| v != SERIAL_VERSION) {
            return Err(Refusal::error(format!(
                "{f}: the state is in format version {version}; this FMU reads version \
                 {SERIAL_VERSION}"
            )));
        }
        let least = serial_size(table, 0);
        if b.len() < least {
            return Err(Refusal::error(format!(
                "{f}: size = {} but a serialized state of this FMU has at least {least} bytes",
                b.len(),
            )));
        }
        // The warm starts' count sits at a fixed offset; the rest of the size follows from it.
        let at = least - CHECKSUM_LEN - 4;
        let count = b
            .get(at..at + 4)
            .and_then(|c| c.try_into().ok())
            .map_or(0, u32::from_le_bytes) as usize;
        let size = serial_size(table, count.min(MAX_SERIAL_PAIRS));
        let short = || Refusal::error(format!("{f}: the serialized state is truncated"));
        // The checksum ends the bytes whatever their length: a length that disagrees with the
        // count is a truncated blob or a corrupted count, which only the checksum tells apart
        // from a consistent blob of the wrong size.
        let (body, sum) = b
            .split_at_checked(b.len() - CHECKSUM_LEN)
            .ok_or_else(short)?;
        let stored: [u8; CHECKSUM_LEN] = sum.try_into().map_err(|_| short())?;
        let intact = u64::from_le_bytes(stored) == fnv1a64(body);
        if count > MAX_SERIAL_PAIRS || b.len() != size {
            return Err(Refusal::error(format!(
                "{f}: size = {} but a serialized state of this FMU with {count} pairs' warm \
                 starts has {size} bytes{}",
                b.len(),
                if intact {
                    ""
                } else {
                    " (checksum mismatch: the serialized state was truncated or corrupted)"
                }
            )));
        }
        if !intact {
            return Err(Refusal::error(format!(
                "{f}: checksum mismatch: the serialized state was corrupted"
            )));
        }
        let mut r = Reader(body.get(head_len..).ok_or_else(short)?);
        let phase = Phase::from_bit(u16::from_le_bytes(r.take().ok_or_else(short)?))
            .ok_or_else(|| Refusal::error(format!("{f}: invalid state-machine state")))?;
        let time = f64::from_le_bytes(r.take().ok_or_else(short)?);
        let [dirty] = r.take().ok_or_else(short)?;
        let mut values = Values::start_of(table.clone());
        for x in &mut values.real {
            *x = f64::from_le_bytes(r.take().ok_or_else(short)?);
        }
        for x in &mut values.integer {
            *x = i32::from_le_bytes(r.take().ok_or_else(short)?);
        }
        let mut bools_ok = dirty <= 1;
        for x in &mut values.boolean {
            let [v] = r.take().ok_or_else(short)?;
            bools_ok &= v <= 1;
            *x = v == 1;
        }
        let impedance = r
            .take::<{ ImpedanceState::BYTES }>()
            .and_then(|i| ImpedanceState::from_bytes(&i))
            .ok_or_else(|| Refusal::error(format!("{f}: invalid impedance state")))?;
        let _count: [u8; 4] = r.take().ok_or_else(short)?;
        let mut warm = Vec::with_capacity(count);
        for _ in 0..count {
            let w = r
                .take::<WARM_START_BYTES>()
                .and_then(|w| warm::decode(&w))
                .ok_or_else(|| Refusal::error(format!("{f}: invalid warm-start state")))?;
            warm.push(w);
        }
        if !bools_ok || !time.is_finite() || values.real.iter().any(|x| !x.is_finite()) {
            return Err(Refusal::error(format!(
                "{f}: the bytes hold non-finite reals or invalid booleans"
            )));
        }
        Ok(Box::new(Snapshot {
            phase,
            time,
            values,
            impedance,
            warm,
            dirty: dirty == 1,
        }))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// Accessors of a guard instance, for the layers' tests and tools that know it is one.
impl Instance {
    /// The guard model behind this instance.
    ///
    /// # Panics
    /// If the instance is of another model (only tests and tools that made a guard call this).
    pub fn guard(&self) -> &GuardFmu {
        self.model_as::<GuardFmu>()
            .expect("the instance is a guard FMU's")
    }

    /// The guard's variable table (see [`Instance::guard`]).
    pub fn table(&self) -> &Arc<Table> {
        self.guard().table()
    }

    /// The guard's values (see [`Instance::guard`]).
    pub fn values(&self) -> &Values {
        self.guard().values()
    }
}

/// The registration of the built-in PUMA 560 guard: its table's GUID / token, without looking
/// at the resources.
pub const PUMA_GUARD: Registration = Registration {
    name: "the PUMA 560 guard (DualArmGuard)",
    instantiate: puma_guard,
};

/// The PUMA table with any number of pair slots (`cargo fmu --pairs K`) whose GUID / token is
/// `token`.
fn puma_table_of(version: Version, token: &str) -> Option<Arc<Table>> {
    (0..=MAX_FMU_PAIRS)
        .filter_map(|k| Table::puma_with_pairs(k).ok())
        .find(|t| token_of(t, version) == token)
}

fn token_of(table: &Table, version: Version) -> &str {
    match version {
        Version::Fmi2 => table.guid(),
        Version::Fmi3 => table.token(),
    }
}

fn puma_guard(req: &Request<'_>) -> Made {
    let table = puma_table_of(req.version, req.token)?;
    Some(Ok(
        Box::new(GuardFmu::new(table, None, req.version)) as Box<dyn FmuModel>
    ))
}

/// The registration of a cell's guard: any token, checked against the table built from the
/// cell in the resources.
pub const CELL_GUARD: Registration = Registration {
    name: "a cell's guard (cargo fmu --cell)",
    instantiate: cell_guard,
};

fn cell_guard(req: &Request<'_>) -> Made {
    let puma = Table::puma();
    let puma_token = match req.version {
        Version::Fmi2 => puma.guid(),
        Version::Fmi3 => puma.token(),
    };
    let (function, arg, given) = (req.function, req.token_arg, req.token);
    let cell = match req.resources {
        None => Err(match req.version {
            Version::Fmi2 => "fmuResourceLocation is NULL".to_string(),
            Version::Fmi3 => "resourcePath is NULL".to_string(),
        }),
        Some(Resources::Uri(uri)) => load_cell(uri),
        Some(Resources::Path(dir)) => load_cell_from_dir(std::path::Path::new(dir)),
    };
    let cell = match cell {
        Ok(c) => c,
        Err(why) => {
            return Some(Err(format!(
                "{function}: {arg} = {given} is not the PUMA cell's ({puma_token}) and the cell \
                 in the resources cannot be read: {why}"
            )))
        }
    };
    Some(cell_model(req.log, cell, given, req.version, function, arg))
}

/// The guard of `cell` if its table's GUID / token is `given`; the model's warnings are
/// logged under `logEvents`.
pub fn cell_model(
    log: &Logger,
    cell: CellSpec,
    given: &str,
    version: Version,
    function: &str,
    arg: &str,
) -> Result<Box<dyn FmuModel>, String> {
    let parts = CellTables::new(&cell).map_err(|e| format!("{function}: {e}"))?;
    let mut own = String::new();
    let mut found = None;
    for k in 0..=MAX_FMU_PAIRS {
        let t = parts.table(k).map_err(|e| format!("{function}: {e}"))?;
        if token_of(&t, version) == given {
            found = Some(t);
            break;
        }
        if k == super::variables::DEFAULT_FMU_PAIRS {
            own = token_of(&t, version).to_string();
        }
    }
    let Some(table) = found else {
        return Err(format!(
            "{function}: {arg} = {given} does not match the {} of any variable table built \
             from the cell '{}' in the resources (with {} pair slots: {own}; 0 to \
             {MAX_FMU_PAIRS} were tried): the modelDescription.xml belongs to another build or \
             cell",
            version.token_name(),
            cell.name,
            super::variables::DEFAULT_FMU_PAIRS,
        ));
    };
    if log.wants(Status::Ok, Cat::Events) {
        if let Ok(model) = crate::guard::Model::from_cell(&cell) {
            for w in model.warnings() {
                log.log(
                    Status::Ok,
                    Cat::Events,
                    &format!("cell '{}': {w}", cell.name),
                );
            }
        }
    }
    Ok(Box::new(GuardFmu::new(
        Arc::new(table),
        Some(Arc::new(cell)),
        version,
    )))
}

const GUID_LEN: usize = 38;

/// Bytes of a serialized state of `table`'s FMU: tag and format version, GUID, state-machine
/// state, time, dirty flag, every variable's value of each type, impedance memory, `pairs`
/// warm starts with their count, checksum.
fn serial_size(table: &Table, pairs: usize) -> usize {
    SERIAL_TAG.len()
        + 1
        + GUID_LEN
        + 2
        + 8
        + 1
        + table.variable_count() * (8 + 4 + 1)
        + ImpedanceState::BYTES
        + 4
        + pairs * WARM_START_BYTES
        + CHECKSUM_LEN
}

/// More pairs than any cell has (a Baxter cell has 289, and a cell's bodies are bounded): a
/// larger count in a blob is corruption, refused before any size arithmetic.
const MAX_SERIAL_PAIRS: usize = 1 << 20;

fn token_bytes(token: &str) -> [u8; GUID_LEN] {
    let mut b = [0u8; GUID_LEN];
    for (d, s) in b.iter_mut().zip(token.bytes()) {
        *d = s;
    }
    b
}

/// Reads fixed-size fields off the front of a byte slice (whose length the caller checked, so
/// `None` means a layout bug, reported rather than trusted).
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, tail) = self.0.split_at_checked(N)?;
        self.0 = tail;
        head.try_into().ok()
    }
}
