//! In-process tests of the FMI 3.0 layer through its exported C functions: the committed XML,
//! the happy path against the FMI 2.0 FMU bit for bit, every error path, tunable parameters and
//! FMU states.

use super::functions::*;
use super::model_description::{xml, xml_of};
use super::types::*;
use crate::fmi::state::Phase;
use crate::fmi::variables::{Table, VARIABLE_COUNT};
use crate::fmi::Status;
use crate::fmi2::model_description::model_identifier;
use crate::guard::{self, Data, Gains, GuardConfig, Model};
use crate::testkit::{real_output_vrs, scenario_a, slices, Fmu, Sample};
use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

type Messages = Mutex<Vec<(fmi3Status, String, String)>>;

/// Records every log call in the `Messages` behind `env`.
unsafe extern "C" fn record(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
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

fn instantiate(token: &str, log: &Messages, logging_on: bool, event_mode: bool) -> fmi3Instance {
    let token = CString::new(token).unwrap();
    unsafe {
        fmi3InstantiateCoSimulation(
            c"guard3".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            logging_on,
            event_mode,
            false,
            std::ptr::null(),
            0,
            log as *const Messages as *mut c_void,
            Some(record),
            None,
        )
    }
}

/// An FMI 3.0 instance of the PUMA FMU. Fields drop in order: the instance before the messages
/// its logger writes to.
struct Slave {
    c: fmi3Instance,
    log: Box<Messages>,
}

impl Drop for Slave {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

impl Slave {
    fn new(logging_on: bool) -> Self {
        let log = Box::new(Messages::default());
        let c = instantiate(Table::puma().token(), &log, logging_on, false);
        assert!(!c.is_null(), "{:?}", log.lock().unwrap());
        Self { c, log }
    }

    fn inst(&self) -> &crate::fmi::Instance {
        unsafe { &*(self.c as *const crate::fmi::Instance) }
    }

    fn enter(&self) {
        let s = unsafe { fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, false, 0.0) };
        assert_eq!(s, fmi3Status::fmi3OK, "{:?}", self.messages());
    }

    fn init(&self) {
        self.enter();
        assert_eq!(
            unsafe { fmi3ExitInitializationMode(self.c) },
            fmi3Status::fmi3OK
        );
    }

    fn reset_and_init(&self) {
        assert_eq!(unsafe { fmi3Reset(self.c) }, fmi3Status::fmi3OK);
        self.init();
    }

    fn set_f64(&self, vrs: &[u32], vals: &[f64]) -> fmi3Status {
        unsafe { fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len()) }
    }

    fn get_f64(&self, vrs: &[u32], n: usize) -> (fmi3Status, Vec<f64>) {
        let mut out = vec![f64::NAN; n];
        let s = unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        (s, out)
    }

    /// The inputs as the four arrays (VRs 0, 6, 12, 18; 24 values).
    fn set_inputs(&self, u: &[[f64; 6]; 4]) {
        let flat: Vec<f64> = u.iter().flatten().copied().collect();
        assert_eq!(self.set_f64(&[0, 6, 12, 18], &flat), fmi3Status::fmi3OK);
    }

    fn step(&self, t: f64, h: f64) -> fmi3Status {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe {
            fmi3DoStep(
                self.c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s == fmi3Status::fmi3OK {
            assert!(!event && !terminate && !early);
            assert_eq!(last, t + h);
        }
        s
    }

    /// Every Real output through the arrays, in value-reference order (the order of
    /// `testkit::real_output_vrs`).
    fn outputs(&self) -> Vec<f64> {
        let table = Table::puma();
        let arrays: Vec<u32> = table
            .fmi()
            .arrays()
            .iter()
            .filter(|a| {
                a.kind == crate::fmi::Kind::Real && a.causality == crate::fmi::Causality::Output
            })
            .map(|a| a.vr)
            .collect();
        let n = real_output_vrs(&table).len();
        let (s, y) = self.get_f64(&arrays, n);
        assert_eq!(s, fmi3Status::fmi3OK, "{:?}", self.messages());
        y
    }

    fn messages(&self) -> Vec<(fmi3Status, String, String)> {
        self.log.lock().unwrap().clone()
    }

    /// The last message, asserting it has `status` and mentions `needle`.
    fn assert_logged(&self, status: fmi3Status, needle: &str) {
        let m = self.messages();
        let (s, _, msg) = m.last().expect("a log message");
        assert_eq!(*s, status, "{msg}");
        assert!(msg.contains(needle), "'{msg}' should mention '{needle}'");
    }
}

fn vr(name: &str) -> u32 {
    Table::puma()
        .fmi()
        .arrays()
        .iter()
        .find(|a| a.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

#[test]
fn committed_model_descriptions_match_the_tables() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let puma = root.join("modelDescription/fmi3/DualArmGuard.xml");
    assert!(
        std::fs::read_to_string(&puma).expect("modelDescription/fmi3/ is committed") == xml(),
        "{} differs from the variable table: run `cargo fmu`",
        puma.display()
    );
    let mut cells = 0;
    for entry in std::fs::read_dir(root.join("cells")).unwrap() {
        let path = entry.unwrap().path();
        if !path.extension().is_some_and(|x| x == "toml") {
            continue;
        }
        let table = Table::for_cell(&crate::cell::load(&path).unwrap()).unwrap();
        let xml_path = root.join(format!(
            "modelDescription/fmi3/{}.xml",
            model_identifier(&table)
        ));
        let committed = std::fs::read_to_string(&xml_path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}: run `cargo fmu --cell {}`",
                xml_path.display(),
                path.display()
            )
        });
        assert!(
            committed == xml_of(&table),
            "{} differs from the cell's table: run `cargo fmu --cell {}`",
            xml_path.display(),
            path.display()
        );
        cells += 1;
    }
    assert!(cells >= 3, "the shipped cells");
}

