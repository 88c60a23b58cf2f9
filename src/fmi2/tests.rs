//! In-process tests of the FMI layer through its exported C functions.

use super::functions::*;
use super::instance::{Instance, Refusal};
use super::model_description::xml;
use super::state_machine::Phase;
use super::types::*;
use super::variables::{
    guid, guid_of, signals, variables, Causality, Kind, Table, DEFAULT_CONFIG, MAX_FMU_PAIRS,
    SIGNALS,
};
use crate::guard::{self, Data, GuardConfig, Model};
use crate::testkit::{scenario_a, slices, Fmu, Sample};
use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

pub(super) type Messages = Mutex<Vec<(fmi2Status, String, String)>>;

/// Records every logger call in the `Messages` behind `env`.
extern "C" fn record(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    _format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: `env` is the `Messages` a `Slave` owns; the strings are the FMU's.
    let (log, cat, msg) = unsafe {
        (
            &*(env as *const Messages),
            CStr::from_ptr(category).to_string_lossy().into_owned(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push((status, cat, msg));
}

pub(super) fn callbacks(log: &Messages) -> fmi2CallbackFunctions {
    // SAFETY (of the transmute): stable Rust cannot define a C-variadic function. The FMU
    // calls the logger with exactly one variadic argument (a pointer, for "%s"), and on the
    // x86-64 System V ABI such a call passes its arguments as a fixed six-argument call does.
    let logger = unsafe {
        std::mem::transmute::<
            extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                fmi2String,
            ),
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record)
    };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Messages as *mut c_void,
    }
}

fn vr(name: &str) -> u32 {
    variables()
        .into_iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// A co-simulation instance driven through the C functions. Fields drop in order: the
/// instance (freed by its driver) before the messages its logger writes to.
struct Slave {
    c: fmi2Component,
    fmu: Fmu,
    log: Box<Messages>,
}

impl Slave {
    fn try_new(guid: &str, fmu_type: fmi2Type, logging_on: bool) -> (fmi2Component, Box<Messages>) {
        let log = Box::new(Messages::default());
        let cb = callbacks(&log);
        let (name, guid) = (CString::new("guard").unwrap(), CString::new(guid).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                FMI2_FALSE,
                logging_on as fmi2Boolean,
            )
        };
        (c, log)
    }

    fn new(logging_on: bool) -> Self {
        let (c, log) = Self::try_new(guid(), FMI2_CO_SIMULATION, logging_on);
        // SAFETY: a fresh instance of the PUMA FMU, owned by the driver from here on.
        let fmu = unsafe { Fmu::from_raw(c, &Table::puma()) }.unwrap();
        Self { c, fmu, log }
    }

    fn inst(&self) -> &Instance {
        unsafe { &*(self.c as *const Instance) }
    }

    fn enter(&self) {
        assert_eq!(
            unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) },
            fmi2Status::fmi2OK
        );
        assert_eq!(
            unsafe { fmi2EnterInitializationMode(self.c) },
            fmi2Status::fmi2OK
        );
    }

    fn init(&self) {
        self.fmu.initialize().unwrap();
    }

    fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    fn set_inputs(&self, u: &[[f64; 6]; 4]) {
        self.fmu.set_inputs(u).unwrap();
    }

    /// Every Real output, in the table's order.
    fn outputs(&self) -> Vec<f64> {
        self.fmu.outputs().unwrap()
    }

    fn messages(&self) -> Vec<(fmi2Status, String, String)> {
        self.log.lock().unwrap().clone()
    }

    /// The last message, asserting it has `status` and mentions `needle`.
    fn assert_logged(&self, status: fmi2Status, needle: &str) {
        let m = self.messages();
        let (s, _, msg) = m.last().expect("a log message");
        assert_eq!(*s, status, "{msg}");
        assert!(msg.contains(needle), "'{msg}' should mention '{needle}'");
    }
}

