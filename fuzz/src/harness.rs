//! Fuzz harnesses: each decodes arbitrary bytes into calls on a public boundary of the guard and
//! panics (which libFuzzer reports as a crash) when a documented invariant fails.
//!
//! Shared with `tests/fuzz_regressions.rs` through `#[path]`, so it uses only `std` and
//! `dual_arm_guard`.

use dual_arm_guard::ffi::{
    dag_config_default, dag_guard_distance, dag_guard_free, dag_guard_new, dag_guard_reset,
    dag_guard_step, dag_polytope_distance, DagConfig, DagGuard, DagOutput, DagProximity,
    DagSeparation, DagStatus, DAG_GJK_DEGENERATE, DAG_MODE_ALL_PAIRS,
};
use dual_arm_guard::fmi2::functions::*;
use dual_arm_guard::fmi2::types::*;
use dual_arm_guard::fmi2::variables::{guid, variables, Causality, Kind, VARIABLE_COUNT};
use dual_arm_guard::geometry::gjk::{self, GjkStatus};
use dual_arm_guard::Vec3;
use std::ffi::{c_void, CString};
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The cap every GJK query of the crate runs with (`GjkConfig::default().max_iterations`).
const MAX_GJK_ITERATIONS: u32 = 128;

/// Values that break naive arithmetic: signed zeros, NaN, infinities, subnormals, extremes.
const SPECIALS: [f64; 18] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    -1e-310,
    f64::MAX,
    f64::MIN,
    1e300,
    -1e300,
    1e154,
    1e-154,
    1.0,
    -1.0,
    f64::EPSILON,
    1e-12,
];

/// A reader over the fuzzer's bytes that never fails: past the end it yields zeros, so every
/// input decodes to some call sequence.
pub struct Input<'a> {
    data: &'a [u8],
}

impl<'a> Input<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((b, rest)) => {
                self.data = rest;
                *b
            }
            None => 0,
        }
    }

    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    pub fn f64_bits(&mut self) -> f64 {
        let mut b = [0u8; 8];
        b.iter_mut().for_each(|x| *x = self.u8());
        f64::from_le_bytes(b)
    }

    /// Uniform-ish in `[lo, hi]`, quantised to 2¹⁶ steps.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.u16() as f64 / u16::MAX as f64)
    }

    /// Mostly in `[lo, hi]`; sometimes a special value or arbitrary bits.
    pub fn wild(&mut self, lo: f64, hi: f64) -> f64 {
        match self.u8() {
            0..=199 => self.range(lo, hi),
            s @ 200..=239 => SPECIALS[s as usize % SPECIALS.len()],
            _ => self.f64_bits(),
        }
    }
}

fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

fn dist3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

// ---------------------------------------------------------------------------------------------
// dag_polytope_distance
// ---------------------------------------------------------------------------------------------

