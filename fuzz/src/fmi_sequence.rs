//! FMI call sequences: the 34 `fmi2*` functions in fuzzed order on two instance slots, then
//! the same bytes decoded as FMI 3.0 calls (`fmi3*`, arrays and `nValues` included) on two
//! FMI 3.0 slots.

use crate::input::{dist3, finite, Input};
use dual_arm_guard::fmi2::functions::*;
use dual_arm_guard::fmi2::types::*;
use dual_arm_guard::fmi2::variables::{guid, variables, Causality, Kind, Table};
use std::ffi::{c_void, CString};
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the logger's `fmi2Error` messages of one instance.
extern "C" fn count_errors(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    _format: fmi2String,
    _message: fmi2String,
) {
    if status == fmi2Status::fmi2Error && !env.is_null() {
        // SAFETY: `env` is the `AtomicUsize` an `Fmu` owns, alive while its instance is.
        unsafe { &*(env as *const AtomicUsize) }.fetch_add(1, Ordering::Relaxed);
    }
}

fn callbacks(errors: &AtomicUsize, with_logger: bool) -> fmi2CallbackFunctions {
    // SAFETY (of the transmute): stable Rust cannot define a C-variadic function. The FMU
    // calls the logger with exactly one variadic argument (a pointer, for "%s"), and on the
    // x86-64 System V ABI such a call passes its arguments as a fixed six-argument call does
    // (the same device as the crate's own FMI tests).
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
        >(count_errors)
    };
    fmi2CallbackFunctions {
        logger: with_logger.then_some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: errors as *const AtomicUsize as *mut c_void,
    }
}

/// One instance slot of the sequence, with its saved FMU states.
struct Fmu {
    c: fmi2Component,
    errors: Box<AtomicUsize>,
    logger: bool,
    states: Vec<fmi2FMUstate>,
}

impl Fmu {
    fn free(&mut self) {
        for s in &mut self.states {
            // SAFETY: live states of this live instance.
            let st = unsafe { fmi2FreeFMUstate(self.c, s) };
            assert!(st == fmi2Status::fmi2OK || st == fmi2Status::fmi2Error);
        }
        self.states.clear();
        // SAFETY: a live instance (or NULL), not used afterwards.
        unsafe { fmi2FreeInstance(self.c) };
        self.c = ptr::null_mut();
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        self.free();
    }
}

struct Vars {
    real: Vec<u32>,
    integer: Vec<u32>,
    boolean: Vec<u32>,
    real_outputs: Vec<u32>,
}

fn vars() -> &'static Vars {
    static V: std::sync::OnceLock<Vars> = std::sync::OnceLock::new();
    V.get_or_init(make_vars)
}

fn make_vars() -> Vars {
    let all = variables();
    let of = |k: Kind| -> Vec<u32> {
        all.iter()
            .filter(|v| v.signal.kind == k)
            .map(|v| v.vr)
            .collect()
    };
    Vars {
        real: of(Kind::Real),
        integer: of(Kind::Integer),
        boolean: of(Kind::Boolean),
        real_outputs: all
            .iter()
            .filter(|v| v.signal.kind == Kind::Real && v.signal.causality == Causality::Output)
            .map(|v| v.vr)
            .collect(),
    }
}