/// The Real outputs of `guard::step`'s output `o` for inputs `u`, as the FMU returns them.
/// Its step ran on `data`, from which the pair slots are ranked.
fn rust_outputs(u: &[[f64; 6]; 4], o: &guard::Output, model: &Model, data: &mut Data) -> Vec<f64> {
    Sample::of_step(slices(u), o)
        .real_outputs_after(&Table::puma(), model, data)
        .unwrap()
}

#[test]
fn committed_model_description_matches_the_table() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/modelDescription/modelDescription.xml"
    );
    let committed = std::fs::read_to_string(path).expect("modelDescription/ is committed");
    assert!(
        committed == xml(),
        "modelDescription/modelDescription.xml differs from the variable table: run `cargo fmu`"
    );
}

#[test]
fn table_has_consecutive_unique_value_references_and_the_issue_variables() {
    let vars = variables();
    for (i, v) in vars.iter().enumerate() {
        assert_eq!(v.vr as usize, i, "{}", v.name);
    }
    let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), vars.len());
    let count = |c: Causality| vars.iter().filter(|v| v.signal.causality == c).count();
    assert_eq!(count(Causality::Input), 24);
    // Then `pair_count` and 4 pair slots: distance, signed distance, normal, p1, p2, the
    // Jacobian row (12 joints) and two links.
    assert_eq!(
        count(Causality::Output),
        12 + 1 + 6 + 1 + 3 + 2 + 3 + 1 + 4 * (2 + 9 + 12 + 2)
    );
    assert_eq!(count(Causality::Parameter), 12);
    assert!(signals().eq(Table::puma().signals().iter().take(SIGNALS.len())));
    for s in Table::puma().signals() {
        assert!(!s.description.is_empty(), "{}", s.name);
        assert_eq!(
            s.start.is_some(),
            s.causality != Causality::Output,
            "{}",
            s.name
        );
        if s.kind == Kind::Real {
            assert!(s.unit.is_some(), "{} needs a unit", s.name);
        }
    }
}

#[test]
fn parameter_starts_are_the_library_defaults() {
    assert_eq!(DEFAULT_CONFIG, GuardConfig::default());
    assert_eq!(
        super::instance::Values::start().config(),
        GuardConfig::default()
    );
}

#[test]
fn guid_changes_with_any_row_of_the_table() {
    assert_eq!(guid_of(Table::puma().signals()), guid());
    // Without pair slots the table is the one before them, GUID included.
    assert_eq!(guid_of(&SIGNALS), Table::puma_with_pairs(0).unwrap().guid());
    let guids: std::collections::BTreeSet<String> = (0..=MAX_FMU_PAIRS)
        .map(|k| Table::puma_with_pairs(k).unwrap().guid().to_string())
        .collect();
    assert_eq!(guids.len(), MAX_FMU_PAIRS + 1, "each K has its GUID");
    assert!(Table::puma_with_pairs(MAX_FMU_PAIRS + 1).is_err());
    let guid = || guid_of(&SIGNALS);
    let mut t = SIGNALS;
    t[36 / 6].description = "something else";
    assert_ne!(guid_of(&t), guid());
    let mut t = SIGNALS;
    t[0].unit = Some("deg");
    assert_ne!(guid_of(&t), guid());
}