/// Two vertex arrays of up to 16 vertices each at a fuzzed scale (1e-9 m to f64::MAX), with
/// fuzzed lengths (0, not a multiple of 3) and NULL pointers, through the C entry point.
///
/// Checks: the status is the documented one for the input (NULL, then lengths, then
/// non-finite); on failure `*out` is untouched; on success every field is finite, `d ≥ 0`,
/// `|p1 − p2| = d` when separated, `d = 0` in collision, the witnesses lie in the hulls'
/// bounding boxes, a converged `d` is at most the smallest vertex-to-vertex distance, the
/// iteration count is within the cap, and the C result equals the Rust one bit for bit.
pub fn polytope_distance(data: &[u8]) {
    let mut inp = Input::new(data);
    let flags = inp.u8();
    let scale = [1.0, 1e-9, 1e-3, 1e3, 1e9, 1e150, 1e300, f64::MAX][(flags >> 5) as usize];
    let na = inp.u8() as usize % 17;
    let nb = inp.u8() as usize % 17;
    let mut coords = |n: usize| -> Vec<f64> {
        // A shared offset makes far-away but close-together hulls (large absolute, small
        // relative coordinates), where cancellation is worst.
        let offset = inp.wild(-1.0, 1.0) * scale;
        (0..3 * n).map(|_| offset + inp.wild(-1.0, 1.0)).collect()
    };
    let a = coords(na);
    let b = coords(nb);
    let trim = |n: usize, on: bool, by: u8| {
        if on {
            n.saturating_sub(1 + by as usize % 2)
        } else {
            n
        }
    };
    let by = inp.u8();
    let a_len = trim(a.len(), flags & 1 != 0, by);
    let b_len = trim(b.len(), flags & 2 != 0, by >> 1);
    let nulls = (flags >> 2) & 7;
    let pa = if nulls == 7 { ptr::null() } else { a.as_ptr() };
    let pb = if nulls == 6 { ptr::null() } else { b.as_ptr() };
    let sentinel = DagProximity {
        distance: -42.0,
        iterations: 4242,
        ..DagProximity::default()
    };
    let mut out = sentinel;
    let pout: *mut DagProximity = if nulls == 5 {
        ptr::null_mut()
    } else {
        &mut out
    };
    // SAFETY: every non-NULL array holds at least the length passed with it.
    let status = unsafe { dag_polytope_distance(pa, a_len, pb, b_len, pout) };

    use DagStatus::*;
    let bad_len = |n: usize| n == 0 || n % 3 != 0;
    let expected = if pa.is_null() || pb.is_null() || pout.is_null() {
        DAG_NULL_POINTER
    } else if bad_len(a_len) || bad_len(b_len) {
        DAG_WRONG_LENGTH
    } else if !finite(&a[..a_len]) || !finite(&b[..b_len]) {
        DAG_NON_FINITE
    } else if a[..a_len]
        .iter()
        .chain(&b[..b_len])
        .any(|x| x.abs() > 1e100)
    {
        DAG_INVALID_ARGUMENT
    } else {
        DAG_OK
    };
    assert_eq!(status, expected, "status for a_len {a_len}, b_len {b_len}");
    if status != DAG_OK {
        assert_eq!(out, sentinel, "a failed call wrote *out");
        return;
    }
    let va: Vec<Vec3> = a.chunks(3).map(Vec3::from_column_slice).collect();
    let vb: Vec<Vec3> = b.chunks(3).map(Vec3::from_column_slice).collect();
    check_proximity(&out, &va, &vb);
    let r = gjk::polytope_distance(&va, &vb);
    assert_eq!(
        (out.distance.to_bits(), out.p1, out.p2, out.collision),
        (
            r.distance.to_bits(),
            r.p1.into(),
            r.p2.into(),
            r.intersecting
        ),
        "the C ABI and the Rust API disagree"
    );
    assert_eq!(out.iterations, r.iterations);
    assert_eq!(
        out.status == DAG_GJK_DEGENERATE,
        r.status == GjkStatus::Degenerate
    );
}

