//! The C ABI: a thin layer over [`crate::guard`] and [`crate::geometry::gjk`].
//!
//! `include/dual_arm_guard.h` is generated from this file by `cargo xtask header` (cbindgen
//! parses this file only, so keep every exported item here; helpers live in `support.rs`).
//!
//! Conventions, stated once for every function:
//!
//! * Every fallible function returns a [`DagStatus`]. On failure nothing it was given is
//!   modified (out-parameters included, except that `dag_guard_new` nulls `*out`), and
//!   `dag_last_error` describes the problem.
//! * Checks run in this order: null pointers, lengths, non-finite values, other ranges. The
//!   first failing check decides the status.
//! * No panic crosses the boundary: one is caught and reported as `DAG_INTERNAL_ERROR`.
//! * Pointers to `double` arrays and to structs may be unaligned.

mod support;

use crate::geometry::gjk::{self, GjkStatus};
use crate::guard::{self, Data, Model};
use libc::{c_char, c_int, size_t};
use std::ptr;
use support::{config_from_c, config_to_c, guarded, joints, mode_from_c, vertices, write, Failure};

/// Degrees of freedom of each arm: the length of every joint array.
pub const DAG_DOF: usize = 6;

/// The result of every fallible call.
///
/// The numeric values are part of the ABI and never change.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DagStatus {
    /// Success.
    DAG_OK = 0,
    /// A required pointer argument is NULL.
    DAG_NULL_POINTER = 1,
    /// An argument is out of range: a negative or zero time step, an unknown distance mode, a
    /// configuration value outside its domain, finite step inputs whose result would overflow
    /// (joint velocities near 1e300 rad/s, a subnormal time step), polytope coordinates beyond
    /// ±1e100.
    DAG_INVALID_ARGUMENT = 2,
    /// An argument holds NaN or ±infinity.
    DAG_NON_FINITE = 3,
    /// An array length is wrong: a vertex array that is empty or not a multiple of 3 doubles.
    DAG_WRONG_LENGTH = 4,
    /// A bug in the library (a caught panic). The handle is still valid; please report the
    /// message of `dag_last_error`.
    DAG_INTERNAL_ERROR = 5,
}

/// How the minimum distance between the arms is found (a `DAG_MODE_*` value).
pub type DagDistanceMode = u32;
/// Coarse lower bounds for every link pair, GJK only where a bound could still beat the best
/// exact distance. The same answer as `DAG_MODE_ALL_PAIRS` with fewer GJK calls.
pub const DAG_MODE_HIERARCHICAL: DagDistanceMode = 0;
/// GJK on every link pair (the paper's baseline, and the reference).
pub const DAG_MODE_ALL_PAIRS: DagDistanceMode = 1;

/// How a GJK query ended (a `DAG_GJK_*` value).
pub type DagGjkStatus = u32;
/// The distance met the tolerance (about 1e-10 m), or the hulls were found to intersect.
pub const DAG_GJK_CONVERGED: DagGjkStatus = 0;
/// The iteration cap was hit; the result is the best found.
pub const DAG_GJK_MAX_ITERATIONS: DagGjkStatus = 1;
/// Numerical stall; the result is the best found.
pub const DAG_GJK_DEGENERATE: DagGjkStatus = 2;

/// Everything a user configures. Fill it with `dag_config_default`, then change fields.
///
/// Every field is plain data, so any bit pattern is safe to pass: bad values are rejected by
/// `dag_guard_new`, not undefined behaviour.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DagConfig {
    /// Spring gain `k1` of `F = k1 f + k2 f' + k3 f''` (N·m). Default 6.
    pub k1: f64,
    /// Damper gain `k2` (N·m·s). Default 100.
    pub k2: f64,
    /// Inertia gain `k3` (N·m·s²). Default −15.
    pub k3: f64,
    /// Distance beyond which the guard does not act (m), > 0. Default 0.40.
    pub d0: f64,
    /// Largest repulsion magnitude (N), > 0; applied as is in contact. Default 500.
    pub force_cap: f64,
    /// Time constant of the low-pass on `f''` (s), >= 0 (0 disables it). Default 0.2.
    pub ddf_time_constant: f64,
    /// Position of arm 1's base in the world (m). Default (0, 0, 0).
    pub base1_position: [f64; 3],
    /// Rotation of arm 1's base about world z (rad). Default 0.
    pub base1_yaw: f64,
    /// Position of arm 2's base in the world (m). Default (0, 0.60, 0).
    pub base2_position: [f64; 3],
    /// Rotation of arm 2's base about world z (rad). Default 0.
    pub base2_yaw: f64,
    /// Distance mode of `dag_guard_step`. Default `DAG_MODE_HIERARCHICAL`.
    pub mode: DagDistanceMode,
    /// Largest ratio of the damper's per-sample gain and the inertia term's added mass to the
    /// arms' effective mass along the normal, >= 0 (0 turns the bounds off). Default 0.5. See
    /// the Rust `GuardConfig::mass_ratio_limit`.
    pub mass_ratio_limit: f64,
}