#[test]
fn instantiate_refuses_another_guid_and_model_exchange_with_a_log_line() {
    let (c, log) = Slave::try_new(
        "{00000000-0000-0000-0000-000000000000}",
        FMI2_CO_SIMULATION,
        false,
    );
    assert!(c.is_null());
    let m = log.lock().unwrap();
    assert!(m.last().unwrap().2.contains("fmuGUID"), "{m:?}");
    drop(m);
    let (c, log) = Slave::try_new(guid(), FMI2_MODEL_EXCHANGE, false);
    assert!(c.is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("co-simulation"));
    assert!(unsafe {
        fmi2Instantiate(
            std::ptr::null(),
            1,
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    }
    .is_null());
}

#[test]
fn wrong_call_order_is_an_illegal_call_sequence_that_leaves_the_state() {
    let s = Slave::new(false);
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 0.0, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "illegal call sequence");
    assert_eq!(s.get_real(&[36]).0, fmi2Status::fmi2Error);
    assert_eq!(s.inst().phase, Phase::Instantiated);
    s.init();
    assert_eq!(
        unsafe { fmi2EnterInitializationMode(s.c) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(
        fmi2Status::fmi2Error,
        "fmi2EnterInitializationMode: illegal call sequence",
    );
    assert_eq!(unsafe { fmi2DoStep(s.c, 0.0, 1e-3, 1) }, fmi2Status::fmi2OK);
    assert_eq!(unsafe { fmi2CancelStep(s.c) }, fmi2Status::fmi2Error);
    assert_eq!(unsafe { fmi2Terminate(s.c) }, fmi2Status::fmi2OK);
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 1e-3, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "fmi2DoStep: illegal call sequence");
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
}

#[test]
fn fmu_steps_equal_the_rust_api_over_scenario_a() {
    let dt = 5e-3;
    let model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let s = Slave::new(false);
    s.enter();
    s.set_inputs(&scenario_a::inputs(0.0));
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    let mut closest = f64::INFINITY;
    let mut pushed = false;
    for k in 0..=2000 {
        let t = k as f64 * dt;
        let u = scenario_a::inputs(t);
        s.set_inputs(&u);
        let before = s.outputs();
        assert_eq!(unsafe { fmi2DoStep(s.c, t, dt, 1) }, fmi2Status::fmi2OK);
        let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
        if k == 0 {
            // Initialization showed the response to the start inputs without a sample, at the
            // default experiment's step.
            let mut fresh = Data::new(&model);
            let init = super::instance::INIT_DT;
            let i = guard::step(&model, &mut fresh, init, &u[0], &u[1], &u[2], &u[3]).unwrap();
            assert_eq!(before, rust_outputs(&u, &i, &model, &mut fresh));
        }
        assert_eq!(
            s.outputs(),
            rust_outputs(&u, &o, &model, &mut data),
            "t = {t}"
        );
        closest = closest.min(o.distance);
        pushed |= o.repulsion.force > 0.0;
    }
    assert!(
        pushed && closest < DEFAULT_CONFIG.d0,
        "scenario A must bring the guard into action"
    );
}

#[test]
fn nan_input_is_refused_naming_the_variable_and_outputs_stay_valid() {
    let s = Slave::new(false);
    s.init();
    s.set_inputs(&scenario_a::inputs(0.0));
    assert_eq!(unsafe { fmi2DoStep(s.c, 0.0, 1e-3, 1) }, fmi2Status::fmi2OK);
    let outputs = s.outputs();
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2GetFMUstate(s.c, &mut state) },
        fmi2Status::fmi2OK
    );
    let q2 = vr("arm1.q[2]");
    assert_eq!(
        s.set_real(&[0, q2], &[0.1, f64::NAN]),
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "arm1.q[2]");
    assert_eq!(
        s.inst().values().real[0],
        0.0,
        "nothing of a refused call is set"
    );
    assert_eq!(s.outputs(), outputs);
    assert_eq!(s.inst().phase, Phase::Error);
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 1e-3, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
    assert_eq!(s.set_real(&[q2], &[f64::INFINITY]), fmi2Status::fmi2Error);
    // Recovery as the standard describes: restore a state saved before the error.
    assert_eq!(unsafe { fmi2SetFMUstate(s.c, state) }, fmi2Status::fmi2OK);
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 1e-3, 1e-3, 1) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2FreeFMUstate(s.c, &mut state) },
        fmi2Status::fmi2OK
    );
    assert!(state.is_null());
}