/// The invariants of a successful polytope query.
pub fn check_proximity(out: &DagProximity, a: &[Vec3], b: &[Vec3]) {
    let d = out.distance;
    assert!(
        d.is_finite() && finite(&out.p1) && finite(&out.p2),
        "non-finite result with DAG_OK: {out:?}"
    );
    assert!(d >= 0.0, "negative distance {d}");
    assert!(
        out.status <= DAG_GJK_DEGENERATE,
        "unknown status {}",
        out.status
    );
    assert!(
        out.iterations <= MAX_GJK_ITERATIONS,
        "{} iterations",
        out.iterations
    );
    let mag = a
        .iter()
        .chain(b)
        .flat_map(|v| v.iter())
        .fold(1.0f64, |m, c| m.max(c.abs()));
    let tol = 1e-8 * mag;
    let gap = dist3(&out.p1, &out.p2);
    if out.collision {
        assert_eq!(d, 0.0, "collision with d = {d}");
    } else {
        assert!((gap - d).abs() <= tol, "|p1 - p2| = {gap} but d = {d}");
    }
    for (p, hull) in [(&out.p1, a), (&out.p2, b)] {
        for k in 0..3 {
            let lo = hull.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
            let hi = hull.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max);
            assert!(
                p[k] >= lo - tol && p[k] <= hi + tol,
                "witness {p:?} outside its hull's bounding box"
            );
        }
    }
    if out.status == 0 && !out.collision {
        let closest_vertices = a
            .iter()
            .flat_map(|x| b.iter().map(move |y| (x - y).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= closest_vertices + tol,
            "converged d = {d} exceeds a vertex pair's distance {closest_vertices}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// dag_guard_step
// ---------------------------------------------------------------------------------------------

/// Owns a handle so a failed assertion still frees it (keeps LeakSanitizer quiet).
struct Handle(*mut DagGuard);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: a live handle from `dag_guard_new` (or NULL), used by this thread only.
        unsafe { dag_guard_free(self.0) };
    }
}

fn new_guard(cfg: &DagConfig) -> (DagStatus, Handle) {
    let mut h: *mut DagGuard = ptr::NonNull::dangling().as_ptr();
    // SAFETY: valid pointers to a config and a handle slot.
    let s = unsafe { dag_guard_new(cfg, &mut h) };
    (s, Handle(h))
}

/// The statuses a step may return for finite inputs and `dt > 0`: success, or the
/// documented refusal of inputs so large that the result would overflow.
fn step_accepts(status: DagStatus) -> bool {
    matches!(status, DagStatus::DAG_OK | DagStatus::DAG_INVALID_ARGUMENT)
}

/// A guard (default or fuzzed configuration) driven by up to 64 calls of `dag_guard_step`,
/// `dag_guard_distance` and `dag_guard_reset` with arbitrary doubles (NaN, ±∞, huge,
/// subnormal) and time steps, and NULL pointers.
///
/// Checks: `dag_guard_new` accepts exactly the valid configurations and nulls `*out`
/// otherwise; every status is the documented one; a failed call leaves `*out` and the guard's
/// state untouched (a twin handle that only sees the successful calls stays bitwise equal);
/// a successful step's outputs are all finite, with `d ≥ 0`, `|p1 − p2| = d` when separated,
/// `d = 0` and `F = force_cap` in collision, `0 ≤ F ≤ force_cap`, a unit normal, a known link,
/// GJK iterations within the cap and limit flags consistent with their masks.
pub fn guard_step(data: &[u8]) {
    let mut inp = Input::new(data);
    let mut cfg = DagConfig {
        k1: 0.0,
        k2: 0.0,
        k3: 0.0,
        d0: 0.0,
        force_cap: 0.0,
        ddf_time_constant: 0.0,
        base1_position: [0.0; 3],
        base1_yaw: 0.0,
        base2_position: [0.0; 3],
        base2_yaw: 0.0,
        mode: 0,
        mass_ratio_limit: 0.0,
    };
    // SAFETY: a valid pointer.
    assert_eq!(unsafe { dag_config_default(&mut cfg) }, DagStatus::DAG_OK);
    let sel = inp.u8();
    if sel & 1 != 0 {
        cfg.k1 = inp.wild(-100.0, 100.0);
        cfg.k2 = inp.wild(-1000.0, 1000.0);
        cfg.k3 = inp.wild(-100.0, 100.0);
        cfg.d0 = inp.wild(-0.1, 2.0);
        cfg.force_cap = inp.wild(-10.0, 2000.0);
        cfg.ddf_time_constant = inp.wild(-0.1, 1.0);
        cfg.base2_position = [
            inp.wild(-1.0, 1.0),
            inp.wild(-1.0, 1.0),
            inp.wild(-0.5, 0.5),
        ];
        if sel & 0x40 != 0 {
            // Far-apart but accepted cells: the bound is ±1000 m.
            cfg.base2_position[0] *= 1e3;
        }
        cfg.base2_yaw = inp.wild(-4.0, 4.0);
        if sel & 0x80 != 0 {
            cfg.mass_ratio_limit = inp.wild(-0.5, 3.0);
        }
    }
    if sel & 2 != 0 {
        cfg.mode = [0, 1, 2, u32::MAX][(sel >> 2) as usize % 4];
    }
    let valid = finite(&[cfg.k1, cfg.k2, cfg.k3])
        && cfg.d0.is_finite()
        && cfg.d0 > 0.0
        && cfg.force_cap.is_finite()
        && cfg.force_cap > 0.0
        && cfg.ddf_time_constant.is_finite()
        && cfg.ddf_time_constant >= 0.0
        && finite(&cfg.base1_position)
        && finite(&cfg.base2_position)
        && cfg.base2_position.iter().all(|c| c.abs() <= 1e3)
        && cfg.base1_yaw.is_finite()
        && cfg.base2_yaw.is_finite()
        && cfg.mass_ratio_limit.is_finite()
        && cfg.mass_ratio_limit >= 0.0
        && cfg.mode <= DAG_MODE_ALL_PAIRS;
    let (status, g) = new_guard(&cfg);
    if !valid {
        assert!(
            matches!(
                status,
                DagStatus::DAG_INVALID_ARGUMENT | DagStatus::DAG_NON_FINITE
            ),
            "dag_guard_new accepted {cfg:?}: {status:?}"
        );
        assert!(g.0.is_null(), "a failed dag_guard_new left *out set");
        return;
    }
    assert_eq!(status, DagStatus::DAG_OK, "dag_guard_new refused {cfg:?}");
    let (_, twin) = new_guard(&cfg);
    // Whether an accepted wild step may have left huge (finite) filter memory, which can make
    // even a tame step overflow until the filter decays or a reset.
    let mut wild_memory = false;

    for _ in 0..64 {
        if inp.is_empty() {
            break;
        }
        let op = inp.u8();
        let wild = op & 0x80 != 0;
        let joints = |inp: &mut Input, lo: f64, hi: f64| -> [f64; 6] {
            std::array::from_fn(|_| {
                if wild {
                    inp.wild(lo, hi)
                } else {
                    inp.range(lo, hi)
                }
            })
        };
        match op & 0x0f {
            0 => {
                // SAFETY: live handles.
                unsafe {
                    assert_eq!(dag_guard_reset(g.0), DagStatus::DAG_OK);
                    assert_eq!(dag_guard_reset(twin.0), DagStatus::DAG_OK);
                }
                wild_memory = false;
            }
            1 => {
                let (q1, q2) = (joints(&mut inp, -4.0, 4.0), joints(&mut inp, -4.0, 4.0));
                let mode = [0, 1, 2, 0xdead][inp.u8() as usize % 4];
                let sentinel = DagSeparation {
                    distance: -1.0,
                    ..DagSeparation::default()
                };
                let mut out = sentinel;
                // SAFETY: live handle, 6-element arrays, a writable output.
                let s =
                    unsafe { dag_guard_distance(g.0, q1.as_ptr(), q2.as_ptr(), mode, &mut out) };
                let expected = if !finite(&q1) || !finite(&q2) {
                    DagStatus::DAG_NON_FINITE
                } else if mode > DAG_MODE_ALL_PAIRS {
                    DagStatus::DAG_INVALID_ARGUMENT
                } else {
                    DagStatus::DAG_OK
                };
                assert_eq!(s, expected, "dag_guard_distance({q1:?}, {q2:?}, {mode})");
                if s == DagStatus::DAG_OK {
                    check_geometry(
                        out.distance,
                        &out.p1,
                        &out.p2,
                        &out.normal,
                        out.collision,
                        [out.link1, out.link2],
                        out.gjk_iterations,
                    );
                } else {
                    assert_eq!(out, sentinel, "a failed call wrote *out");
                }
            }
            2 => {
                let q = [0.0f64; 6];
                let which = inp.u8() % 6;
                let p = |i: u8| if which == i { ptr::null() } else { q.as_ptr() };
                let mut out = DagOutput::default();
                let pout: *mut DagOutput = if which == 5 {
                    ptr::null_mut()
                } else {
                    &mut out
                };
                let pg = if which == 4 { ptr::null_mut() } else { g.0 };
                // SAFETY: NULL or valid pointers.
                let s = unsafe { dag_guard_step(pg, 1e-3, p(0), p(1), p(2), p(3), pout) };
                assert_eq!(s, DagStatus::DAG_NULL_POINTER);
                assert_eq!(out, DagOutput::default(), "a failed call wrote *out");
            }
            _ => {
                let dt = if wild {
                    inp.wild(1e-5, 2e-2)
                } else {
                    inp.range(1e-5, 2e-2)
                };
                let (q1, dq1) = (joints(&mut inp, -4.0, 4.0), joints(&mut inp, -20.0, 20.0));
                let (q2, dq2) = (joints(&mut inp, -4.0, 4.0), joints(&mut inp, -20.0, 20.0));
                let sentinel = DagOutput {
                    distance: -1.0,
                    ..DagOutput::default()
                };
                let mut out = sentinel;
                // SAFETY: live handle, 6-element arrays, a writable output.
                let s = unsafe {
                    dag_guard_step(
                        g.0,
                        dt,
                        q1.as_ptr(),
                        dq1.as_ptr(),
                        q2.as_ptr(),
                        dq2.as_ptr(),
                        &mut out,
                    )
                };
                let inputs_finite = [q1, dq1, q2, dq2].iter().all(|a| finite(a));
                let expected = if !inputs_finite || !dt.is_finite() {
                    DagStatus::DAG_NON_FINITE
                } else if dt <= 0.0 {
                    DagStatus::DAG_INVALID_ARGUMENT
                } else {
                    DagStatus::DAG_OK
                };
                // Tame inputs (drawn from the plain ranges) on the default configuration can
                // never overflow, so only wild ones may be refused as out of range.
                let tame = !wild && sel & 1 == 0 && !wild_memory;
                if expected == DagStatus::DAG_OK && tame {
                    assert_eq!(s, DagStatus::DAG_OK, "tame step refused");
                } else if expected == DagStatus::DAG_OK {
                    assert!(
                        step_accepts(s),
                        "dag_guard_step(dt {dt:e}, {q1:?}, {dq1:?}, {q2:?}, {dq2:?}): {s:?}"
                    );
                } else {
                    assert_eq!(
                        s, expected,
                        "dag_guard_step(dt {dt:e}, {q1:?}, {dq1:?}, {q2:?}, {dq2:?})"
                    );
                }
                if s != DagStatus::DAG_OK {
                    assert_eq!(out, sentinel, "a failed call wrote *out");
                    continue;
                }
                check_output(&out, cfg.force_cap);
                wild_memory |= wild;
                let mut twin_out = DagOutput::default();
                // SAFETY: as above.
                let st = unsafe {
                    dag_guard_step(
                        twin.0,
                        dt,
                        q1.as_ptr(),
                        dq1.as_ptr(),
                        q2.as_ptr(),
                        dq2.as_ptr(),
                        &mut twin_out,
                    )
                };
                assert_eq!(st, DagStatus::DAG_OK);
                assert!(
                    bits_equal(&out, &twin_out),
                    "a failed call changed the guard's state:\n{out:?}\n{twin_out:?}"
                );
            }
        }
    }
}

fn output_reals(o: &DagOutput) -> Vec<f64> {
    let mut v = Vec::with_capacity(32);
    v.extend_from_slice(&o.dtau1);
    v.extend_from_slice(&o.dtau2);
    v.extend([o.distance, o.distance_rate]);
    v.extend_from_slice(&o.p1);
    v.extend_from_slice(&o.p2);
    v.extend_from_slice(&o.normal);
    v.extend([o.force, o.z, o.f, o.df, o.ddf]);
    v
}

/// Bitwise equality (NaN-safe, unlike `==`).
pub fn bits_equal(a: &DagOutput, b: &DagOutput) -> bool {
    let (x, y) = (output_reals(a), output_reals(b));
    x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits())
        && (a.link1, a.link2, a.collision, a.limit_warning)
            == (b.link1, b.link2, b.collision, b.limit_warning)
        && (a.limit_mask1, a.limit_mask2, a.gjk_calls, a.gjk_iterations)
            == (b.limit_mask1, b.limit_mask2, b.gjk_calls, b.gjk_iterations)
}

