//! Support for the crate's own tests, benches, xtask and the closed-loop harness; not part of
//! the guard's API (hidden from the documentation, changes without notice).
//!
//! It lives in the library rather than in a crate of its own because the root crate's
//! integration tests cannot dev-depend on a crate that depends on `dual-arm-guard` without
//! getting a second copy of the library's types. Everything that several of those consumers
//! used to rebuild for themselves is defined here once:
//!
//! * [`scenario_a`]: the paper's scenario A, as joint angles at a sweep angle and as the FMU's
//!   inputs at a time;
//! * [`Sample`]: the Rust API's result of one sample as the value of each FMU variable, so a
//!   Rust-API trace flattens into the FMU's Real outputs in the order of the variable table
//!   ([`Sample::real_outputs`]), for the PUMA's table and for a cell's;
//! * [`Fmu`]: an in-process instance driven through the exported `fmi2*` functions
//!   (`fmi2SetReal` of the inputs, `fmi2DoStep`, `fmi2GetReal` of the Real outputs) with
//!   buffers sized once, so a sample allocates nothing.

// The `fmi2*` entry points taking an `fmi2Component` are being made `unsafe extern "C"`; their
// calls here sit in `unsafe` blocks already, which the compiler calls unused until then.

use crate::fmi2::functions::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeInstance,
    fmi2GetBoolean, fmi2GetInteger, fmi2GetReal, fmi2Instantiate, fmi2SetReal, fmi2SetupExperiment,
};
use crate::fmi2::types::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Integer, fmi2Status, FMI2_CO_SIMULATION,
    FMI2_FALSE, FMI2_TRUE,
};
use crate::fmi2::variables::{Causality, Kind, PairLayout, Role, Table, Variable};
use crate::guard::pairs::{closest_pairs, ClosestPairs};
use crate::guard::Output;
use crate::guard::{Data, Model};
use std::cell::RefCell;
use std::ffi::CString;
use std::fmt;

/// The paper's scenario A (method §7): arm 1 at (θ, 0, −180°, 0, 0, 0) with θ rising linearly
/// at 15°/s from 0 to 150° in 10 s, arm 2 still at (−15°, 50°, −170°, 0, 0, 0).
pub mod scenario_a {
    use crate::robot::puma560::DOF;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// Arm 1's joint-1 rate (rad/s): 15°/s.
    pub const RATE: f64 = 15.0 * DEG;
    /// Length of the sweep (s): 150° at [`RATE`].
    pub const DURATION: f64 = 10.0;
    /// Arm 1's pose at sweep angle 0.
    pub const ARM1: [f64; DOF] = [0.0, 0.0, -180.0 * DEG, 0.0, 0.0, 0.0];
    /// Arm 2's pose, held throughout.
    pub const ARM2: [f64; DOF] = [-15.0 * DEG, 50.0 * DEG, -170.0 * DEG, 0.0, 0.0, 0.0];

    /// Both arms' joint angles with arm 1's joint 1 at `sweep` (rad).
    pub fn pose(sweep: f64) -> ([f64; DOF], [f64; DOF]) {
        let mut q1 = ARM1;
        q1[0] = sweep;
        (q1, ARM2)
    }

    /// The FMU's inputs at time `t` (s): q1, dq1, q2, dq2, with the joint-1 velocity that is
    /// consistent with the sweep.
    pub fn inputs(t: f64) -> [[f64; DOF]; 4] {
        let (q1, q2) = pose(RATE * t);
        let mut dq1 = [0.0; DOF];
        dq1[0] = RATE;
        [q1, dq1, q2, [0.0; DOF]]
    }
}

/// The four joint vectors of a sample (q1, dq1, q2, dq2) as slices.
pub fn slices<T: AsRef<[f64]>>(u: &[T; 4]) -> [&[f64]; 4] {
    [u[0].as_ref(), u[1].as_ref(), u[2].as_ref(), u[3].as_ref()]
}

/// The inputs' value references in the order q1, dq1, q2, dq2 (each in joint order).
pub fn input_vrs(table: &Table) -> Vec<u32> {
    [Role::Q1, Role::Dq1, Role::Q2, Role::Dq2]
        .iter()
        .filter_map(|&r| table.range(r))
        .flatten()
        .map(|vr| vr as u32)
        .collect()
}

