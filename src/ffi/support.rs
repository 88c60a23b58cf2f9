//! Boundary helpers of the C ABI: panic catching, the thread-local last error, argument
//! conversion. Nothing here is exported.

use super::{
    DagConfig, DagDistanceMode, DagStatus, DAG_DOF, DAG_MODE_ALL_PAIRS, DAG_MODE_HIERARCHICAL,
};
use crate::guard::{self, DistanceMode, Gains, GuardConfig};
use crate::robot::puma560::BasePose;
use crate::Vec3;
use libc::c_char;
use std::cell::RefCell;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Why a call failed: the status to return and the message for `dag_last_error`.
#[derive(Debug)]
pub(super) struct Failure {
    status: DagStatus,
    message: String,
}

impl Failure {
    pub(super) fn new(status: DagStatus, message: String) -> Self {
        Self { status, message }
    }

    pub(super) fn null(arg: &str) -> Self {
        Self::new(
            DagStatus::DAG_NULL_POINTER,
            format!("{arg} is a null pointer; pass a valid pointer"),
        )
    }

    fn non_finite(arg: &str) -> Self {
        Self::new(
            DagStatus::DAG_NON_FINITE,
            format!("{arg} is not a finite number (NaN or infinite)"),
        )
    }
}

impl From<guard::Error> for Failure {
    fn from(e: guard::Error) -> Self {
        let status = match e {
            guard::Error::WrongLength { .. } => DagStatus::DAG_WRONG_LENGTH,
            guard::Error::NonFinite { .. } => DagStatus::DAG_NON_FINITE,
            guard::Error::InvalidTimeStep(dt) if !dt.is_finite() => DagStatus::DAG_NON_FINITE,
            guard::Error::InvalidTimeStep(_)
            | guard::Error::InvalidConfig(_)
            | guard::Error::Overflow => DagStatus::DAG_INVALID_ARGUMENT,
        };
        Self::new(status, e.to_string())
    }
}

thread_local! {
    // The one piece of state the ABI keeps, per thread so that handles on different threads
    // never see each other's errors.
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

pub(super) fn set_last_error(message: String) {
    // An interior NUL would cut the C string short; none of our messages has one, but a panic
    // payload might.
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // Fails only while the thread is being torn down, when nobody can read the message.
    let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = c);
}

pub(super) fn last_error_ptr() -> *const c_char {
    LAST_ERROR
        .try_with(|e| e.borrow().as_ptr())
        .unwrap_or(c"".as_ptr())
}

/// Runs one entry point's body: turns its failure or panic into a status and the last-error
/// message prefixed with `function`.
pub(super) fn guarded(function: &str, body: impl FnOnce() -> Result<(), Failure>) -> DagStatus {
    // The bodies only touch the handle through `guard::step`/`distance_only`, which commit
    // state last, so a handle is consistent even if one of them unwinds.
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => DagStatus::DAG_OK,
        Ok(Err(f)) => {
            set_last_error(format!("{function}: {}", f.message));
            f.status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(format!(
                "{function}: internal error (panic: {what}); the handle is still valid, \
                 please report this as a bug"
            ));
            DagStatus::DAG_INTERNAL_ERROR
        }
    }
}

/// Stores `value` in `*out`.
///
/// # Safety
/// `out` is NULL or writable for one `T`.
pub(super) unsafe fn write<T>(out: *mut T, arg: &str, value: T) -> Result<(), Failure> {
    if out.is_null() {
        return Err(Failure::null(arg));
    }
    // SAFETY: non-NULL and writable by the caller's contract; alignment is not required.
    unsafe { out.write_unaligned(value) };
    Ok(())
}

/// Copies a joint array; finiteness is left to the guard, which names the element.
///
/// # Safety
/// `p` is NULL or points to `DAG_DOF` readable doubles.
pub(super) unsafe fn joints(p: *const f64, arg: &str) -> Result<[f64; DAG_DOF], Failure> {
    if p.is_null() {
        return Err(Failure::null(arg));
    }
    let mut a = [0.0; DAG_DOF];
    for (i, v) in a.iter_mut().enumerate() {
        // SAFETY: `i < DAG_DOF` doubles are readable by contract.
        *v = unsafe { p.add(i).read_unaligned() };
    }
    Ok(a)
}

/// Checks that `len` doubles can be a vertex array (non-zero, a multiple of 3).
pub(super) fn vertex_len(len: usize, arg: &str) -> Result<(), Failure> {
    if len == 0 {
        return Err(Failure::new(
            DagStatus::DAG_WRONG_LENGTH,
            format!("{arg} has 0 doubles; a polytope needs at least one vertex (3 doubles)"),
        ));
    }
    if len % 3 != 0 {
        return Err(Failure::new(
            DagStatus::DAG_WRONG_LENGTH,
            format!("{arg} has {len} doubles, not a multiple of 3 (x, y, z per vertex)"),
        ));
    }
    if len > isize::MAX as usize / std::mem::size_of::<f64>() {
        return Err(Failure::new(
            DagStatus::DAG_WRONG_LENGTH,
            format!("{arg} length {len} cannot be the size of an array"),
        ));
    }
    Ok(())
}