/// The invariants of a successful step.
pub fn check_output(o: &DagOutput, force_cap: f64) {
    assert!(
        finite(&output_reals(o)),
        "non-finite output with DAG_OK: {o:?}"
    );
    check_geometry(
        o.distance,
        &o.p1,
        &o.p2,
        &o.normal,
        o.collision,
        [o.link1, o.link2],
        o.gjk_iterations,
    );
    assert!(
        (0.0..=force_cap).contains(&o.force),
        "F = {} outside [0, {force_cap}]",
        o.force
    );
    if o.collision {
        assert_eq!(
            o.force, force_cap,
            "contact without the strongest repulsion"
        );
        assert_eq!(o.distance_rate, 0.0);
    }
    assert_eq!(o.limit_warning, (o.limit_mask1 | o.limit_mask2) != 0);
    assert!(o.limit_mask1 < 64 && o.limit_mask2 < 64);
}

/// The invariants every separation result shares (step and distance query).
pub fn check_geometry(
    d: f64,
    p1: &[f64; 3],
    p2: &[f64; 3],
    normal: &[f64; 3],
    collision: bool,
    links: [u32; 2],
    iterations: u32,
) {
    assert!(
        d.is_finite() && finite(p1) && finite(p2) && finite(normal),
        "non-finite geometry: d {d}, {p1:?}, {p2:?}, n {normal:?}"
    );
    assert!(d >= 0.0, "negative distance {d}");
    let n = dist3(normal, &[0.0; 3]);
    assert!(
        (n - 1.0).abs() < 1e-9,
        "normal {normal:?} is not a unit vector"
    );
    if collision {
        assert_eq!(d, 0.0, "collision with d = {d}");
    } else {
        // The cell spans a few metres, so 1e-9 m is far above rounding.
        let gap = dist3(p1, p2);
        assert!((gap - d).abs() <= 1e-9, "|p1 - p2| = {gap} but d = {d}");
        if d > 0.0 {
            for k in 0..3 {
                let nk = (p2[k] - p1[k]) / d;
                assert!(
                    (nk - normal[k]).abs() < 1e-6,
                    "normal {normal:?} is not (p2 - p1)/d"
                );
            }
        }
    }
    for l in links {
        assert!([2, 3, 4, 6].contains(&l), "unknown link {l}");
    }
    assert!(
        iterations <= MAX_GJK_ITERATIONS,
        "{iterations} GJK iterations"
    );
}