#[test]
fn wrong_value_references_and_types_are_errors_with_a_log_line() {
    let s = Slave::new(false);
    s.init();
    assert_eq!(s.get_real(&[999]).0, fmi2Status::fmi2Error);
    s.assert_logged(fmi2Status::fmi2Error, "unknown value reference 999");
    s.init_again();
    let mut i = [0i32];
    let link1 = vr("link1");
    assert_eq!(
        unsafe { fmi2GetInteger(s.c, [36].as_ptr(), 1, i.as_mut_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "distance of type Real, not Integer");
    s.init_again();
    assert_eq!(
        unsafe { fmi2GetInteger(s.c, [link1].as_ptr(), 1, i.as_mut_ptr()) },
        fmi2Status::fmi2OK
    );
    assert_eq!(s.set_real(&[36], &[1.0]), fmi2Status::fmi2Error);
    s.assert_logged(
        fmi2Status::fmi2Error,
        "distance (value reference 36) is an output",
    );
    s.init_again();
    // The gains are tunable (see `tunable_parameters_*`); the base pose stays fixed.
    assert_eq!(
        s.set_real(&[vr("arm2.base.x")], &[1.0]),
        fmi2Status::fmi2Error
    );
    s.assert_logged(
        fmi2Status::fmi2Error,
        "arm2.base.x (value reference 54) is a fixed parameter",
    );
    s.init_again();
    let mode = vr("distance_mode");
    assert_eq!(
        unsafe { fmi2SetInteger(s.c, [mode].as_ptr(), 1, [1].as_ptr()) },
        fmi2Status::fmi2Error
    );
    s.init_again();
    let mut b = [0];
    assert_eq!(
        unsafe { fmi2SetBoolean(s.c, [vr("collision")].as_ptr(), 1, b.as_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(
        fmi2Status::fmi2Error,
        "collision (value reference 47) is an output",
    );
    s.init_again();
    assert_eq!(
        unsafe { fmi2GetBoolean(s.c, [vr("collision")].as_ptr(), 1, b.as_mut_ptr()) },
        fmi2Status::fmi2OK
    );
    let mut st = [std::ptr::null::<i8>()];
    assert_eq!(
        unsafe { fmi2GetString(s.c, [0].as_ptr(), 1, st.as_mut_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "not a String variable");
    s.init_again();
    assert_eq!(
        unsafe { fmi2GetReal(s.c, std::ptr::null(), 1, [0.0].as_mut_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "vr[] is NULL");
    s.init_again();
    assert_eq!(
        unsafe { fmi2GetReal(s.c, std::ptr::null(), 0, std::ptr::null_mut()) },
        fmi2Status::fmi2OK
    );
}

impl Slave {
    /// Leaves the Error state of the previous refusal and initializes again.
    fn init_again(&self) {
        assert_eq!(unsafe { fmi2Reset(self.c) }, fmi2Status::fmi2OK);
        self.init();
    }
}

#[test]
fn parameters_apply_at_initialization_and_bad_ones_are_refused_there() {
    let s = Slave::new(false);
    s.enter();
    let mode = vr("distance_mode");
    assert_eq!(
        unsafe { fmi2SetInteger(s.c, [mode].as_ptr(), 1, [2].as_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(
        fmi2Status::fmi2Error,
        "distance_mode (value reference 58) = 2 is outside [0, 1]",
    );
    assert_eq!(unsafe { fmi2Reset(s.c) }, fmi2Status::fmi2OK);
    s.enter();
    assert_eq!(s.set_real(&[vr("d0")], &[-1.0]), fmi2Status::fmi2OK);
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(s.c) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "d0 must be finite and > 0");
    // A real change of parameters shows in the outputs: arm 2 moved away is farther.
    assert_eq!(unsafe { fmi2Reset(s.c) }, fmi2Status::fmi2OK);
    s.enter();
    let (_, near) = s.get_real(&[36]);
    assert_eq!(s.set_real(&[vr("arm2.base.y")], &[2.0]), fmi2Status::fmi2OK);
    let (status, far) = s.get_real(&[36]);
    assert_eq!(status, fmi2Status::fmi2OK);
    assert!(far[0] > near[0] + 1.0, "{far:?} vs {near:?}");
    assert_eq!(
        unsafe { fmi2SetInteger(s.c, [mode].as_ptr(), 1, [1].as_ptr()) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        s.inst().values().config().mode,
        crate::guard::DistanceMode::AllPairs
    );
}

#[test]
fn fmu_state_round_trips_in_memory_and_serialized() {
    let s = Slave::new(false);
    s.init();
    let dt = 1e-2;
    let run = |from: usize, to: usize| -> Vec<Vec<f64>> {
        (from..to)
            .map(|k| {
                let t = k as f64 * dt;
                s.set_inputs(&scenario_a::inputs(t));
                assert_eq!(unsafe { fmi2DoStep(s.c, t, dt, 0) }, fmi2Status::fmi2OK);
                s.outputs()
            })
            .collect()
    };
    run(0, 700);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2GetFMUstate(s.c, &mut state) },
        fmi2Status::fmi2OK
    );
    let first = run(700, 800);
    assert_eq!(unsafe { fmi2SetFMUstate(s.c, state) }, fmi2Status::fmi2OK);
    assert_eq!(run(700, 800), first, "a restored state replays exactly");

    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(s.c, state, &mut size) },
        fmi2Status::fmi2OK
    );
    let mut bytes = vec![0i8; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(s.c, state, bytes.as_mut_ptr(), size) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(s.c, state, bytes.as_mut_ptr(), size - 1) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "size");
    s.init_again();

    // Into a second, fresh instance: serialized states carry everything.
    let other = Slave::new(false);
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut restored) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2SetFMUstate(other.c, restored) },
        fmi2Status::fmi2OK
    );
    assert_eq!(other.inst().phase, Phase::StepComplete);
    let replay: Vec<Vec<f64>> = (700..800)
        .map(|k| {
            let t = k as f64 * dt;
            other.set_inputs(&scenario_a::inputs(t));
            assert_eq!(unsafe { fmi2DoStep(other.c, t, dt, 0) }, fmi2Status::fmi2OK);
            other.outputs()
        })
        .collect();
    assert_eq!(replay, first);

    // Every single-byte corruption is refused with a logged reason, and nothing is returned.
    for k in 0..size {
        for flip in [0x01i8, -1] {
            let mut corrupt = bytes.clone();
            corrupt[k] ^= flip;
            let mut bad: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                unsafe { fmi2DeSerializeFMUstate(other.c, corrupt.as_ptr(), size, &mut bad) },
                fmi2Status::fmi2Error,
                "byte {k} ^ {flip:#x} was accepted"
            );
            assert!(bad.is_null());
            let m = other.messages();
            let (st, _, msg) = m.last().expect("a log message");
            assert_eq!(*st, fmi2Status::fmi2Error);
            assert!(
                [
                    "not a state of this FMU",
                    "format version",
                    "checksum mismatch"
                ]
                .iter()
                .any(|r| msg.contains(r)),
                "byte {k}: {msg}"
            );
        }
    }
    // A version-1 blob (no checksum) is refused by its version.
    let mut v1 = bytes.clone();
    v1[7] = 1;
    let mut bad: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(other.c, v1.as_ptr(), size, &mut bad) },
        fmi2Status::fmi2Error
    );
    other.assert_logged(fmi2Status::fmi2Error, "format version 1");

    bytes[20] ^= 1;
    let mut bad: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut bad) },
        fmi2Status::fmi2Error
    );
    other.assert_logged(fmi2Status::fmi2Error, "not a state of this FMU");
    assert!(bad.is_null());
    for st in [&mut state, &mut restored] {
        assert_eq!(unsafe { fmi2FreeFMUstate(s.c, st) }, fmi2Status::fmi2OK);
    }
}