/// Everything one `dag_guard_step` computes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DagOutput {
    /// Joint torque corrections of arm 1, `J1^T df1` (N·m): add them to arm 1's command.
    pub dtau1: [f64; DAG_DOF],
    /// Joint torque corrections of arm 2 (N·m).
    pub dtau2: [f64; DAG_DOF],
    /// Minimum distance between the arms (m); 0 in contact.
    pub distance: f64,
    /// Its rate from the joint velocities (m/s); 0 in contact.
    pub distance_rate: f64,
    /// Closest point on arm 1 (world frame, m).
    pub p1: [f64; 3],
    /// Closest point on arm 2 (world frame, m).
    pub p2: [f64; 3],
    /// Unit direction from arm 1 towards arm 2 along which the repulsion acts.
    pub normal: [f64; 3],
    /// Repulsion magnitude `F = k1 f + s2 (k2 f' + s3 k3 f'')` (N), clamped to `[0, force_cap]`;
    /// `s2`, `s3` are `damping_scale` and `inertia_scale`.
    pub force: f64,
    /// `z = 1/d − 1/d0` (1/m).
    pub z: f64,
    /// `f = max(z, 0)`.
    pub f: f64,
    /// `f'` (1/(m·s)).
    pub df: f64,
    /// Filtered `f''` (1/(m·s²)).
    pub ddf: f64,
    /// Link of arm 1 carrying `p1` (2, 3, 4, or 6 for the wrist + gripper).
    pub link1: u32,
    /// Link of arm 2 carrying `p2`.
    pub link2: u32,
    /// Whether the arms touch or overlap.
    pub collision: bool,
    /// Whether any joint angle is beyond its limit (the step still computes).
    pub limit_warning: bool,
    /// Joints of arm 1 beyond their limits (bit `i` for joint `i + 1`).
    pub limit_mask1: u8,
    /// Joints of arm 2 beyond their limits.
    pub limit_mask2: u8,
    /// GJK calls made this step.
    pub gjk_calls: u32,
    /// Most GJK iterations of any call this step.
    pub gjk_iterations: u32,
    /// Factor in [0, 1] the damper and inertia terms were scaled by to keep the sampled loop
    /// stable (1: the paper's law unchanged).
    pub damping_scale: f64,
    /// Further factor in [0, 1] on the inertia term, keeping its added mass bounded.
    pub inertia_scale: f64,
    /// The arms' effective mass along the normal (kg), where the bounds needed it; `INFINITY`
    /// otherwise.
    pub effective_mass: f64,
    /// Link pairs sharing the force: 1 unless another pair is within 12 mm of the closest.
    pub blended_pairs: u32,
}

/// The closest pair of links between the arms, from `dag_guard_distance`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DagSeparation {
    /// Minimum distance between the arms (m); 0 in contact.
    pub distance: f64,
    /// Closest point on arm 1 (world frame, m).
    pub p1: [f64; 3],
    /// Closest point on arm 2 (world frame, m).
    pub p2: [f64; 3],
    /// Unit direction from arm 1 towards arm 2 (in contact: a documented stand-in, see the
    /// Rust `Separation::collision`).
    pub normal: [f64; 3],
    /// Link of arm 1 carrying `p1`.
    pub link1: u32,
    /// Link of arm 2 carrying `p2`.
    pub link2: u32,
    /// Whether the arms touch or overlap.
    pub collision: bool,
    /// GJK calls made.
    pub gjk_calls: u32,
    /// Most GJK iterations of any call.
    pub gjk_iterations: u32,
}