// ---------------------------------------------------------------------------------------------
// FMI 2.0 call sequences
// ---------------------------------------------------------------------------------------------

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
pub fn fmi_sequence(data: &[u8]) {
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
                220..=239 => VARIABLE_COUNT as u32 + inp.u8() as u32 % 4,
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
            3 => fmi2SetupExperiment(
                c,
                inp.u8() as i32 & 1,
                inp.wild(0.0, 1.0),
                inp.wild(-1.0, 1.0),
                inp.u8() as i32 & 1,
                inp.wild(0.0, 10.0),
            ),
            4 => fmi2EnterInitializationMode(c),
            5 => fmi2ExitInitializationMode(c),
            6 => fmi2Terminate(c),
            7 => fmi2Reset(c),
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
                let s = fmi2DoStep(c, t, h, FMI2_TRUE);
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
                    0 => fmi2CancelStep(c),
                    1 => fmi2SetRealInputDerivatives(c, &vr, 1, &order, &x),
                    2 => fmi2GetRealOutputDerivatives(c, &vr, 1, &order, &mut y),
                    _ => fmi2GetDirectionalDerivative(c, &vr, 1, &vr, 1, &x, &mut y),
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
                        last = fmi2DoStep(f.c, t, 1e-3, FMI2_TRUE);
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