/// Largest polytope coordinate magnitude the C ABI accepts: GJK's signed volumes multiply
/// three coordinate differences, which stays finite below about 1e102.
pub(super) const MAX_COORDINATE: f64 = 1e100;

/// Refuses vertices with a coordinate beyond ±[`MAX_COORDINATE`] (after the finiteness check,
/// as the check order wants non-finite values reported first).
pub(super) fn coordinate_range(vs: &[Vec3], arg: &str) -> Result<(), Failure> {
    match vs
        .iter()
        .flat_map(|v| v.iter())
        .position(|x| x.abs() > MAX_COORDINATE)
    {
        None => Ok(()),
        Some(i) => Err(Failure::new(
            DagStatus::DAG_INVALID_ARGUMENT,
            format!("{arg}[{i}] is beyond ±{MAX_COORDINATE:e}; scale the polytopes down"),
        )),
    }
}

/// Copies a flat `x, y, z, x, y, z, …` array of `len` doubles into vertices.
///
/// # Safety
/// `p` is non-NULL and points to `len` readable doubles.
pub(super) unsafe fn vertices(p: *const f64, len: usize, arg: &str) -> Result<Vec<Vec3>, Failure> {
    vertex_len(len, arg)?;
    let mut out = Vec::with_capacity(len / 3);
    for k in 0..len / 3 {
        let mut v = [0.0; 3];
        for (c, x) in v.iter_mut().enumerate() {
            // SAFETY: `3k + c < len` doubles are readable by contract.
            *x = unsafe { p.add(3 * k + c).read_unaligned() };
            if !x.is_finite() {
                return Err(Failure::non_finite(&format!(
                    "{arg}[{}] (vertex {k}, {})",
                    3 * k + c,
                    ["x", "y", "z"][c]
                )));
            }
        }
        out.push(Vec3::from(v));
    }
    Ok(out)
}

pub(super) fn mode_from_c(mode: DagDistanceMode, arg: &str) -> Result<DistanceMode, Failure> {
    match mode {
        DAG_MODE_HIERARCHICAL => Ok(DistanceMode::Hierarchical),
        DAG_MODE_ALL_PAIRS => Ok(DistanceMode::AllPairs),
        m => Err(Failure::new(
            DagStatus::DAG_INVALID_ARGUMENT,
            format!(
                "{arg} is {m}; use DAG_MODE_HIERARCHICAL ({DAG_MODE_HIERARCHICAL}) or \
                 DAG_MODE_ALL_PAIRS ({DAG_MODE_ALL_PAIRS})"
            ),
        )),
    }
}

/// Range checks are the core's ([`GuardConfig::validate`]); only finiteness is checked here,
/// so that NaN/inf get their own status and the field's C name.
pub(super) fn config_from_c(c: &DagConfig) -> Result<GuardConfig, Failure> {
    let scalars = [
        ("config.k1", c.k1),
        ("config.k2", c.k2),
        ("config.k3", c.k3),
        ("config.d0", c.d0),
        ("config.force_cap", c.force_cap),
        ("config.ddf_time_constant", c.ddf_time_constant),
        ("config.base1_position[0]", c.base1_position[0]),
        ("config.base1_position[1]", c.base1_position[1]),
        ("config.base1_position[2]", c.base1_position[2]),
        ("config.base1_yaw", c.base1_yaw),
        ("config.base2_position[0]", c.base2_position[0]),
        ("config.base2_position[1]", c.base2_position[1]),
        ("config.base2_position[2]", c.base2_position[2]),
        ("config.base2_yaw", c.base2_yaw),
        ("config.mass_ratio_limit", c.mass_ratio_limit),
    ];
    if let Some((name, _)) = scalars.iter().find(|(_, v)| !v.is_finite()) {
        return Err(Failure::non_finite(name));
    }
    Ok(GuardConfig {
        gains: Gains {
            k1: c.k1,
            k2: c.k2,
            k3: c.k3,
        },
        d0: c.d0,
        force_cap: c.force_cap,
        ddf_time_constant: c.ddf_time_constant,
        base1: BasePose {
            position: c.base1_position,
            yaw: c.base1_yaw,
        },
        base2: BasePose {
            position: c.base2_position,
            yaw: c.base2_yaw,
        },
        mode: mode_from_c(c.mode, "config.mode")?,
        mass_ratio_limit: c.mass_ratio_limit,
    })
}

pub(super) fn config_to_c(g: &GuardConfig) -> DagConfig {
    DagConfig {
        k1: g.gains.k1,
        k2: g.gains.k2,
        k3: g.gains.k3,
        d0: g.d0,
        force_cap: g.force_cap,
        ddf_time_constant: g.ddf_time_constant,
        base1_position: g.base1.position,
        base1_yaw: g.base1.yaw,
        base2_position: g.base2.position,
        base2_yaw: g.base2.yaw,
        mode: match g.mode {
            DistanceMode::Hierarchical => DAG_MODE_HIERARCHICAL,
            DistanceMode::AllPairs => DAG_MODE_ALL_PAIRS,
        },
        mass_ratio_limit: g.mass_ratio_limit,
    }
}