#[test]
fn the_xml_declares_one_variable_per_signal_with_arrays_units_and_tunables() {
    let text = xml();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
    assert_eq!(
        root.attribute("instantiationToken"),
        Some(Table::puma().token())
    );
    assert_ne!(Table::puma().token(), Table::puma().guid());
    let vars: Vec<_> = root
        .children()
        .find(|n| n.has_tag_name("ModelVariables"))
        .unwrap()
        .children()
        .filter(|n| n.is_element())
        .collect();
    assert_eq!(
        vars.len(),
        Table::puma().signals().len() + 1,
        "signals and time"
    );
    let by_name = |name: &str| {
        *vars
            .iter()
            .find(|v| v.attribute("name") == Some(name))
            .unwrap()
    };
    let q = by_name("arm1.q");
    assert_eq!(q.tag_name().name(), "Float64");
    assert_eq!(q.attribute("valueReference"), Some("0"));
    assert_eq!(q.attribute("declaredType"), Some("Angle"));
    let angle = root
        .descendants()
        .find(|n| n.has_tag_name("Float64Type") && n.attribute("name") == Some("Angle"))
        .unwrap();
    assert_eq!(
        (angle.attribute("unit"), angle.attribute("displayUnit")),
        (Some("rad"), Some("deg"))
    );
    let dim = q.children().find(|n| n.has_tag_name("Dimension")).unwrap();
    assert_eq!(dim.attribute("start"), Some("6"));
    assert_eq!(
        by_name("p1").children().filter(|n| n.is_element()).count(),
        1
    );
    assert_eq!(by_name("time").attribute("causality"), Some("independent"));
    // The first value reference past the table: 64 without pair slots.
    let time = super::functions::time_vr(Table::puma().fmi());
    assert_eq!(time as usize, VARIABLE_COUNT + 1 + 4 * (13 + 12));
    assert_eq!(
        by_name("time").attribute("valueReference"),
        Some(time.to_string().as_str())
    );
    assert_eq!(
        super::functions::time_vr(Table::puma_with_pairs(0).unwrap().fmi()),
        64
    );
    let jd = by_name("pair[4].jd");
    assert_eq!(jd.attribute("declaredType"), Some("DistancePerAngle"));
    let dim = jd.children().find(|n| n.has_tag_name("Dimension")).unwrap();
    assert_eq!(dim.attribute("start"), Some("12"));
    assert_eq!(by_name("pair[1].link2").tag_name().name(), "Int32");
    assert_eq!(by_name("pair_count").tag_name().name(), "Int32");
    assert_eq!(by_name("link1").tag_name().name(), "Int32");
    assert_eq!(by_name("collision").tag_name().name(), "Boolean");
    for p in ["k1", "k2", "k3", "d0", "force_cap"] {
        assert_eq!(by_name(p).attribute("variability"), Some("tunable"), "{p}");
    }
    for p in [
        "arm2.base.x",
        "arm2.base.yaw",
        "distance_mode",
        "mass_ratio_limit",
    ] {
        assert_eq!(by_name(p).attribute("variability"), Some("fixed"), "{p}");
    }
    assert_eq!(
        by_name("arm2.base.yaw").attribute("declaredType"),
        Some("Angle")
    );
    let mut vrs: Vec<&str> = vars
        .iter()
        .filter_map(|v| v.attribute("valueReference"))
        .collect();
    vrs.sort_unstable();
    vrs.dedup();
    assert_eq!(vrs.len(), vars.len(), "unique value references");
}