#[test]
fn reset_and_reinitialize_reproduce_a_fresh_instance() {
    let a = Slave::new(false);
    let trace = |s: &Slave| -> Vec<Vec<f64>> {
        s.init();
        (0..300)
            .map(|k| {
                let t = k as f64 * 0.03;
                s.set_inputs(&scenario_a::inputs(t));
                assert_eq!(unsafe { fmi2DoStep(s.c, t, 0.03, 1) }, fmi2Status::fmi2OK);
                s.outputs()
            })
            .collect()
    };
    let first = trace(&a);
    assert_eq!(unsafe { fmi2Reset(a.c) }, fmi2Status::fmi2OK);
    assert_eq!(a.inst().phase, Phase::Instantiated);
    assert_eq!(trace(&a), first);
}

#[test]
fn instances_are_independent() {
    let (a, b) = (Slave::new(false), Slave::new(false));
    a.enter();
    assert_eq!(a.set_real(&[vr("k1")], &[60.0]), fmi2Status::fmi2OK);
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(a.c) },
        fmi2Status::fmi2OK
    );
    b.init();
    let solo = Slave::new(false);
    solo.init();
    let mut differ = false;
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        for s in [&a, &b, &solo] {
            s.set_inputs(&scenario_a::inputs(t));
            assert_eq!(unsafe { fmi2DoStep(s.c, t, 0.01, 1) }, fmi2Status::fmi2OK);
        }
        assert_eq!(b.outputs(), solo.outputs());
        differ |= a.outputs() != b.outputs();
    }
    assert!(differ, "a's own k1 must show in its outputs");
}