/// The Real outputs of `table`, in value-reference order: the order of every flattened output
/// vector of this module.
pub fn real_outputs(table: &Table) -> impl Iterator<Item = &Variable> {
    table
        .variables()
        .iter()
        .filter(|v| v.signal.kind == Kind::Real && v.signal.causality == Causality::Output)
}

/// Where the Real output `name` (e.g. `distance`) sits among [`real_outputs`].
pub fn real_output_position(table: &Table, name: &str) -> Option<usize> {
    real_outputs(table).position(|v| v.name == name)
}

/// The value references of [`real_outputs`].
pub fn real_output_vrs(table: &Table) -> Vec<u32> {
    real_outputs(table).map(|v| v.vr).collect()
}

/// One sample of the Rust API (`guard::step` or `guard::step_into`) as the FMU's variables see
/// it: the inputs given, the torques and the output returned.
#[derive(Clone, Copy)]
pub struct Sample<'a> {
    /// q1, dq1, q2, dq2; empty slices when only the outputs are asked for.
    pub inputs: [&'a [f64]; 4],
    /// Both arms' torque corrections (`step_into`'s slices, or the output's own arrays).
    pub dtau: [&'a [f64]; 2],
    /// The step's output.
    pub output: &'a Output,
    /// The `pair[k]` slots' layout and the pairs ranked after the step
    /// ([`crate::guard::pairs::closest_pairs`] with `k` = the slots), for a table with slots.
    pub pairs: Option<(&'a PairLayout, &'a ClosestPairs)>,
}

impl<'a> Sample<'a> {
    /// A sample of `guard::step`, whose output holds the torques.
    pub fn of_step(inputs: [&'a [f64]; 4], output: &'a Output) -> Self {
        Self {
            inputs,
            dtau: [&output.dtau1, &output.dtau2],
            output,
            pairs: None,
        }
    }

    /// This sample with the pairs `ranked` after its step, in the slots of `table` (which
    /// must have slots).
    pub fn with_pairs(self, table: &'a Table, ranked: &'a ClosestPairs) -> Self {
        Self {
            pairs: table.pairs().map(|l| (l, ranked)),
            ..self
        }
    }

    /// The value of input or output `v` (Integer and Boolean ones as reals), or `None` for a
    /// parameter or an element the sample does not have.
    pub fn value(&self, v: &Variable) -> Option<f64> {
        let (e, o, [q1, dq1, q2, dq2], [t1, t2]) = (v.element, self.output, self.inputs, self.dtau);
        Some(match v.signal.role {
            Role::Q1 => *q1.get(e)?,
            Role::Dq1 => *dq1.get(e)?,
            Role::Q2 => *q2.get(e)?,
            Role::Dq2 => *dq2.get(e)?,
            Role::Dtau1 => *t1.get(e)?,
            Role::Dtau2 => *t2.get(e)?,
            Role::Distance => o.distance,
            Role::P1 => *o.p1.get(e)?,
            Role::P2 => *o.p2.get(e)?,
            Role::Force => o.repulsion.force,
            Role::Link1 => o.link1.into(),
            Role::Link2 => o.link2.into(),
            Role::GjkCalls => o.gjk_calls.into(),
            Role::Collision => u8::from(o.collision).into(),
            Role::LimitWarning => u8::from(o.limit_warning).into(),
            Role::DampingScale => o.repulsion.damping_scale,
            Role::InertiaScale => o.repulsion.inertia_scale,
            Role::BlendedPairs => o.blended_pairs.into(),
            r if r == Role::PairCount || r.per_pair() => return self.pair_value(v),
            _ => return None,
        })
    }

    /// The value of a `pair_count` or `pair[k].*` variable: empty slots hold distances of
    /// `f64::MAX` and zeros (see [`ClosestPairs::write_flat`]).
    fn pair_value(&self, v: &Variable) -> Option<f64> {
        let (layout, ranked) = self.pairs?;
        if v.signal.role == Role::PairCount {
            return Some(ranked.len().min(layout.k) as f64);
        }
        let slot = (v.vr as usize).checked_sub(layout.first)? / layout.stride;
        let (e, p) = (v.element, ranked.pairs().get(slot));
        let Some(p) = p else {
            return Some(match v.signal.role {
                Role::PairDistance | Role::PairSignedDistance => f64::MAX,
                _ => 0.0,
            });
        };
        Some(match v.signal.role {
            Role::PairDistance => p.distance,
            Role::PairSignedDistance => p.signed_distance,
            Role::PairNormal => *p.normal.get(e)?,
            Role::PairP1 => *p.p1.get(e)?,
            Role::PairP2 => *p.p2.get(e)?,
            Role::PairJd => *ranked.jacobian(slot).get(e)?,
            Role::PairLink1 => p.link1.into(),
            Role::PairLink2 => p.link2.into(),
            _ => return None,
        })
    }

    /// [`Sample::real_outputs`] of a step that ran on `data` (for `model`): its closest pairs
    /// ranked into `table`'s slots first, as the FMU ranks them when they are read.
    pub fn real_outputs_after(
        &self,
        table: &Table,
        model: &Model,
        data: &mut Data,
    ) -> Result<Vec<f64>, String> {
        let Some(layout) = table.pairs() else {
            return self.real_outputs(table);
        };
        let ranked = closest_pairs(model, data, layout.k).map_err(|e| e.to_string())?;
        Sample {
            inputs: self.inputs,
            dtau: self.dtau,
            output: self.output,
            pairs: Some((layout, ranked)),
        }
        .real_outputs(table)
    }

    /// The Real outputs of `table` ([`real_outputs`]) in this sample, as the FMU's
    /// `fmi2GetReal` of [`real_output_vrs`] returns them.
    pub fn real_outputs(&self, table: &Table) -> Result<Vec<f64>, String> {
        real_outputs(table)
            .map(|v| {
                self.value(v)
                    .ok_or_else(|| format!("the sample has no value for {}", v.name))
            })
            .collect()
    }
}

/// A refused call of the [`Fmu`] driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveError {
    /// `fmi2Instantiate` returned NULL.
    Instantiate,
    /// A call returned another status than `fmi2OK`.
    Status {
        /// The function.
        call: &'static str,
        /// What it returned.
        status: fmi2Status,
    },
    /// A vector of the wrong length.
    Length {
        /// Which vector.
        what: &'static str,
        /// The length the instance's table asks for.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

impl fmt::Display for DriveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriveError::Instantiate => write!(f, "fmi2Instantiate returned NULL"),
            DriveError::Status { call, status } => write!(f, "{call} returned {status:?}"),
            DriveError::Length {
                what,
                expected,
                got,
            } => write!(f, "{what}: {got} values, the FMU has {expected}"),
        }
    }
}