/// The distance between two convex polytopes, from `dag_polytope_distance`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DagProximity {
    /// Euclidean distance between the convex hulls; 0 when they touch or overlap.
    pub distance: f64,
    /// Witness point in the hull of `a`.
    pub p1: [f64; 3],
    /// Witness point in the hull of `b`; `|p1 − p2| = distance` up to rounding.
    pub p2: [f64; 3],
    /// Whether the hulls touch or overlap (distance at most 1e-10 m).
    pub collision: bool,
    /// GJK iterations performed.
    pub iterations: u32,
    /// How the query ended (a `DAG_GJK_*` value).
    pub status: DagGjkStatus,
}

/// An opaque guard instance: the immutable model and its workspace.
///
/// Created by `dag_guard_new`, owned by the caller, released by `dag_guard_free`. A handle is
/// not thread-safe: use one from one thread at a time (it may move between threads). Separate
/// handles are independent, and the library has no global state, so one handle per thread
/// needs no locking.
pub struct DagGuard {
    model: Model,
    data: Data,
}

/// The library version, e.g. `"0.1.0"`: a static NUL-terminated string, never freed.
#[no_mangle]
pub extern "C" fn dag_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// A short static description of `status` (any integer; unknown values give
/// `"unknown status"`). Never NULL, never freed.
#[no_mangle]
pub extern "C" fn dag_status_message(status: c_int) -> *const c_char {
    let s: &'static str = match status {
        0 => "success\0",
        1 => "a required pointer argument is NULL\0",
        2 => "an argument is out of range\0",
        3 => "an argument is NaN or infinite\0",
        4 => "an array has the wrong length\0",
        5 => "internal error in dual-arm-guard (a bug; please report it)\0",
        _ => "unknown status\0",
    };
    s.as_ptr().cast()
}

/// The message of the last failed call on the calling thread, naming the function, the
/// argument and what to do, e.g. `"dag_guard_step: q1[2] is not a finite number"`; `""`
/// if no call has failed on this thread.
///
/// The string is owned by the library and thread-local: it stays valid until the next failing
/// call on the same thread. Successful calls do not clear it, so read it only after a call
/// returned a status other than `DAG_OK`. Never NULL.
#[no_mangle]
pub extern "C" fn dag_last_error() -> *const c_char {
    support::last_error_ptr()
}

/// Fills `*out` with the defaults: the paper's cell (arm 2's base 0.60 m along world y), the
/// paper's tuned gains (6, 100, −15), `d0` = 0.40 m, a 500 N force cap and
/// `DAG_MODE_HIERARCHICAL`.
///
/// # Safety
/// `out` is NULL or points to writable memory for one `DagConfig`.
#[no_mangle]
pub unsafe extern "C" fn dag_config_default(out: *mut DagConfig) -> DagStatus {
    guarded("dag_config_default", || {
        // SAFETY: the caller guarantees `out` is NULL or writable; `write` checks NULL.
        unsafe { write(out, "out", config_to_c(&guard::GuardConfig::default())) }
    })
}

/// Creates a guard from `*config` and stores it in `*out` (NULL on failure).
///
/// The caller owns the new handle and must release it with `dag_guard_free`. Creation
/// allocates; stepping afterwards does not.
///
/// # Safety
/// `config` is NULL or points to a readable `DagConfig`; `out` is NULL or points to writable
/// memory for one pointer.
#[no_mangle]
pub unsafe extern "C" fn dag_guard_new(
    config: *const DagConfig,
    out: *mut *mut DagGuard,
) -> DagStatus {
    guarded("dag_guard_new", || {
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        // SAFETY: `out` is non-NULL and writable by the caller's contract.
        unsafe { out.write_unaligned(ptr::null_mut()) };
        if config.is_null() {
            return Err(Failure::null("config"));
        }
        // SAFETY: non-NULL and readable by contract; every field accepts any bit pattern.
        let c = unsafe { config.read_unaligned() };
        let model = Model::new(config_from_c(&c)?)?;
        let data = Data::new(&model);
        let handle = Box::into_raw(Box::new(DagGuard { model, data }));
        // SAFETY: as above.
        unsafe { out.write_unaligned(handle) };
        Ok(())
    })
}

/// Releases a guard created by `dag_guard_new`. NULL is ignored. The handle must not be used
/// afterwards.
///
/// # Safety
/// `guard` is NULL or a handle from `dag_guard_new` not yet freed, not in use by another
/// thread.
#[no_mangle]
pub unsafe extern "C" fn dag_guard_free(guard: *mut DagGuard) {
    if guard.is_null() {
        return;
    }
    // Dropping plain vectors cannot panic, but the boundary rule has no exceptions.
    let _ = guarded("dag_guard_free", || {
        // SAFETY: a live handle from `Box::into_raw` in `dag_guard_new`, by contract.
        drop(unsafe { Box::from_raw(guard) });
        Ok(())
    });
}