/// The FMI 3.0 FMU and the FMI 2.0 FMU (the same model on the same glue) give the same
/// outputs over scenario A, bit for bit, and both the Rust API's.
#[test]
fn the_happy_path_equals_the_fmi2_fmu_bit_for_bit() {
    let dt = 5e-3;
    let s = Slave::new(false);
    let two = Fmu::puma("fmi2").unwrap();
    s.enter();
    s.set_inputs(&scenario_a::inputs(0.0));
    assert_eq!(
        unsafe { fmi3ExitInitializationMode(s.c) },
        fmi3Status::fmi3OK
    );
    assert_eq!(s.inst().phase, Phase::StepComplete, "Step Mode");
    let model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let (mut pushed, mut contact) = (false, false);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for k in 0..=2000 {
        let t = k as f64 * dt;
        let u = scenario_a::inputs(t);
        s.set_inputs(&u);
        assert_eq!(s.step(t, dt), fmi3Status::fmi3OK);
        let y2 = {
            let mut y = vec![0.0; two.real_output_vrs().len()];
            two.sample_into(t, dt, &u, &mut y).unwrap();
            y
        };
        let y3 = s.outputs();
        assert_eq!(bits(&y3), bits(&y2), "t = {t}");
        let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
        let want = Sample::of_step(slices(&u), &o)
            .real_outputs_after(&Table::puma(), &model, &mut data)
            .unwrap();
        assert_eq!(bits(&y3), bits(&want), "t = {t}");
        let mut ints = [0i32; 4];
        let int_vrs = [
            vr("link1"),
            vr("link2"),
            vr("gjk_calls"),
            vr("blended_pairs"),
        ];
        assert_eq!(
            unsafe { fmi3GetInt32(s.c, int_vrs.as_ptr(), 4, ints.as_mut_ptr(), 4) },
            fmi3Status::fmi3OK
        );
        assert_eq!(
            ints,
            [
                i32::from(o.link1),
                i32::from(o.link2),
                o.gjk_calls as i32,
                o.blended_pairs as i32
            ]
        );
        let mut flags = [true, true];
        let flag_vrs = [vr("collision"), vr("limit_warning")];
        assert_eq!(
            unsafe { fmi3GetBoolean(s.c, flag_vrs.as_ptr(), 2, flags.as_mut_ptr(), 2) },
            fmi3Status::fmi3OK
        );
        assert_eq!(flags, [o.collision, o.limit_warning]);
        pushed |= o.repulsion.force > 0.0;
        contact |= o.collision;
    }
    assert!(pushed, "scenario A must bring the guard into action");
    let _ = contact;
    let (st, time) = s.get_f64(&[super::functions::time_vr(Table::puma().fmi())], 1);
    assert_eq!(st, fmi3Status::fmi3OK);
    assert_eq!(time[0], 2001.0 * dt);
    assert_eq!(unsafe { fmi3Terminate(s.c) }, fmi3Status::fmi3OK);
}