#[test]
fn unsupported_functions_and_status_queries_return_their_documented_status() {
    let s = Slave::new(true);
    s.init();
    assert_eq!(
        unsafe {
            fmi2GetDirectionalDerivative(
                s.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "not supported");
    s.init_again();
    assert_eq!(
        unsafe {
            fmi2SetRealInputDerivatives(
                s.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null(),
            )
        },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "canInterpolateInputs");
    s.init_again();
    assert_eq!(
        unsafe {
            fmi2GetRealOutputDerivatives(
                s.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "maxOutputDerivativeOrder");
    s.init_again();
    let mut status = fmi2Status::fmi2OK;
    assert_eq!(
        unsafe { fmi2GetStatus(s.c, FMI2_DO_STEP_STATUS, &mut status) },
        fmi2Status::fmi2Discard
    );
    s.assert_logged(fmi2Status::fmi2Discard, "not available");
    assert_eq!(
        s.inst().phase,
        Phase::StepComplete,
        "a discard leaves the instance usable"
    );
    assert_eq!(unsafe { fmi2DoStep(s.c, 0.0, 0.25, 1) }, fmi2Status::fmi2OK);
    let mut t = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(s.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) },
        fmi2Status::fmi2OK
    );
    assert_eq!(t, 0.25);
    let mut b = FMI2_TRUE;
    assert_eq!(
        unsafe { fmi2GetBooleanStatus(s.c, FMI2_TERMINATED, &mut b) },
        fmi2Status::fmi2OK
    );
    assert_eq!(b, FMI2_FALSE);
    let mut i = 0;
    assert_eq!(
        unsafe { fmi2GetIntegerStatus(s.c, FMI2_DO_STEP_STATUS, &mut i) },
        fmi2Status::fmi2Discard
    );
    assert_eq!(
        unsafe { fmi2GetRealStatus(s.c, 42, &mut t) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "not an fmi2StatusKind");
}

#[test]
fn invalid_steps_are_errors() {
    let s = Slave::new(false);
    s.init();
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 0.0, 0.0, 1) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "communicationStepSize = 0");
    s.init_again();
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 0.5, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "currentCommunicationPoint = 0.5");
}

#[test]
fn debug_logging_filters_by_category_and_errors_always_pass() {
    let s = Slave::new(false);
    s.init();
    assert!(s.messages().is_empty(), "logging off: no traces");
    let cats = [c"logFmiCall".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(s.c, FMI2_TRUE, 1, cats.as_ptr()) },
        fmi2Status::fmi2OK
    );
    assert_eq!(unsafe { fmi2DoStep(s.c, 0.0, 1e-3, 1) }, fmi2Status::fmi2OK);
    let m = s.messages();
    assert!(
        m.iter().all(|(_, c, _)| c == "logFmiCall")
            && m.iter().any(|(_, _, t)| t.contains("fmi2DoStep")),
        "{m:?}"
    );
    assert_eq!(
        unsafe { fmi2SetDebugLogging(s.c, FMI2_FALSE, 0, std::ptr::null()) },
        fmi2Status::fmi2OK
    );
    let n = s.messages().len();
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 1e-3, 1e-3, 1) },
        fmi2Status::fmi2OK
    );
    assert_eq!(s.messages().len(), n);
    assert_eq!(
        unsafe { fmi2DoStep(s.c, 1.0, 1e-3, 1) },
        fmi2Status::fmi2Error
    );
    assert_eq!(
        s.messages().len(),
        n + 1,
        "errors are logged with logging off"
    );
    assert_eq!(s.messages()[n].1, "logStatusError");
    let bad = [c"logNoSuchThing".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(s.c, FMI2_TRUE, 1, bad.as_ptr()) },
        fmi2Status::fmi2Error
    );
    s.assert_logged(
        fmi2Status::fmi2Error,
        "unknown log category 'logNoSuchThing'",
    );
}