/// Clears the state the guard keeps between steps (the `f''` filter), as after creation. Use
/// it when the control loop restarts or after a pause longer than a few samples.
///
/// # Safety
/// `guard` is NULL or a live handle not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn dag_guard_reset(guard: *mut DagGuard) -> DagStatus {
    guarded("dag_guard_reset", || {
        // SAFETY: NULL or a live, exclusively used handle, by contract.
        let g = unsafe { guard.as_mut() }.ok_or_else(|| Failure::null("guard"))?;
        g.data.reset();
        Ok(())
    })
}

/// One control sample: torque corrections for joint angles `q1`, `q2` (rad) and velocities
/// `dq1`, `dq2` (rad/s) of arms 1 and 2 (`DAG_DOF` doubles each), `dt` seconds (> 0) after
/// the previous sample. Writes `*out`.
///
/// Never allocates. On failure (`DAG_NULL_POINTER`, `DAG_NON_FINITE` for NaN/inf in any
/// input, `DAG_INVALID_ARGUMENT` for `dt <= 0` or finite inputs whose result would overflow)
/// the guard's state and `*out` are unchanged: a successful call's outputs are all finite.
/// Joint angles beyond the limits are not an error: they set `limit_warning`.
///
/// # Safety
/// `guard` is NULL or a live handle not in use by another thread; each array pointer is NULL
/// or points to `DAG_DOF` readable doubles; `out` is NULL or writable for one `DagOutput`.
#[no_mangle]
pub unsafe extern "C" fn dag_guard_step(
    guard: *mut DagGuard,
    dt: f64,
    q1: *const f64,
    dq1: *const f64,
    q2: *const f64,
    dq2: *const f64,
    out: *mut DagOutput,
) -> DagStatus {
    guarded("dag_guard_step", || {
        // SAFETY: NULL or a live, exclusively used handle, by contract.
        let g = unsafe { guard.as_mut() }.ok_or_else(|| Failure::null("guard"))?;
        // SAFETY (all four): NULL or DAG_DOF readable doubles, by contract; NULL is checked.
        let (q1, dq1) = unsafe { (joints(q1, "q1")?, joints(dq1, "dq1")?) };
        let (q2, dq2) = unsafe { (joints(q2, "q2")?, joints(dq2, "dq2")?) };
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        let o = guard::step(&g.model, &mut g.data, dt, &q1, &dq1, &q2, &dq2)?;
        let r = o.repulsion;
        let c = DagOutput {
            dtau1: o.dtau1,
            dtau2: o.dtau2,
            distance: o.distance,
            distance_rate: o.distance_rate,
            p1: o.p1,
            p2: o.p2,
            normal: o.normal,
            force: r.force,
            z: r.z,
            f: r.f,
            df: r.df,
            ddf: r.ddf,
            link1: o.link1.into(),
            link2: o.link2.into(),
            collision: o.collision,
            limit_warning: o.limit_warning,
            limit_mask1: o.limit_mask1,
            limit_mask2: o.limit_mask2,
            gjk_calls: o.gjk_calls,
            gjk_iterations: o.gjk_iterations,
            damping_scale: r.damping_scale,
            inertia_scale: r.inertia_scale,
            effective_mass: r.effective_mass,
            blended_pairs: o.blended_pairs,
        };
        // SAFETY: non-NULL (checked) and writable, by contract.
        unsafe { write(out, "out", c) }
    })
}