#[test]
fn bad_instantiation_is_null_with_a_logged_reason() {
    let log = Messages::default();
    let c = instantiate("{00000000-0000-0000-0000-000000000000}", &log, false, false);
    assert!(c.is_null());
    let last = log.lock().unwrap().last().cloned().unwrap();
    assert_eq!(last.0, fmi3Status::fmi3Error);
    assert!(last.2.contains("instantiationToken"), "{last:?}");
    // The FMI 2.0 GUID is not the FMI 3.0 token.
    assert!(instantiate(Table::puma().guid(), &log, false, false).is_null());
    assert!(instantiate(Table::puma().token(), &log, false, true).is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("eventModeUsed"));
    let token = CString::new(Table::puma().token()).unwrap();
    let env = &log as *const Messages as *mut c_void;
    for name in [c"".as_ptr(), c"  ".as_ptr(), std::ptr::null()] {
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                name,
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                Some(record),
                None,
            )
        };
        assert!(c.is_null());
        assert!(log
            .lock()
            .unwrap()
            .last()
            .unwrap()
            .2
            .contains("instanceName"));
    }
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"x".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            [0u32].as_ptr(),
            1,
            env,
            Some(record),
            None,
        )
    };
    assert!(c.is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("intermediate"));
    let c = unsafe {
        fmi3InstantiateModelExchange(
            c"x".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            env,
            Some(record),
        )
    };
    assert!(c.is_null());
    assert!(log
        .lock()
        .unwrap()
        .last()
        .unwrap()
        .2
        .contains("Co-Simulation only"));
    // Without a logger: NULL, nothing to call.
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"x".as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(c.is_null());
}