fn vr_of(name: &str) -> u32 {
    static ALL: std::sync::OnceLock<Vec<dual_arm_guard::fmi2::variables::Variable>> =
        std::sync::OnceLock::new();
    ALL.get_or_init(variables)
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

fn get_reals(c: fmi2Component, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
    let mut out = vec![0.0; vrs.len()];
    // SAFETY: arrays of `vrs.len()` elements.
    let s = unsafe { fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
    (s, out)
}

/// Up to 96 FMI calls in fuzzed order on two instance slots: instantiation (valid and invalid
/// GUID, type, name, callbacks), the state-machine calls, get/set of every type with
/// arbitrary value references, counts, values (NaN, ±∞, huge) and NULL arrays, `fmi2DoStep`
/// with arbitrary times and step sizes, FMU-state get/set/free/serialize/deserialize (of
/// valid, truncated and corrupted bytes), status queries and the unsupported functions.
///
/// Checks: no crash; every status is `fmi2OK`, `fmi2Error` or (status queries only)
/// `fmi2Discard`; every `fmi2Error` of an instance with a logger produces an error message;
/// `fmi2Instantiate` succeeds exactly for a co-simulation request with this GUID and a name;
/// a refused `fmi2SetReal` changes no value; after a successful `fmi2DoStep` every Real output
/// is finite, `distance ≥ 0`, `0 ≤ force ≤ force_cap`, and `|p1 − p2| = distance` when
/// separated.
///
/// Then [`run_fmi3`] on the same bytes.
pub fn run(data: &[u8]) {
    run_fmi2(data);
    run_fmi3(data);
}

fn run_fmi2(data: &[u8]) {
    let mut inp = Input::new(data);
    let v = vars();
    static GUID: std::sync::OnceLock<CString> = std::sync::OnceLock::new();
    let guid_c = GUID.get_or_init(|| CString::new(guid()).expect("no NUL in the GUID"));
    let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
    let mut slots: [Option<Fmu>; 2] = [None, None];
    let (vr_d, vr_f, vr_cap, vr_col) = (
        vr_of("distance"),
        vr_of("force"),
        vr_of("force_cap"),
        vr_of("collision"),
    );
    let (vr_p1, vr_p2) = (vr_of("p1[1]"), vr_of("p2[1]"));

    for _ in 0..96 {
        if inp.is_empty() {
            break;
        }
        let op = inp.u8();
        let k = (op >> 7) as usize;
        let c = slots[k].as_ref().map_or(ptr::null_mut(), |f| f.c);
        let errors_before = slots[k]
            .as_ref()
            .map_or(0, |f| f.errors.load(Ordering::Relaxed));
        let mut status_query = false;
        let pick_vr = |inp: &mut Input, pool: &[u32]| -> u32 {
            match inp.u8() {
                0..=219 => pool[inp.u8() as usize % pool.len()],
                // Just past the table: unknown.
                220..=239 => Table::puma().variable_count() as u32 + inp.u8() as u32 % 4,
                _ => inp.u32(),
            }
        };
        let status = match op & 0x1f {
            0 | 1 => {
                if let Some(mut f) = slots[k].take() {
                    f.free();
                }
                let flags = inp.u8();
                let errors = Box::new(AtomicUsize::new(0));
                let logger = flags & 0x40 == 0;
                let cb = callbacks(&errors, logger);
                let name = if flags & 1 != 0 { c"" } else { c"guard" };
                let fmu_type = if flags & 2 != 0 {
                    FMI2_MODEL_EXCHANGE
                } else {
                    FMI2_CO_SIMULATION
                };
                let g = if flags & 4 != 0 {
                    wrong_guid
                } else {
                    guid_c.as_c_str()
                };
                let pcb: *const fmi2CallbackFunctions =
                    if flags & 8 != 0 { ptr::null() } else { &cb };
                let g_ptr = if flags & 0x10 != 0 {
                    ptr::null()
                } else {
                    g.as_ptr()
                };
                // SAFETY: NUL-terminated strings or NULL, a valid callback structure or NULL.
                let inst = unsafe {
                    fmi2Instantiate(
                        name.as_ptr(),
                        fmu_type,
                        g_ptr,
                        ptr::null(),
                        pcb,
                        FMI2_FALSE,
                        (flags >> 5) as i32 & 1,
                    )
                };
                let valid = flags & 0x1f == 0;
                assert_eq!(
                    !inst.is_null(),
                    valid,
                    "fmi2Instantiate with flags {flags:#x}"
                );
                if logger && !valid && flags & 8 == 0 && flags & 1 == 0 {
                    assert!(
                        errors.load(Ordering::Relaxed) > 0,
                        "a refused instantiation logged nothing"
                    );
                }
                if valid {
                    slots[k] = Some(Fmu {
                        c: inst,
                        errors,
                        logger,
                        states: Vec::new(),
                    });
                }
                fmi2Status::fmi2OK
            }
            2 => {
                if let Some(mut f) = slots[k].take() {
                    f.free();
                }
                fmi2Status::fmi2OK
            }
            3 => unsafe {
                fmi2SetupExperiment(
                    c,
                    inp.u8() as i32 & 1,
                    inp.wild(0.0, 1.0),
                    inp.wild(-1.0, 1.0),
                    inp.u8() as i32 & 1,
                    inp.wild(0.0, 10.0),
                )
            },
            4 => unsafe { fmi2EnterInitializationMode(c) },
            5 => unsafe { fmi2ExitInitializationMode(c) },
            6 => unsafe { fmi2Terminate(c) },
            7 => unsafe { fmi2Reset(c) },
            8 | 9 => {
                let n = inp.u8() as usize % 9;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.real)).collect();
                let vals: Vec<f64> = (0..n).map(|_| inp.wild(-4.0, 4.0)).collect();
                let before = get_reals(c, &v.real);
                let p = if n > 0 && inp.u8() == 0 {
                    ptr::null()
                } else {
                    vals.as_ptr()
                };
                // SAFETY: arrays of n elements (or NULL).
                let s = unsafe { fmi2SetReal(c, vrs.as_ptr(), n, p) };
                if s == fmi2Status::fmi2Error && before.0 == fmi2Status::fmi2OK {
                    let after = get_reals(c, &v.real);
                    if after.0 == fmi2Status::fmi2OK {
                        let same = before
                            .1
                            .iter()
                            .zip(&after.1)
                            .all(|(a, b)| a.to_bits() == b.to_bits());
                        assert!(same, "a refused fmi2SetReal changed values");
                    }
                }
                s
            }
            10 => {
                let n = inp.u8() as usize % 9;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.real)).collect();
                let (s, vals) = get_reals(c, &vrs);
                if s == fmi2Status::fmi2OK {
                    for (vr, x) in vrs.iter().zip(&vals) {
                        assert!(x.is_finite(), "Real vr {vr} = {x}");
                    }
                }
                s
            }
            11 => {
                let n = inp.u8() as usize % 5;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.integer)).collect();
                let vals: Vec<i32> = (0..n).map(|_| inp.u32() as i32 % 4).collect();
                // SAFETY: arrays of n elements.
                unsafe { fmi2SetInteger(c, vrs.as_ptr(), n, vals.as_ptr()) }
            }
            12 => {
                let n = inp.u8() as usize % 5;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.integer)).collect();
                let mut vals = vec![0i32; n];
                // SAFETY: arrays of n elements.
                unsafe { fmi2GetInteger(c, vrs.as_ptr(), n, vals.as_mut_ptr()) }
            }
            13 => {
                let n = inp.u8() as usize % 5;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.boolean)).collect();
                let vals: Vec<i32> = (0..n).map(|_| inp.u8() as i32 - 1).collect();
                // SAFETY: arrays of n elements.
                unsafe { fmi2SetBoolean(c, vrs.as_ptr(), n, vals.as_ptr()) }
            }
            14 => {
                let n = inp.u8() as usize % 5;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.boolean)).collect();
                let mut vals = vec![0i32; n];
                // SAFETY: arrays of n elements.
                unsafe { fmi2GetBoolean(c, vrs.as_ptr(), n, vals.as_mut_ptr()) }
            }
            15 => {
                let n = inp.u8() as usize % 3;
                let vrs: Vec<u32> = (0..n).map(|_| pick_vr(&mut inp, &v.real)).collect();
                if inp.u8() & 1 == 0 {
                    let mut vals: Vec<fmi2String> = vec![ptr::null(); n];
                    // SAFETY: arrays of n elements.
                    unsafe { fmi2GetString(c, vrs.as_ptr(), n, vals.as_mut_ptr()) }
                } else {
                    let vals: Vec<fmi2String> = vec![c"x".as_ptr(); n];
                    // SAFETY: arrays of n NUL-terminated strings.
                    unsafe { fmi2SetString(c, vrs.as_ptr(), n, vals.as_ptr()) }
                }
            }
            16..=21 => {
                let mut t = 0.0;
                // SAFETY: a writable double.
                let have_t = !c.is_null()
                    && unsafe { fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) }
                        == fmi2Status::fmi2OK;
                let t = if have_t && inp.u8() < 240 {
                    t
                } else {
                    inp.wild(-1.0, 1.0)
                };
                let h = inp.wild(1e-5, 1e-2);
                let s = unsafe { fmi2DoStep(c, t, h, FMI2_TRUE) };
                if s == fmi2Status::fmi2OK {
                    let (g, outs) = get_reals(c, &v.real_outputs);
                    assert_eq!(g, fmi2Status::fmi2OK);
                    assert!(
                        finite(&outs),
                        "non-finite output after fmi2DoStep: {outs:?}"
                    );
                    let (_, x) = get_reals(
                        c,
                        &[
                            vr_d,
                            vr_f,
                            vr_cap,
                            vr_p1,
                            vr_p1 + 1,
                            vr_p1 + 2,
                            vr_p2,
                            vr_p2 + 1,
                            vr_p2 + 2,
                        ],
                    );
                    let mut col = 0;
                    // SAFETY: one-element arrays.
                    assert_eq!(
                        unsafe { fmi2GetBoolean(c, &vr_col, 1, &mut col) },
                        fmi2Status::fmi2OK
                    );
                    assert!(x[0] >= 0.0, "distance {}", x[0]);
                    assert!(
                        x[1] >= 0.0 && x[1] <= x[2],
                        "force {} beyond [0, {}]",
                        x[1],
                        x[2]
                    );
                    if col != 0 {
                        assert_eq!(x[0], 0.0);
                        assert_eq!(x[1], x[2], "contact without the strongest repulsion");
                    } else {
                        let gap = dist3(&[x[3], x[4], x[5]], &[x[6], x[7], x[8]]);
                        assert!(
                            (gap - x[0]).abs() <= 1e-9,
                            "|p1 - p2| = {gap}, d = {}",
                            x[0]
                        );
                    }
                }
                s
            }
            22 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let reuse = inp.u8() & 1 == 1 && !f.states.is_empty();
                let mut st: fmi2FMUstate = if reuse { f.states[0] } else { ptr::null_mut() };
                // SAFETY: NULL or a live state of this instance.
                let s = unsafe { fmi2GetFMUstate(f.c, &mut st) };
                if s == fmi2Status::fmi2OK && !reuse {
                    f.states.push(st);
                }
                s
            }
            23 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let st = f
                    .states
                    .get(inp.u8() as usize % 4)
                    .copied()
                    .unwrap_or(ptr::null_mut());
                // SAFETY: NULL or a live state of this instance.
                unsafe { fmi2SetFMUstate(f.c, st) }
            }
            24 => {
                let Some(f) = slots[k].as_mut() else { continue };
                if f.states.is_empty() {
                    let mut null: fmi2FMUstate = ptr::null_mut();
                    // SAFETY: a pointer to NULL.
                    unsafe { fmi2FreeFMUstate(f.c, &mut null) }
                } else {
                    let mut st = f.states.swap_remove(inp.u8() as usize % f.states.len());
                    // SAFETY: a live state of this instance.
                    let s = unsafe { fmi2FreeFMUstate(f.c, &mut st) };
                    if s != fmi2Status::fmi2OK {
                        f.states.push(st);
                    } else {
                        assert!(st.is_null(), "fmi2FreeFMUstate left the pointer set");
                    }
                    s
                }
            }
            25 | 26 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let Some(&st) = f.states.first() else {
                    continue;
                };
                let mut size = 0usize;
                // SAFETY: a live state and a writable size.
                let s = unsafe { fmi2SerializedFMUstateSize(f.c, st, &mut size) };
                if s != fmi2Status::fmi2OK {
                    s
                } else {
                    let mut buf = vec![0u8; size];
                    // SAFETY: `size` writable bytes.
                    let s =
                        unsafe { fmi2SerializeFMUstate(f.c, st, buf.as_mut_ptr().cast(), size) };
                    if s != fmi2Status::fmi2OK {
                        s
                    } else {
                        // Corrupt a few bytes, truncate, or keep the encoding intact.
                        let m = inp.u8();
                        for _ in 0..(m & 3) {
                            let i = inp.u16() as usize % size.max(1);
                            if let Some(b) = buf.get_mut(i) {
                                *b ^= inp.u8() | 1;
                            }
                        }
                        let len = if m & 4 != 0 {
                            inp.u16() as usize % (size + 1)
                        } else {
                            size
                        };
                        let mut into: fmi2FMUstate = ptr::null_mut();
                        // SAFETY: `len` readable bytes; a pointer to NULL.
                        let s = unsafe {
                            fmi2DeSerializeFMUstate(f.c, buf.as_ptr().cast(), len, &mut into)
                        };
                        if s == fmi2Status::fmi2OK {
                            f.states.push(into);
                        }
                        s
                    }
                }
            }
            27 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let len = inp.u8() as usize * 8;
                let buf: Vec<u8> = (0..len).map(|_| inp.u8()).collect();
                let mut into: fmi2FMUstate = ptr::null_mut();
                // SAFETY: `len` readable bytes; a pointer to NULL.
                let s =
                    unsafe { fmi2DeSerializeFMUstate(f.c, buf.as_ptr().cast(), len, &mut into) };
                if s == fmi2Status::fmi2OK {
                    f.states.push(into);
                }
                s
            }
            28 => {
                status_query = true;
                let kind = inp.u8() as i32 % 5;
                let mut st = fmi2Status::fmi2OK;
                let (mut r, mut i, mut b) = (0.0, 0, 0);
                let mut sv: fmi2String = ptr::null();
                // SAFETY: writable outputs.
                unsafe {
                    match inp.u8() % 5 {
                        0 => fmi2GetStatus(c, kind, &mut st),
                        1 => fmi2GetRealStatus(c, kind, &mut r),
                        2 => fmi2GetIntegerStatus(c, kind, &mut i),
                        3 => fmi2GetBooleanStatus(c, kind, &mut b),
                        _ => fmi2GetStringStatus(c, kind, &mut sv),
                    }
                }
            }
            29 => {
                let names = [
                    c"logEvents".as_ptr(),
                    c"logFmiCall".as_ptr(),
                    c"bogus".as_ptr(),
                ];
                let n = inp.u8() as usize % 3;
                let cats: Vec<fmi2String> = (0..n).map(|_| names[inp.u8() as usize % 3]).collect();
                // SAFETY: n NUL-terminated strings.
                unsafe { fmi2SetDebugLogging(c, inp.u8() as i32 & 1, n, cats.as_ptr()) }
            }
            30 => {
                let vr = 0u32;
                let order = 1;
                let (x, mut y) = (0.0, 0.0);
                match inp.u8() % 4 {
                    0 => unsafe { fmi2CancelStep(c) },
                    1 => unsafe { fmi2SetRealInputDerivatives(c, &vr, 1, &order, &x) },
                    2 => unsafe { fmi2GetRealOutputDerivatives(c, &vr, 1, &order, &mut y) },
                    _ => unsafe { fmi2GetDirectionalDerivative(c, &vr, 1, &vr, 1, &x, &mut y) },
                }
            }
            _ => {
                // Two instances advancing independently must not interfere: both step once.
                let mut last = fmi2Status::fmi2OK;
                for f in slots.iter().flatten() {
                    let mut t = 0.0;
                    // SAFETY: a writable double.
                    if unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) }
                        == fmi2Status::fmi2OK
                    {
                        last = unsafe { fmi2DoStep(f.c, t, 1e-3, FMI2_TRUE) };
                        if last == fmi2Status::fmi2OK {
                            let (_, outs) = get_reals(f.c, &v.real_outputs);
                            assert!(finite(&outs), "non-finite output after fmi2DoStep");
                        }
                    }
                }
                last
            }
        };
        match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Error => {}
            fmi2Status::fmi2Discard => assert!(status_query, "fmi2Discard from op {op:#x}"),
            other => panic!("undocumented status {other:?} from op {op:#x}"),
        }
        if status == fmi2Status::fmi2Error {
            if let Some(f) = slots[k].as_ref().filter(|f| f.c == c && f.logger) {
                assert!(
                    f.errors.load(Ordering::Relaxed) > errors_before,
                    "fmi2Error from op {op:#x} without a log message"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// FMI 3.0
// ---------------------------------------------------------------------------------------------

mod fmi3 {
    pub use dual_arm_guard::fmi3::functions::*;
    pub use dual_arm_guard::fmi3::types::*;
}

/// Counts the `fmi3Error` messages of one FMI 3.0 instance.
unsafe extern "C" fn count_errors3(
    env: fmi3::fmi3InstanceEnvironment,
    status: fmi3::fmi3Status,
    _category: fmi3::fmi3String,
    _message: fmi3::fmi3String,
) {
    if status == fmi3::fmi3Status::fmi3Error && !env.is_null() {
        // SAFETY: `env` is the `AtomicUsize` a `Slot3` owns, alive while its instance is.
        unsafe { &*(env as *const AtomicUsize) }.fetch_add(1, Ordering::Relaxed);
    }
}

/// One FMI 3.0 instance slot, with its saved FMU states.
struct Slot3 {
    c: fmi3::fmi3Instance,
    errors: Box<AtomicUsize>,
    logger: bool,
    states: Vec<fmi3::fmi3FMUState>,
}

impl Drop for Slot3 {
    fn drop(&mut self) {
        for s in &mut self.states {
            // SAFETY: live states of this live instance.
            let st = unsafe { fmi3::fmi3FreeFMUState(self.c, s) };
            assert!(st == fmi3::fmi3Status::fmi3OK || st == fmi3::fmi3Status::fmi3Error);
        }
        // SAFETY: a live instance, not used afterwards.
        unsafe { fmi3::fmi3FreeInstance(self.c) };
    }
}

/// The PUMA FMU's FMI 3.0 variables: value reference and size of each, by type.
struct Vars3 {
    real: Vec<(u32, usize)>,
    integer: Vec<(u32, usize)>,
    boolean: Vec<(u32, usize)>,
    real_outputs: Vec<(u32, usize)>,
    inputs: Vec<(u32, usize)>,
}

fn vars3() -> &'static Vars3 {
    static V: std::sync::OnceLock<Vars3> = std::sync::OnceLock::new();
    V.get_or_init(|| {
        let table = dual_arm_guard::fmi::variables::Table::puma();
        let arrays = table.fmi().arrays();
        let of = |f: &dyn Fn(&dual_arm_guard::fmi::description::Array) -> bool| {
            arrays
                .iter()
                .filter(|a| f(a))
                .map(|a| (a.vr, a.len as usize))
                .collect()
        };
        Vars3 {
            real: of(&|a| a.kind == Kind::Real),
            integer: of(&|a| a.kind == Kind::Integer),
            boolean: of(&|a| a.kind == Kind::Boolean),
            real_outputs: of(&|a| a.kind == Kind::Real && a.causality == Causality::Output),
            inputs: of(&|a| a.causality == Causality::Input),
        }
    })
}

fn get_f64(c: fmi3::fmi3Instance, vars: &[(u32, usize)]) -> (fmi3::fmi3Status, Vec<f64>) {
    let vrs: Vec<u32> = vars.iter().map(|v| v.0).collect();
    let n = vars.iter().map(|v| v.1).sum();
    let mut out = vec![0.0; n];
    // SAFETY: `vrs.len()` value references and `n` values.
    let s = unsafe { fmi3::fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
    (s, out)
}

/// Up to 96 FMI 3.0 calls in fuzzed order on two instance slots: instantiation (valid and
/// invalid token, name, Event Mode, intermediate variables, logger), the state-machine calls,
/// get/set of every type with arbitrary value references (array heads, array elements,
/// unknown ones), `nValues` right and wrong, values (NaN, ±∞, huge) and NULL arrays,
/// `fmi3DoStep` with arbitrary times, step sizes and NULL output arguments, FMU-state
/// get/set/free/serialize/deserialize (of valid, truncated and corrupted bytes), and the
/// unsupported functions.
///
/// Checks: no crash; every status is `fmi3OK` or `fmi3Error`; every `fmi3Error` of an
/// instance with a logger produces an error message; instantiation succeeds exactly for a valid
/// request with this FMU's instantiation token; a refused `fmi3SetFloat64` changes no input;
/// the unsupported functions always refuse; after a successful `fmi3DoStep` its flags are
/// false, `lastSuccessfulTime = t + h`, every Real output is finite, `distance ≥ 0` and
/// `0 ≤ force ≤ force_cap`.
pub fn run_fmi3(data: &[u8]) {
    use fmi3::fmi3Status::{fmi3Error as ERROR, fmi3OK as OK};
    let mut inp = Input::new(data);
    let v = vars3();
    let table = dual_arm_guard::fmi::variables::Table::puma();
    static TOKEN: std::sync::OnceLock<(CString, CString)> = std::sync::OnceLock::new();
    let (token, fmi2_guid) = TOKEN.get_or_init(|| {
        (
            CString::new(table.token()).expect("no NUL"),
            CString::new(table.guid()).expect("no NUL"),
        )
    });
    let vr = |name: &str| table.vr(name).expect("a PUMA variable");
    let (vr_d, vr_f, vr_cap) = (vr("distance"), vr("force"), vr("force_cap"));
    let time = fmi3::time_vr(table.fmi());
    let mut slots: [Option<Slot3>; 2] = [None, None];
    let mut times = [0.0f64; 2];
    for _ in 0..96 {
        if inp.is_empty() {
            break;
        }
        let op = inp.u8();
        let k = (op >> 7) as usize;
        let c = slots[k].as_ref().map_or(ptr::null_mut(), |f| f.c);
        let errors_before = slots[k]
            .as_ref()
            .map_or(0, |f| f.errors.load(Ordering::Relaxed));
        // Array heads, their elements (no FMI 3.0 variable), time and unknown references;
        // `n` values each, or a wrong count.
        let pick = |inp: &mut Input, pool: &[(u32, usize)]| -> (u32, usize) {
            match inp.u8() {
                0..=199 => pool[inp.u8() as usize % pool.len()],
                200..=219 => (inp.u8() as u32 % time, 1),
                220..=229 => (time, 1),
                _ => (inp.u32(), 1),
            }
        };
        let picks = |inp: &mut Input, pool: &[(u32, usize)], most: u8| {
            let n = inp.u8() % most;
            let chosen: Vec<(u32, usize)> = (0..n).map(|_| pick(inp, pool)).collect();
            let total: usize = chosen.iter().map(|p| p.1).sum();
            let n_values = match inp.u8() {
                0..=239 => total,
                x => (total + x as usize - 240).saturating_sub(8),
            };
            (chosen.iter().map(|p| p.0).collect::<Vec<u32>>(), n_values)
        };
        let status = match op & 0x1f {
            0 | 1 => {
                slots[k] = None;
                let flags = inp.u8();
                let errors = Box::new(AtomicUsize::new(0));
                let logger = flags & 0x40 == 0;
                let name = if flags & 1 != 0 { c"" } else { c"guard3" };
                let t = match flags & 6 {
                    0 => token.as_ptr(),
                    2 => fmi2_guid.as_ptr(),
                    4 => c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
                    _ => ptr::null(),
                };
                let required = [0u32];
                let n_required = usize::from(flags & 0x10 != 0);
                let env = &*errors as *const AtomicUsize as *mut c_void;
                // SAFETY: NUL-terminated strings or NULL, a callback of the standard's type.
                let inst = unsafe {
                    fmi3::fmi3InstantiateCoSimulation(
                        name.as_ptr(),
                        t,
                        ptr::null(),
                        false,
                        flags & 0x20 != 0,
                        flags & 8 != 0,
                        flags & 0x80 != 0,
                        required.as_ptr(),
                        n_required,
                        env,
                        logger.then_some(count_errors3 as _),
                        None,
                    )
                };
                let valid = flags & 0x1f == 0;
                assert_eq!(
                    !inst.is_null(),
                    valid,
                    "instantiation with flags {flags:#x}"
                );
                if logger && !valid {
                    assert!(
                        errors.load(Ordering::Relaxed) > 0,
                        "a refusal logged nothing"
                    );
                }
                if valid {
                    slots[k] = Some(Slot3 {
                        c: inst,
                        errors,
                        logger,
                        states: Vec::new(),
                    });
                    times[k] = 0.0;
                }
                OK
            }
            2 => {
                slots[k] = None;
                OK
            }
            3 => {
                let start = if inp.u8() < 200 {
                    0.0
                } else {
                    inp.wild(-1.0, 1.0)
                };
                // SAFETY: `c` is NULL or a live instance.
                let s =
                    unsafe { fmi3::fmi3EnterInitializationMode(c, false, 0.0, start, false, 0.0) };
                if s == OK {
                    times[k] = start;
                }
                s
            }
            4 => unsafe { fmi3::fmi3ExitInitializationMode(c) },
            5 => unsafe { fmi3::fmi3Terminate(c) },
            6 => {
                times[k] = 0.0;
                unsafe { fmi3::fmi3Reset(c) }
            }
            7 => {
                // SAFETY: `c` is NULL or a live instance; the other arguments are not read.
                let s = unsafe {
                    match inp.u8() % 6 {
                        0 => fmi3::fmi3EnterStepMode(c),
                        1 => fmi3::fmi3EnterEventMode(c),
                        2 => fmi3::fmi3EnterConfigurationMode(c),
                        3 => fmi3::fmi3GetClock(c, ptr::null(), 0, ptr::null_mut()),
                        4 => fmi3::fmi3SetTime(c, 1.0),
                        _ => fmi3::fmi3GetDirectionalDerivative(
                            c,
                            ptr::null(),
                            0,
                            ptr::null(),
                            0,
                            ptr::null(),
                            0,
                            ptr::null_mut(),
                            0,
                        ),
                    }
                };
                assert_eq!(s, ERROR, "an unsupported function did not refuse");
                s
            }
            8 | 9 => {
                let (vrs, n) = picks(&mut inp, &v.real, 5);
                let vals: Vec<f64> = (0..n).map(|_| inp.wild(-4.0, 4.0)).collect();
                let before = get_f64(c, &v.inputs);
                let p = if n > 0 && inp.u8() == 0 {
                    ptr::null()
                } else {
                    vals.as_ptr()
                };
                // SAFETY: `vrs.len()` value references and `n` values (or NULL).
                let s = unsafe { fmi3::fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), p, n) };
                if s == ERROR && before.0 == OK {
                    let after = get_f64(c, &v.inputs);
                    if after.0 == OK {
                        let same = before
                            .1
                            .iter()
                            .zip(&after.1)
                            .all(|(a, b)| a.to_bits() == b.to_bits());
                        assert!(same, "a refused fmi3SetFloat64 changed inputs");
                    }
                }
                s
            }
            10 => {
                let (vrs, n) = picks(&mut inp, &v.real, 5);
                let mut out = vec![0.0; n];
                // SAFETY: `vrs.len()` value references and `n` values.
                let s = unsafe {
                    fmi3::fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n)
                };
                if s == OK {
                    assert!(finite(&out), "non-finite Float64 {out:?}");
                }
                s
            }
            11 => {
                let (vrs, n) = picks(&mut inp, &v.integer, 4);
                let mut vals: Vec<i32> = (0..n).map(|_| inp.u32() as i32 % 4).collect();
                // SAFETY: `vrs.len()` value references and `n` values.
                unsafe {
                    if inp.u8() & 1 == 0 {
                        fmi3::fmi3SetInt32(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n)
                    } else {
                        fmi3::fmi3GetInt32(c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr(), n)
                    }
                }
            }
            12 => {
                let (vrs, n) = picks(&mut inp, &v.boolean, 4);
                let mut vals: Vec<bool> = (0..n).map(|_| inp.u8() & 1 == 1).collect();
                // SAFETY: `vrs.len()` value references and `n` values.
                unsafe {
                    if inp.u8() & 1 == 0 {
                        fmi3::fmi3SetBoolean(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n)
                    } else {
                        fmi3::fmi3GetBoolean(c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr(), n)
                    }
                }
            }
            13..=18 => {
                let t = if inp.u8() < 240 {
                    times[k]
                } else {
                    inp.wild(-1.0, 1.0)
                };
                let h = inp.wild(1e-5, 1e-2);
                let nulls = inp.u8();
                let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
                let out = |b: &mut bool, bit: u8| -> *mut bool {
                    if nulls >= 250 && nulls & bit != 0 {
                        ptr::null_mut()
                    } else {
                        b
                    }
                };
                let (pe, pt, pr) = (out(&mut e, 1), out(&mut term, 2), out(&mut early, 4));
                // SAFETY: writable outputs or NULL.
                let s = unsafe { fmi3::fmi3DoStep(c, t, h, true, pe, pt, pr, &mut last) };
                if s == OK {
                    assert!(!e && !term && !early, "fmi3DoStep flags set");
                    assert_eq!(last, t + h, "lastSuccessfulTime");
                    times[k] = last;
                    let (g, outs) = get_f64(c, &v.real_outputs);
                    assert_eq!(g, OK);
                    assert!(
                        finite(&outs),
                        "non-finite output after fmi3DoStep: {outs:?}"
                    );
                    let (_, x) = get_f64(c, &[(vr_d, 1), (vr_f, 1), (vr_cap, 1)]);
                    assert!(x[0] >= 0.0, "distance {}", x[0]);
                    assert!(
                        x[1] >= 0.0 && x[1] <= x[2],
                        "force {} beyond [0, {}]",
                        x[1],
                        x[2]
                    );
                }
                s
            }
            19 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let mut st: fmi3::fmi3FMUState = ptr::null_mut();
                // SAFETY: a pointer to NULL.
                let s = unsafe { fmi3::fmi3GetFMUState(f.c, &mut st) };
                if s == OK {
                    f.states.push(st);
                }
                s
            }
            20 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let st = f
                    .states
                    .get(inp.u8() as usize % 4)
                    .copied()
                    .unwrap_or(ptr::null_mut());
                // SAFETY: NULL or a live state of this instance.
                let s = unsafe { fmi3::fmi3SetFMUState(f.c, st) };
                if s == OK {
                    let (_, t) = get_f64(f.c, &[(time, 1)]);
                    times[k] = t.first().copied().unwrap_or(0.0);
                }
                s
            }
            21 => {
                let Some(f) = slots[k].as_mut() else { continue };
                if f.states.is_empty() {
                    continue;
                }
                let mut st = f.states.swap_remove(inp.u8() as usize % f.states.len());
                // SAFETY: a live state of this instance.
                let s = unsafe { fmi3::fmi3FreeFMUState(f.c, &mut st) };
                if s == OK {
                    assert!(st.is_null(), "fmi3FreeFMUState left the pointer set");
                } else {
                    f.states.push(st);
                }
                s
            }
            22 | 23 => {
                let Some(f) = slots[k].as_mut() else { continue };
                let Some(&st) = f.states.first() else {
                    continue;
                };
                let mut size = 0usize;
                // SAFETY: a live state and a writable size.
                let s = unsafe { fmi3::fmi3SerializedFMUStateSize(f.c, st, &mut size) };
                if s != OK {
                    s
                } else {
                    let mut buf = vec![0u8; size];
                    // SAFETY: `size` writable bytes.
                    let s = unsafe { fmi3::fmi3SerializeFMUState(f.c, st, buf.as_mut_ptr(), size) };
                    if s != OK {
                        s
                    } else {
                        let m = inp.u8();
                        for _ in 0..(m & 3) {
                            let i = inp.u16() as usize % size.max(1);
                            if let Some(b) = buf.get_mut(i) {
                                *b ^= inp.u8() | 1;
                            }
                        }
                        let len = if m & 4 != 0 {
                            inp.u16() as usize % (size + 1)
                        } else {
                            size
                        };
                        let mut into: fmi3::fmi3FMUState = ptr::null_mut();
                        // SAFETY: `len` readable bytes; a pointer to NULL.
                        let s = unsafe {
                            fmi3::fmi3DeserializeFMUState(f.c, buf.as_ptr(), len, &mut into)
                        };
                        if s == OK {
                            f.states.push(into);
                        }
                        s
                    }
                }
            }
            24 => {
                let names = [
                    c"logEvents".as_ptr(),
                    c"logFmiCall".as_ptr(),
                    c"bogus".as_ptr(),
                ];
                let n = inp.u8() as usize % 3;
                let cats: Vec<fmi3::fmi3String> =
                    (0..n).map(|_| names[inp.u8() as usize % 3]).collect();
                // SAFETY: n NUL-terminated strings.
                unsafe { fmi3::fmi3SetDebugLogging(c, inp.u8() & 1 == 1, n, cats.as_ptr()) }
            }
            _ => {
                // Both instances step once from their own time: they must not interfere. Each
                // is checked here (the common check below is the op's slot's).
                for (i, f) in slots.iter().enumerate() {
                    let Some(f) = f else { continue };
                    let before = f.errors.load(Ordering::Relaxed);
                    let (mut e, mut term, mut early, mut l) = (false, false, false, 0.0);
                    // SAFETY: a live instance, writable outputs.
                    let s = unsafe {
                        fmi3::fmi3DoStep(
                            f.c, times[i], 1e-3, true, &mut e, &mut term, &mut early, &mut l,
                        )
                    };
                    assert!(s == OK || s == ERROR, "undocumented status {s:?}");
                    if s == OK {
                        times[i] = l;
                        let (_, outs) = get_f64(f.c, &v.real_outputs);
                        assert!(finite(&outs), "non-finite output after fmi3DoStep");
                    } else if f.logger {
                        assert!(
                            f.errors.load(Ordering::Relaxed) > before,
                            "fmi3Error from fmi3DoStep without a log message"
                        );
                    }
                }
                OK
            }
        };
        assert!(
            status == OK || status == ERROR,
            "undocumented status {status:?} from FMI 3.0 op {op:#x}"
        );
        if status == ERROR {
            if let Some(f) = slots[k].as_ref().filter(|f| f.c == c && f.logger) {
                assert!(
                    f.errors.load(Ordering::Relaxed) > errors_before,
                    "fmi3Error from FMI 3.0 op {op:#x} without a log message"
                );
            }
        }
    }
}