impl std::error::Error for DriveError {}

fn ok(call: &'static str, status: fmi2Status) -> Result<(), DriveError> {
    match status {
        fmi2Status::fmi2OK => Ok(()),
        status => Err(DriveError::Status { call, status }),
    }
}

fn same_len(what: &'static str, expected: usize, got: usize) -> Result<(), DriveError> {
    if expected == got {
        Ok(())
    } else {
        Err(DriveError::Length {
            what,
            expected,
            got,
        })
    }
}

/// An in-process FMU instance, driven through the exported `fmi2*` functions and freed with
/// `fmi2FreeInstance` when dropped. The inputs are set and the Real outputs read in the order
/// of [`input_vrs`] and [`real_output_vrs`] of its table; after construction, no call
/// allocates.
pub struct Fmu {
    c: fmi2Component,
    dof: [usize; 2],
    inputs: Vec<u32>,
    reals: Vec<u32>,
    /// The flattened inputs of the next `fmi2SetReal`.
    u: RefCell<Vec<f64>>,
}

/// `fmi2Instantiate` of a co-simulation instance named `name` for `guid`, without a logger or
/// resources: NULL when the binary has no model of that GUID.
pub fn instantiate(name: &str, guid: &str) -> fmi2Component {
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // A name with a NUL byte is no name: fmi2Instantiate refuses NULL.
    let name = CString::new(name).ok();
    let guid = CString::new(guid).ok();
    let ptr = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
    // SAFETY: NUL-terminated strings (or NULL) and a callback structure that outlive the
    // call.
    unsafe {
        fmi2Instantiate(
            ptr(&name),
            FMI2_CO_SIMULATION,
            ptr(&guid),
            std::ptr::null(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    }
}

impl Fmu {
    /// An instance of the PUMA FMU named `name`, without a logger (so nothing on its sample
    /// path formats messages), set up and initialized at time 0.
    pub fn puma(name: &str) -> Result<Self, DriveError> {
        Self::puma_of(name, &Table::puma())
    }

    /// [`Fmu::puma`] of the PUMA FMU with the variable table `table` (another number of pair
    /// slots: [`Table::puma_with_pairs`]).
    pub fn puma_of(name: &str, table: &Table) -> Result<Self, DriveError> {
        let c = instantiate(name, table.guid());
        // SAFETY: `c` is NULL or what fmi2Instantiate returned, owned by nobody else.
        let fmu = unsafe { Self::from_raw(c, table) }?;
        fmu.initialize()?;
        Ok(fmu)
    }

    /// Takes ownership of the instance `c` of the FMU with `table`.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of that FMU from `fmi2Instantiate` (or an `Instance`
    /// boxed into a raw pointer), freed by nobody else.
    pub unsafe fn from_raw(c: fmi2Component, table: &Table) -> Result<Self, DriveError> {
        if c.is_null() {
            return Err(DriveError::Instantiate);
        }
        let inputs = input_vrs(table);
        Ok(Self {
            c,
            dof: [table.dof(0), table.dof(1)],
            u: RefCell::new(vec![0.0; inputs.len()]),
            inputs,
            reals: real_output_vrs(table),
        })
    }

    /// Gives up ownership: the caller frees the instance with `fmi2FreeInstance`.
    pub fn into_raw(mut self) -> fmi2Component {
        std::mem::replace(&mut self.c, std::ptr::null_mut())
    }

    /// The instance, for calls the driver does not make.
    pub fn component(&self) -> fmi2Component {
        self.c
    }

    /// The value references `set_inputs` sets, in order.
    pub fn input_vrs(&self) -> &[u32] {
        &self.inputs
    }

    /// The value references `outputs` reads, in order.
    pub fn real_output_vrs(&self) -> &[u32] {
        &self.reals
    }

    /// `fmi2SetupExperiment` at time 0 without tolerance or stop time, then
    /// `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    pub fn initialize(&self) -> Result<(), DriveError> {
        // SAFETY: `self.c` is a live instance (`from_raw`).
        unsafe {
            ok(
                "fmi2SetupExperiment",
                fmi2SetupExperiment(self.c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            )?;
            ok(
                "fmi2EnterInitializationMode",
                fmi2EnterInitializationMode(self.c),
            )?;
            ok(
                "fmi2ExitInitializationMode",
                fmi2ExitInitializationMode(self.c),
            )
        }
    }

    /// `fmi2SetReal` of the inputs q1, dq1, q2, dq2 (of the table's joint counts) in one call.
    pub fn set_inputs<T: AsRef<[f64]>>(&self, u: &[T; 4]) -> Result<(), DriveError> {
        let [n1, n2] = self.dof;
        let mut buf = self.u.borrow_mut();
        let mut k = 0;
        for (v, (what, n)) in
            slices(u)
                .iter()
                .zip([("q1", n1), ("dq1", n1), ("q2", n2), ("dq2", n2)])
        {
            same_len(what, n, v.len())?;
            let to = buf.get_mut(k..k + n).ok_or(DriveError::Length {
                what: "inputs",
                expected: self.inputs.len(),
                got: k + n,
            })?;
            to.copy_from_slice(v);
            k += n;
        }
        // SAFETY: a live instance; both arrays hold `self.inputs.len()` elements.
        ok("fmi2SetReal", unsafe {
            fmi2SetReal(
                self.c,
                self.inputs.as_ptr(),
                self.inputs.len(),
                buf.as_ptr(),
            )
        })
    }

    /// `fmi2DoStep(t, dt)`.
    pub fn do_step(&self, t: f64, dt: f64) -> Result<(), DriveError> {
        // SAFETY: a live instance.
        ok("fmi2DoStep", unsafe {
            fmi2DoStep(self.c, t, dt, FMI2_TRUE)
        })
    }

    /// `fmi2GetReal` of the Real outputs into `y` (as long as [`Fmu::real_output_vrs`]).
    pub fn outputs_into(&self, y: &mut [f64]) -> Result<(), DriveError> {
        same_len("Real outputs", self.reals.len(), y.len())?;
        self.get_real(&self.reals, y)
    }

    /// The Real outputs, as [`Sample::real_outputs`] orders them.
    pub fn outputs(&self) -> Result<Vec<f64>, DriveError> {
        let mut y = vec![f64::NAN; self.reals.len()];
        self.outputs_into(&mut y)?;
        Ok(y)
    }

    /// One sample: [`Fmu::set_inputs`], [`Fmu::do_step`], [`Fmu::outputs_into`].
    pub fn sample_into<T: AsRef<[f64]>>(
        &self,
        t: f64,
        dt: f64,
        u: &[T; 4],
        y: &mut [f64],
    ) -> Result<(), DriveError> {
        self.set_inputs(u)?;
        self.do_step(t, dt)?;
        self.outputs_into(y)
    }

    /// `fmi2GetReal` of any value references.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), DriveError> {
        same_len("fmi2GetReal values", vrs.len(), out.len())?;
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        ok("fmi2GetReal", unsafe {
            fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    /// `fmi2GetInteger` of any value references.
    pub fn get_integer(&self, vrs: &[u32], out: &mut [fmi2Integer]) -> Result<(), DriveError> {
        same_len("fmi2GetInteger values", vrs.len(), out.len())?;
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        ok("fmi2GetInteger", unsafe {
            fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    /// `fmi2GetBoolean` of any value references.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [fmi2Boolean]) -> Result<(), DriveError> {
        same_len("fmi2GetBoolean values", vrs.len(), out.len())?;
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        ok("fmi2GetBoolean", unsafe {
            fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the driver owns the live instance (`from_raw`), not used afterwards; NULL
        // after `into_raw`, which fmi2FreeInstance ignores.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::variables::variables;
    use crate::guard::{self, Data, GuardConfig, Model};

    #[test]
    fn scenario_a_is_the_papers_in_degrees() {
        let u = scenario_a::inputs(4.0);
        let deg = |x: f64| x.to_radians();
        assert_eq!(u[0], [deg(60.0), 0.0, deg(-180.0), 0.0, 0.0, 0.0]);
        assert_eq!(u[1], [deg(15.0), 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(u[2], [deg(-15.0), deg(50.0), deg(-170.0), 0.0, 0.0, 0.0]);
        assert_eq!(u[3], [0.0; 6]);
        let end = scenario_a::inputs(scenario_a::DURATION);
        assert!((end[0][0] - deg(150.0)).abs() < 1e-15);
        assert_eq!(
            scenario_a::pose(0.3),
            ([0.3, 0.0, deg(-180.0), 0.0, 0.0, 0.0], u[2])
        );
    }

    #[test]
    fn the_puma_tables_order_is_its_value_references() {
        let table = Table::puma();
        assert_eq!(input_vrs(&table), (0..24).collect::<Vec<u32>>());
        let names: Vec<String> = real_outputs(&table).map(|v| v.name.clone()).collect();
        let mut want: Vec<String> = (1..=2)
            .flat_map(|a| (1..=6).map(move |j| format!("arm{a}.dtau[{j}]")))
            .collect();
        want.push("distance".into());
        want.extend((1..=3).map(|i| format!("p1[{i}]")));
        want.extend((1..=3).map(|i| format!("p2[{i}]")));
        want.extend(["force", "damping_scale", "inertia_scale"].map(String::from));
        for k in 1..=table.pair_slots() {
            want.extend(["distance", "signed_distance"].map(|f| format!("pair[{k}].{f}")));
            for f in ["normal", "p1", "p2"] {
                want.extend((1..=3).map(|i| format!("pair[{k}].{f}[{i}]")));
            }
            want.extend((1..=12).map(|i| format!("pair[{k}].jd[{i}]")));
        }
        assert_eq!(names, want);
    }

    #[test]
    fn a_sample_flattens_into_the_named_fields() {
        let model = Model::new(GuardConfig::default()).unwrap();
        let mut data = Data::new(&model);
        let u = scenario_a::inputs(6.0);
        let [q1, dq1, q2, dq2] = &u;
        let o = guard::step(&model, &mut data, 1e-3, q1, dq1, q2, dq2).unwrap();
        assert!(
            o.repulsion.force > 0.0,
            "scenario A at 6 s is in the guard's reach"
        );
        let s = Sample::of_step(slices(&u), &o);
        let mut want: Vec<f64> = o.dtau1.iter().chain(&o.dtau2).copied().collect();
        want.push(o.distance);
        want.extend(o.p1);
        want.extend(o.p2);
        want.extend([
            o.repulsion.force,
            o.repulsion.damping_scale,
            o.repulsion.inertia_scale,
        ]);
        assert_eq!(
            s.real_outputs(&Table::puma_with_pairs(0).unwrap()).unwrap(),
            want
        );
        let by_name = |n: &str| variables().into_iter().find(|v| v.name == n).unwrap();
        assert_eq!(s.value(&by_name("arm2.q[2]")), Some(q2[1]));
        assert_eq!(s.value(&by_name("link1")), Some(o.link1.into()));
        assert_eq!(s.value(&by_name("k1")), None);
        // The slots read as the flat layout the FMU's pair outputs follow, an empty slot
        // included (only the first of 8 pairs is within a tiny reach).
        let table = Table::puma_with_pairs(8).unwrap();
        let layout = *table.pairs().unwrap();
        for reach in [0.3, 1e-9] {
            let ranked = crate::guard::pairs::closest_pairs_within(&model, &mut data, 8, reach)
                .unwrap()
                .clone();
            let mut flat = vec![0.0; ranked.flat_len(8)];
            let n = ranked.write_flat(8, &mut flat).unwrap();
            // The tiny reach leaves slots empty (only pairs tied with the closest enter).
            assert!(
                n >= 1 && (reach > 1e-3 || n < 8),
                "{n} pairs within {reach}"
            );
            let s = s.with_pairs(&table, &ranked);
            assert_eq!(s.value(&by_name_in(&table, "pair_count")), Some(n as f64));
            for (i, slot) in flat.chunks(layout.stride - 2).enumerate() {
                let got: Vec<f64> = table
                    .variables()
                    .iter()
                    .filter(|v| v.signal.kind == Kind::Real)
                    .filter(|v| {
                        (v.vr as usize)
                            .checked_sub(layout.first)
                            .map(|d| d / layout.stride)
                            == Some(i)
                    })
                    .map(|v| s.value(v).unwrap())
                    .collect();
                assert_eq!(got, slot, "slot {i}, reach {reach}");
                let link = |f: &str| s.value(&by_name_in(&table, &format!("pair[{}].{f}", i + 1)));
                let want = ranked
                    .pairs()
                    .get(i)
                    .map_or([0.0; 2], |p| [p.link1.into(), p.link2.into()]);
                assert_eq!([link("link1"), link("link2")], want.map(Some));
            }
        }
    }

    fn by_name_in(table: &Table, name: &str) -> Variable {
        table
            .variables()
            .iter()
            .find(|v| v.name == name)
            .unwrap()
            .clone()
    }

    #[test]
    fn the_driver_equals_the_rust_api_and_refuses_wrong_lengths() {
        let fmu = Fmu::puma("kit").unwrap();
        let model = Model::new(GuardConfig::default()).unwrap();
        let mut data = Data::new(&model);
        let mut y = vec![0.0; fmu.real_output_vrs().len()];
        for k in 0..50 {
            let t = 5.0 + k as f64 * 0.02;
            let u = scenario_a::inputs(t);
            fmu.sample_into(k as f64 * 0.02, 0.02, &u, &mut y).unwrap();
            let [q1, dq1, q2, dq2] = &u;
            let o = guard::step(&model, &mut data, 0.02, q1, dq1, q2, dq2).unwrap();
            let want = Sample::of_step(slices(&u), &o).real_outputs_after(
                &Table::puma(),
                &model,
                &mut data,
            );
            assert_eq!(y, want.unwrap(), "t = {t}");
        }
        let short = [vec![0.0; 5], vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]];
        assert_eq!(
            fmu.set_inputs(&short),
            Err(DriveError::Length {
                what: "q1",
                expected: 6,
                got: 5
            })
        );
        assert!(matches!(
            fmu.outputs_into(&mut [0.0; 3]),
            Err(DriveError::Length { .. })
        ));
        assert_eq!(
            fmu.do_step(0.0, 0.02),
            Err(DriveError::Status {
                call: "fmi2DoStep",
                status: fmi2Status::fmi2Error
            }),
            "a step from another time than the last one's end"
        );
        assert_eq!(Fmu::puma("a\0b").err(), Some(DriveError::Instantiate));
    }
}