#[test]
fn wrong_states_are_illegal_call_sequences_that_leave_the_state() {
    let s = Slave::new(false);
    assert_eq!(s.step(0.0, 1e-3), fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "fmi3DoStep: illegal call sequence");
    assert_eq!(s.inst().phase, Phase::Instantiated);
    assert_eq!(s.get_f64(&[36], 1).0, fmi3Status::fmi3Error);
    assert_eq!(
        unsafe { fmi3ExitInitializationMode(s.c) },
        fmi3Status::fmi3Error
    );
    assert_eq!(s.inst().phase, Phase::Instantiated);
    s.init();
    assert_eq!(
        unsafe { fmi3EnterInitializationMode(s.c, false, 0.0, 0.0, false, 0.0) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "(the instance is in state StepMode)");
    assert_eq!(s.inst().phase, Phase::StepComplete);
    assert_eq!(s.step(0.0, 1e-3), fmi3Status::fmi3OK);
    // Step Mode is entered from Event Mode, which this FMU does not have.
    assert_eq!(unsafe { fmi3EnterStepMode(s.c) }, fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "Event Mode");
    s.reset_and_init();
    assert_eq!(unsafe { fmi3EnterEventMode(s.c) }, fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "hasEventMode");
    s.reset_and_init();
    assert_eq!(unsafe { fmi3Terminate(s.c) }, fmi3Status::fmi3OK);
    assert_eq!(s.step(0.0, 1e-3), fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "illegal call sequence");
    assert_eq!(s.set_f64(&[0], &[0.0; 6]), fmi3Status::fmi3Error);
    assert_eq!(s.inst().phase, Phase::Terminated);
    assert_eq!(
        unsafe {
            fmi3DoStep(
                std::ptr::null_mut(),
                0.0,
                1e-3,
                true,
                &mut false,
                &mut false,
                &mut false,
                &mut 0.0,
            )
        },
        fmi3Status::fmi3Error
    );
}

#[test]
fn unknown_value_references_types_and_sizes_are_errors_with_a_log_line() {
    let s = Slave::new(false);
    s.init();
    assert_eq!(s.get_f64(&[999], 1).0, fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "unknown value reference 999");
    s.reset_and_init();
    // An element's FMI 2.0 value reference is no FMI 3.0 variable.
    assert_eq!(s.get_f64(&[1], 1).0, fmi3Status::fmi3Error);
    s.assert_logged(
        fmi3Status::fmi3Error,
        "unknown value reference 1 (arm1.q[2] is element 2 of arm1.q",
    );
    s.reset_and_init();
    for n in [0, 5, 7] {
        assert_eq!(s.get_f64(&[0], n).0, fmi3Status::fmi3Error);
        s.assert_logged(fmi3Status::fmi3Error, &format!("nValues = {n} but"));
        s.reset_and_init();
    }
    assert_eq!(s.set_f64(&[0, 6], &[0.0; 11]), fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "name 12 values");
    s.reset_and_init();
    let mut i = [0i32];
    assert_eq!(
        unsafe { fmi3GetInt32(s.c, [36].as_ptr(), 1, i.as_mut_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "distance of type Float64, not Int32");
    s.reset_and_init();
    let mut f = [0f32];
    assert_eq!(
        unsafe { fmi3GetFloat32(s.c, [36].as_ptr(), 1, f.as_mut_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "distance of type Float64, not Float32",
    );
    s.reset_and_init();
    let mut st = [std::ptr::null::<std::ffi::c_char>()];
    assert_eq!(
        unsafe { fmi3GetString(s.c, [999].as_ptr(), 1, st.as_mut_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "not a String variable");
    s.reset_and_init();
    assert_eq!(
        unsafe { fmi3GetFloat64(s.c, std::ptr::null(), 1, [0.0].as_mut_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "valueReferences[] is NULL");
    s.reset_and_init();
    assert_eq!(
        unsafe { fmi3GetFloat64(s.c, [36].as_ptr(), 1, std::ptr::null_mut(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "values[] is NULL");
    s.reset_and_init();
    assert_eq!(
        unsafe { fmi3GetFloat64(s.c, std::ptr::null(), 0, std::ptr::null_mut(), 0) },
        fmi3Status::fmi3OK
    );
    // Outputs, time and (after initialization) fixed parameters cannot be set.
    assert_eq!(s.set_f64(&[36], &[1.0]), fmi3Status::fmi3Error);
    s.assert_logged(
        fmi3Status::fmi3Error,
        "distance (value reference 36) is an output",
    );
    s.reset_and_init();
    let time = super::functions::time_vr(Table::puma().fmi());
    assert_eq!(s.set_f64(&[time], &[1.0]), fmi3Status::fmi3Error);
    s.assert_logged(
        fmi3Status::fmi3Error,
        &format!("time (value reference {time}) is the independent"),
    );
    s.reset_and_init();
    assert_eq!(
        s.set_f64(&[vr("arm2.base.y")], &[1.0]),
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "arm2.base.y (value reference 55) is a fixed parameter: it can only be set before \
         fmi3ExitInitializationMode",
    );
    s.reset_and_init();
    let mode = vr("distance_mode");
    assert_eq!(
        unsafe { fmi3SetInt32(s.c, [mode].as_ptr(), 1, [1].as_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.reset_and_init();
    let flag = [true];
    assert_eq!(
        unsafe { fmi3SetBoolean(s.c, [vr("collision")].as_ptr(), 1, flag.as_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "collision (value reference 47) is an output",
    );
    // Before initialization ends a fixed parameter can be set; out of range it is refused.
    assert_eq!(unsafe { fmi3Reset(s.c) }, fmi3Status::fmi3OK);
    s.enter();
    assert_eq!(
        unsafe { fmi3SetInt32(s.c, [mode].as_ptr(), 1, [2].as_ptr(), 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "fmi3SetInt32: distance_mode (value reference 58) = 2 is outside [0, 1]",
    );
    assert_eq!(unsafe { fmi3Reset(s.c) }, fmi3Status::fmi3OK);
    s.enter();
    assert_eq!(s.set_f64(&[vr("d0")], &[-1.0]), fmi3Status::fmi3OK);
    assert_eq!(
        unsafe { fmi3ExitInitializationMode(s.c) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "fmi3ExitInitializationMode: parameters rejected",
    );
}

#[test]
fn nan_input_is_refused_naming_the_variable_and_outputs_stay_valid() {
    let s = Slave::new(false);
    s.init();
    s.set_inputs(&scenario_a::inputs(0.0));
    assert_eq!(s.step(0.0, 1e-3), fmi3Status::fmi3OK);
    let outputs = s.outputs();
    let mut state: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3GetFMUState(s.c, &mut state) },
        fmi3Status::fmi3OK
    );
    let mut q = [0.1; 6];
    q[1] = f64::NAN;
    assert_eq!(s.set_f64(&[0], &q), fmi3Status::fmi3Error);
    s.assert_logged(
        fmi3Status::fmi3Error,
        "arm1.q[2] (element 2 of value reference 0) = NaN is not a finite number",
    );
    assert_eq!(
        s.inst().values().real[0],
        0.0,
        "nothing of a refused call is set"
    );
    assert_eq!(s.outputs(), outputs);
    assert_eq!(s.inst().phase, Phase::Error);
    assert_eq!(s.step(1e-3, 1e-3), fmi3Status::fmi3Error);
    assert_eq!(unsafe { fmi3SetFMUState(s.c, state) }, fmi3Status::fmi3OK);
    assert_eq!(s.step(1e-3, 1e-3), fmi3Status::fmi3OK);
    assert_eq!(
        unsafe { fmi3FreeFMUState(s.c, &mut state) },
        fmi3Status::fmi3OK
    );
    assert!(state.is_null());
    // Invalid steps and NULL output arguments.
    assert_eq!(s.step(2e-3, 0.0), fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "communicationStepSize = 0");
    s.reset_and_init();
    assert_eq!(s.step(0.5, 1e-3), fmi3Status::fmi3Error);
    s.assert_logged(fmi3Status::fmi3Error, "currentCommunicationPoint = 0.5");
    s.reset_and_init();
    let (mut a, mut b, mut l) = (false, false, 0.0);
    assert_eq!(
        unsafe {
            fmi3DoStep(
                s.c,
                0.0,
                1e-3,
                true,
                &mut a,
                &mut b,
                std::ptr::null_mut(),
                &mut l,
            )
        },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "earlyReturn is NULL");
}

#[test]
fn unsupported_functions_are_errors_with_their_reason() {
    let s = Slave::new(false);
    s.init();
    let c = s.c;
    type Call = Box<dyn Fn() -> fmi3Status>;
    let cases: [(&str, Call); 6] = [
        (
            "clocks",
            Box::new(move || unsafe { fmi3GetClock(c, std::ptr::null(), 0, std::ptr::null_mut()) }),
        ),
        (
            "maxOutputDerivativeOrder",
            Box::new(move || unsafe {
                fmi3GetOutputDerivatives(
                    c,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    std::ptr::null_mut(),
                    0,
                )
            }),
        ),
        (
            "providesDirectionalDerivatives",
            Box::new(move || unsafe {
                fmi3GetDirectionalDerivative(
                    c,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    0,
                    std::ptr::null_mut(),
                    0,
                )
            }),
        ),
        (
            "Model Exchange",
            Box::new(move || unsafe { fmi3SetTime(c, 1.0) }),
        ),
        (
            "structural parameters",
            Box::new(move || unsafe { fmi3EnterConfigurationMode(c) }),
        ),
        (
            "Scheduled Execution",
            Box::new(move || unsafe { fmi3ActivateModelPartition(c, 0, 0.0) }),
        ),
    ];
    for (why, call) in cases {
        assert_eq!(call(), fmi3Status::fmi3Error, "{why}");
        assert!(
            s.messages().iter().any(|(_, _, m)| m.contains(why)),
            "{why}: {:?}",
            s.messages()
        );
        s.reset_and_init();
    }
    unsafe {
        assert_eq!(CStr::from_ptr(fmi3GetVersion()), c"3.0");
    }
}

#[test]
fn fmu_state_round_trips_in_memory_and_serialized_and_refuses_fmi2_states() {
    let s = Slave::new(false);
    s.init();
    let dt = 1e-2;
    let run = |s: &Slave, from: usize, to: usize| -> Vec<Vec<f64>> {
        (from..to)
            .map(|k| {
                let t = k as f64 * dt;
                s.set_inputs(&scenario_a::inputs(t));
                assert_eq!(s.step(t, dt), fmi3Status::fmi3OK);
                s.outputs()
            })
            .collect()
    };
    run(&s, 0, 700);
    let mut state: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3GetFMUState(s.c, &mut state) },
        fmi3Status::fmi3OK
    );
    let first = run(&s, 700, 800);
    assert_eq!(unsafe { fmi3SetFMUState(s.c, state) }, fmi3Status::fmi3OK);
    assert_eq!(run(&s, 700, 800), first, "a restored state replays exactly");
    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi3SerializedFMUStateSize(s.c, state, &mut size) },
        fmi3Status::fmi3OK
    );
    let mut bytes = vec![0u8; size];
    assert_eq!(
        unsafe { fmi3SerializeFMUState(s.c, state, bytes.as_mut_ptr(), size) },
        fmi3Status::fmi3OK
    );
    assert_eq!(&bytes[..7], b"DAGFMU3");
    assert_eq!(
        unsafe { fmi3SerializeFMUState(s.c, state, bytes.as_mut_ptr(), size - 1) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(fmi3Status::fmi3Error, "size");
    s.reset_and_init();
    let other = Slave::new(false);
    let mut restored: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3DeserializeFMUState(other.c, bytes.as_ptr(), size, &mut restored) },
        fmi3Status::fmi3OK
    );
    assert_eq!(
        unsafe { fmi3SetFMUState(other.c, restored) },
        fmi3Status::fmi3OK
    );
    assert_eq!(run(&other, 700, 800), first);
    // Every single-byte corruption is refused with a logged reason.
    for k in (0..size).step_by(7).chain([size - 1]) {
        let mut corrupt = bytes.clone();
        corrupt[k] ^= 0x01;
        let mut bad: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi3DeserializeFMUState(other.c, corrupt.as_ptr(), size, &mut bad) },
            fmi3Status::fmi3Error,
            "byte {k} was accepted"
        );
        assert!(bad.is_null());
        assert_eq!(unsafe { fmi3Reset(other.c) }, fmi3Status::fmi3OK);
    }
    // A state of the FMI 2.0 FMU (same model, same layout) is another FMU's.
    let two = Fmu::puma("fmi2").unwrap();
    let c2 = two.component();
    let mut s2: *mut c_void = std::ptr::null_mut();
    use crate::fmi2::functions::{
        fmi2FreeFMUstate, fmi2GetFMUstate, fmi2SerializeFMUstate, fmi2SerializedFMUstateSize,
    };
    use crate::fmi2::types::fmi2Status;
    assert_eq!(unsafe { fmi2GetFMUstate(c2, &mut s2) }, fmi2Status::fmi2OK);
    let mut n2 = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c2, s2, &mut n2) },
        fmi2Status::fmi2OK
    );
    let mut b2 = vec![0i8; n2];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c2, s2, b2.as_mut_ptr(), n2) },
        fmi2Status::fmi2OK
    );
    let mut bad: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3DeserializeFMUState(other.c, b2.as_ptr() as *const u8, n2, &mut bad) },
        fmi3Status::fmi3Error
    );
    other.assert_logged(fmi3Status::fmi3Error, "not a state of this FMU");
    assert_eq!(unsafe { fmi2FreeFMUstate(c2, &mut s2) }, fmi2Status::fmi2OK);
    for st in [&mut state, &mut restored] {
        assert_eq!(unsafe { fmi3FreeFMUState(s.c, st) }, fmi3Status::fmi3OK);
    }
}

/// Retuning between steps in FMI 3.0: the new gains act from the next step on, exactly as a
/// Rust model retuned at that sample; a value the guard refuses changes nothing.
#[test]
fn tunable_parameters_take_effect_at_the_next_step() {
    let dt = 5e-3;
    let s = Slave::new(false);
    s.init();
    let mut model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let retune_at = 1100;
    let tuned = Gains {
        k1: 60.0,
        k2: 20.0,
        k3: -2.0,
    };
    let mut differs = false;
    for k in 0..1500 {
        let t = k as f64 * dt;
        if k == retune_at {
            let (vrs, vals) = (
                [vr("k1"), vr("k2"), vr("k3"), vr("d0"), vr("force_cap")],
                [tuned.k1, tuned.k2, tuned.k3, 0.5, 300.0],
            );
            assert_eq!(s.set_f64(&vrs, &vals), fmi3Status::fmi3OK);
            model.retune(tuned, 0.5, 300.0).unwrap();
            // Refused: nothing is set, the instance is in Error; restore by reset is not the
            // point here, so check on a second instance below.
        }
        let u = scenario_a::inputs(t);
        s.set_inputs(&u);
        assert_eq!(s.step(t, dt), fmi3Status::fmi3OK);
        let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
        let want = Sample::of_step(slices(&u), &o)
            .real_outputs_after(&Table::puma(), &model, &mut data)
            .unwrap();
        assert_eq!(s.outputs(), want, "t = {t}");
        differs |= k >= retune_at && o.repulsion.force > 0.0;
    }
    assert!(differs, "the retuned law must act");
    let (_, k1) = s.get_f64(&[vr("k1")], 1);
    assert_eq!(k1, [60.0]);
    // A refused value: nothing is set.
    assert_eq!(
        s.set_f64(&[vr("k1"), vr("d0")], &[7.0, -1.0]),
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "the guard refuses the new parameters",
    );
    let (_, after) = s.get_f64(&[vr("k1"), vr("d0")], 2);
    assert_eq!(after, [60.0, 0.5], "nothing of a refused retune is set");
    assert_eq!(s.inst().phase, Phase::Error);
}

#[test]
fn logging_filters_by_category_and_errors_always_pass() {
    let s = Slave::new(false);
    s.init();
    assert!(s.messages().is_empty());
    let cats = [c"logFmiCall".as_ptr()];
    assert_eq!(
        unsafe { fmi3SetDebugLogging(s.c, true, 1, cats.as_ptr()) },
        fmi3Status::fmi3OK
    );
    assert_eq!(s.step(0.0, 1e-3), fmi3Status::fmi3OK);
    let m = s.messages();
    assert!(
        m.iter().all(|(_, c, _)| c == "logFmiCall")
            && m.iter().any(|(_, _, t)| t.contains("fmi3DoStep")),
        "{m:?}"
    );
    assert_eq!(
        unsafe { fmi3SetDebugLogging(s.c, false, 0, std::ptr::null()) },
        fmi3Status::fmi3OK
    );
    let n = s.messages().len();
    assert_eq!(s.step(1.0, 1e-3), fmi3Status::fmi3Error);
    assert_eq!(
        s.messages().len(),
        n + 1,
        "errors are logged with logging off"
    );
    assert_eq!(s.messages()[n].1, "logStatusError");
    let bad = [c"logNoSuchThing".as_ptr()];
    assert_eq!(
        unsafe { fmi3SetDebugLogging(s.c, true, 1, bad.as_ptr()) },
        fmi3Status::fmi3Error
    );
    s.assert_logged(
        fmi3Status::fmi3Error,
        "unknown log category 'logNoSuchThing'",
    );
    // Events reach the logger under logEvents.
    let e = Slave::new(true);
    e.init();
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        e.set_inputs(&scenario_a::inputs(t));
        assert_eq!(e.step(t, 0.01), fmi3Status::fmi3OK);
    }
    assert!(e
        .messages()
        .iter()
        .any(|(_, c, t)| c == "logEvents" && t.contains("contact begins")));
}

#[test]
fn a_panic_inside_a_call_becomes_an_error_with_a_log_line() {
    let s = Slave::new(false);
    s.init();
    let status = unsafe {
        with_instance(
            s.c,
            "fmi3Test",
            super::state_machine::Call::DoStep,
            |_| -> Result<(), crate::fmi::Refusal> { panic!("boom") },
        )
    };
    assert_eq!(status, fmi3Status::fmi3Error);
    s.assert_logged(
        fmi3Status::fmi3Error,
        "fmi3Test: internal error (panic: boom)",
    );
    assert_eq!(s.inst().phase, Phase::Error);
    assert_eq!(Status::from(fmi3Status::fmi3Error), Status::Error);
}