#[test]
fn contact_events_are_logged_under_log_events() {
    let s = Slave::new(true);
    s.init();
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        s.set_inputs(&scenario_a::inputs(t));
        assert_eq!(unsafe { fmi2DoStep(s.c, t, 0.01, 1) }, fmi2Status::fmi2OK);
    }
    let m = s.messages();
    assert!(
        m.iter()
            .any(|(_, c, t)| c == "logEvents" && t.contains("contact begins")),
        "{m:?}"
    );
}

#[test]
fn a_panic_inside_a_call_becomes_an_error_with_a_log_line() {
    let s = Slave::new(false);
    s.init();
    let status = unsafe {
        with_instance(
            s.c,
            "fmi2Test",
            super::state_machine::Call::DoStep,
            |_| -> Result<fmi2Status, Refusal> { panic!("boom") },
        )
    };
    assert_eq!(status, fmi2Status::fmi2Error);
    s.assert_logged(
        fmi2Status::fmi2Error,
        "fmi2Test: internal error (panic: boom)",
    );
    assert_eq!(s.inst().phase, Phase::Error);
    assert_eq!(unsafe { fmi2Reset(s.c) }, fmi2Status::fmi2OK);
}

#[test]
fn platform_and_version_strings() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()), c"2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()), c"default");
    }
}

/// The gains, `d0` and `force_cap` are tunable: set between steps, they act from the next
/// `fmi2DoStep` on, as a Rust model retuned at that sample (no rebuild: the same geometry and
/// warm starts); a value the guard refuses is refused at the set, and nothing changes.
#[test]
fn tunable_parameters_take_effect_at_the_next_step() {
    let dt = 5e-3;
    let s = Slave::new(false);
    s.init();
    let mut model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let tuned = crate::guard::Gains {
        k1: 60.0,
        k2: 20.0,
        k3: -2.0,
    };
    let names = ["k1", "k2", "k3", "d0", "force_cap"];
    let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
    let mut acted = false;
    for k in 0..1500 {
        let t = k as f64 * dt;
        if k == 1100 {
            let vals = [tuned.k1, tuned.k2, tuned.k3, 0.5, 300.0];
            assert_eq!(s.set_real(&vrs, &vals), fmi2Status::fmi2OK);
            model.retune(tuned, 0.5, 300.0).unwrap();
        }
        let u = scenario_a::inputs(t);
        s.set_inputs(&u);
        assert_eq!(unsafe { fmi2DoStep(s.c, t, dt, 1) }, fmi2Status::fmi2OK);
        let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
        assert_eq!(
            s.outputs(),
            rust_outputs(&u, &o, &model, &mut data),
            "t = {t}"
        );
        acted |= k >= 1100 && o.repulsion.force > 0.0;
    }
    assert!(acted, "the retuned law must act");
    assert_eq!(
        s.set_real(&[vr("force_cap")], &[0.0]),
        fmi2Status::fmi2Error
    );
    s.assert_logged(fmi2Status::fmi2Error, "force_cap must be finite and > 0");
    assert_eq!(s.get_real(&[vr("force_cap")]).1, [300.0], "nothing was set");
    assert_eq!(s.inst().phase, Phase::Error);
}