/// The minimum distance between the arms at joint angles `q1`, `q2` (`DAG_DOF` doubles each,
/// rad), found with `mode` (a `DAG_MODE_*` value, independent of the configured one). Writes
/// `*out`. The guard's impedance state is not touched, so this can be called between steps.
///
/// Never allocates. `DAG_INVALID_ARGUMENT` for an unknown mode.
///
/// # Safety
/// `guard` is NULL or a live handle not in use by another thread; `q1`, `q2` are NULL or point
/// to `DAG_DOF` readable doubles; `out` is NULL or writable for one `DagSeparation`.
#[no_mangle]
pub unsafe extern "C" fn dag_guard_distance(
    guard: *mut DagGuard,
    q1: *const f64,
    q2: *const f64,
    mode: DagDistanceMode,
    out: *mut DagSeparation,
) -> DagStatus {
    guarded("dag_guard_distance", || {
        // SAFETY: NULL or a live, exclusively used handle, by contract.
        let g = unsafe { guard.as_mut() }.ok_or_else(|| Failure::null("guard"))?;
        // SAFETY: NULL or DAG_DOF readable doubles, by contract; NULL is checked.
        let (q1, q2) = unsafe { (joints(q1, "q1")?, joints(q2, "q2")?) };
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        // Non-finite values before other ranges (the mode): the module's check order.
        guard::joint_array("q1", &q1)?;
        guard::joint_array("q2", &q2)?;
        let mode = mode_from_c(mode, "mode")?;
        let s = guard::distance_only(&g.model, &mut g.data, &q1, &q2, mode)?;
        let c = DagSeparation {
            distance: s.distance,
            p1: s.p1.into(),
            p2: s.p2.into(),
            normal: s.normal.into(),
            link1: s.link1.into(),
            link2: s.link2.into(),
            collision: s.collision,
            gjk_calls: s.gjk_calls,
            gjk_iterations: s.gjk_iterations,
        };
        // SAFETY: non-NULL (checked) and writable, by contract.
        unsafe { write(out, "out", c) }
    })
}

/// The distance between the convex hulls of two vertex sets, with witness points: `a` holds
/// `a_len` doubles (`a_len / 3` vertices as x, y, z triples, any order, duplicates and
/// interior points allowed), `b` likewise. Writes `*out`. Needs no guard handle.
///
/// `DAG_WRONG_LENGTH` when a length is 0 or not a multiple of 3, `DAG_NON_FINITE` when a
/// coordinate is NaN or infinite, `DAG_INVALID_ARGUMENT` when one is beyond ±1e100 (where
/// squared distances and simplex volumes overflow). Allocates a copy of the vertices.
///
/// # Safety
/// `a` is NULL or points to `a_len` readable doubles, `b` likewise with `b_len`; `out` is NULL
/// or writable for one `DagProximity`.
#[no_mangle]
pub unsafe extern "C" fn dag_polytope_distance(
    a: *const f64,
    a_len: size_t,
    b: *const f64,
    b_len: size_t,
    out: *mut DagProximity,
) -> DagStatus {
    guarded("dag_polytope_distance", || {
        if a.is_null() {
            return Err(Failure::null("a"));
        }
        if b.is_null() {
            return Err(Failure::null("b"));
        }
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        // Both lengths before any value: the check order of the module documentation.
        support::vertex_len(a_len, "a")?;
        support::vertex_len(b_len, "b")?;
        // SAFETY: non-NULL and `*_len` readable doubles, by contract.
        let (va, vb) = unsafe { (vertices(a, a_len, "a")?, vertices(b, b_len, "b")?) };
        support::coordinate_range(&va, "a")?;
        support::coordinate_range(&vb, "b")?;
        let p = gjk::polytope_distance(&va, &vb);
        let c = DagProximity {
            distance: p.distance,
            p1: p.p1.into(),
            p2: p.p2.into(),
            collision: p.intersecting,
            iterations: p.iterations,
            status: match p.status {
                GjkStatus::Converged => DAG_GJK_CONVERGED,
                GjkStatus::MaxIterations => DAG_GJK_MAX_ITERATIONS,
                GjkStatus::Degenerate => DAG_GJK_DEGENERATE,
            },
        };
        // SAFETY: non-NULL (checked) and writable, by contract.
        unsafe { write(out, "out", c) }
    })
}

#[cfg(test)]
mod tests {
    use super::support::set_last_error;
    use super::*;
    use std::ffi::CStr;

    fn last() -> String {
        // SAFETY: `dag_last_error` never returns NULL and the string lives until the next
        // failure on this thread.
        unsafe { CStr::from_ptr(dag_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn a_panic_becomes_internal_error_with_a_message() {
        let s = guarded("dag_test", || panic!("boom {}", 42));
        assert_eq!(s, DagStatus::DAG_INTERNAL_ERROR);
        let m = last();
        assert!(m.starts_with("dag_test: internal error"), "{m}");
        assert!(m.contains("boom 42"), "{m}");
    }

    #[test]
    fn messages_cover_every_status() {
        for s in 0..=5 {
            // SAFETY: static NUL-terminated strings.
            let m = unsafe { CStr::from_ptr(dag_status_message(s)) };
            assert_ne!(m.to_bytes(), b"unknown status");
        }
        set_last_error("x: y".into());
        assert_eq!(last(), "x: y");
    }
}
