//! The guard: per control sample, forward kinematics → two-stage distance → Jacobians at the
//! closest points → impedance force → joint torque corrections (eq. 20-26).
//!
//! [`Model`] is immutable and shareable; [`Data`] is one instance's workspace. [`step`] borrows
//! both, allocates nothing and has bounded work (GJK iterations are capped).

pub mod data;
pub mod distance;
pub mod impedance;
pub mod model;

pub use data::Data;
pub use distance::Separation;
pub use impedance::{ImpedanceState, Repulsion};
pub use model::{Body, DistanceMode, Gains, GuardConfig, Model};

use crate::robot::dynamics;
use crate::robot::puma560::{limit_violations, point_jacobian, DOF};
use nalgebra::Vector6;
use std::fmt;

/// Why a call was refused. Every variant leaves the state [`Data`] carries between samples
/// (its impedance memory) unchanged; [`Error::Overflow`] alone is found after the kinematics,
/// so `Data::frames` then hold the refused sample's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// A slice argument has the wrong number of elements.
    WrongLength {
        /// The argument's name.
        arg: &'static str,
        /// Elements required.
        expected: usize,
        /// Elements given.
        got: usize,
    },
    /// An argument holds NaN or ±∞.
    NonFinite {
        /// The argument's name.
        arg: &'static str,
        /// Index of the first bad element.
        index: usize,
    },
    /// The time step is not a finite positive number.
    InvalidTimeStep(f64),
    /// A configuration value is out of range.
    InvalidConfig(&'static str),
    /// Every input is finite but the result is not: joint velocities or `1/dt` so large (say
    /// 1e300 rad/s, a subnormal `dt`) that `ḋ`, `ḟ` or `f̈` overflow, or gains so large that
    /// `F` does. Refused rather than returned, so a NaN never reaches the output or the filter
    /// memory (where it would stay for every later sample).
    Overflow,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::WrongLength { arg, expected, got } => {
                write!(f, "{arg} must have {expected} elements, got {got}")
            }
            Error::NonFinite { arg, index } => write!(f, "{arg}[{index}] is not a finite number"),
            Error::InvalidTimeStep(dt) => write!(f, "time step must be finite and > 0, got {dt}"),
            Error::InvalidConfig(why) => write!(f, "invalid configuration: {why}"),
            Error::Overflow => write!(
                f,
                "the inputs are finite but the result overflows: joint velocities or 1/dt \
                 (or the gains) are too large"
            ),
        }
    }
}

impl std::error::Error for Error {}

/// Everything one step computes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Output {
    /// Joint torque corrections of arm 1, `J1ᵀ Δf1` (N·m).
    pub dtau1: [f64; DOF],
    /// Joint torque corrections of arm 2, `J2ᵀ Δf2` (N·m).
    pub dtau2: [f64; DOF],
    /// Minimum distance between the arms (m); 0 in contact.
    pub distance: f64,
    /// Its rate `ḋ` from the joint velocities (m/s): where pairs share the force
    /// ([`Output::blended_pairs`] > 1), their weighted rate (the softmin's); 0 in contact.
    pub distance_rate: f64,
    /// Closest point on arm 1 (world frame, m).
    pub p1: [f64; 3],
    /// Closest point on arm 2 (world frame, m).
    pub p2: [f64; 3],
    /// Unit direction from arm 1 towards arm 2 at the closest pair (world frame): the
    /// repulsion's direction unless the force is shared ([`Output::blended_pairs`] > 1).
    pub normal: [f64; 3],
    /// Link of arm 1 carrying `p1` (2, 3, 4, or 6 for the wrist + gripper).
    pub link1: u8,
    /// Link of arm 2 carrying `p2`.
    pub link2: u8,
    /// The impedance law's terms, with the repulsion magnitude `F` (N).
    pub repulsion: Repulsion,
    /// Whether the arms touch or overlap.
    pub collision: bool,
    /// Penetration depth when they overlap (m, EPA); 0 otherwise.
    pub penetration_depth: f64,
    /// Whether any joint angle is beyond its limit (the step still computes).
    pub limit_warning: bool,
    /// Joints beyond their limits, arm 1 (bit `i` for joint `i + 1`).
    pub limit_mask1: u8,
    /// Joints beyond their limits, arm 2.
    pub limit_mask2: u8,
    /// GJK calls made this step.
    pub gjk_calls: u32,
    /// Most GJK iterations of any call this step.
    pub gjk_iterations: u32,
    /// Link-body pairs sharing the force: 1 unless another pair is within [`BLEND_REACH`] of
    /// the closest (see [`BLEND_WIDTH`]).
    pub blended_pairs: u32,
}

/// Copies a 6-element slice into an array after checking its length and finiteness.
pub fn joint_array(arg: &'static str, v: &[f64]) -> Result<[f64; DOF], Error> {
    let a: [f64; DOF] = v.try_into().map_err(|_| Error::WrongLength {
        arg,
        expected: DOF,
        got: v.len(),
    })?;
    if let Some(index) = a.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { arg, index });
    }
    Ok(a)
}

/// One control sample: torque corrections for joint angles `q1, q2` (rad) and velocities
/// `dq1, dq2` (rad/s) of arms 1 and 2, `dt` seconds after the previous sample.
///
/// Errors (wrong lengths, non-finite values, `dt ≤ 0`, [`Error::Overflow`]) leave the
/// impedance state untouched. Joint angles beyond the limits are reported in
/// [`Output::limit_warning`] and computed anyway.
pub fn step(
    model: &Model,
    data: &mut Data,
    dt: f64,
    q1: &[f64],
    dq1: &[f64],
    q2: &[f64],
    dq2: &[f64],
) -> Result<Output, Error> {
    let q1 = joint_array("q1", q1)?;
    let dq1 = joint_array("dq1", dq1)?;
    let q2 = joint_array("q2", q2)?;
    let dq2 = joint_array("dq2", dq2)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidTimeStep(dt));
    }
    let cfg = model.config();
    let sep = distance::distance_within(model, data, &q1, &q2, cfg.mode, BLEND_REACH);
    let bodies = model.bodies();
    let (v1, v2) = (Vector6::from(dq1), Vector6::from(dq2));
    // Per unit of F: the joint torques on each arm, and ḋ.
    let (mut w1, mut w2, mut d_rate, mut blended) = (Vector6::zeros(), Vector6::zeros(), 0.0, 0);
    if sep.collision || sep.distance <= 0.0 {
        // In contact the distance is pinned at 0 and the force is along the penetration normal.
        let j1 = point_jacobian(&data.frames[0], bodies[sep.body1].frame, &sep.p1);
        let j2 = point_jacobian(&data.frames[1], bodies[sep.body2].frame, &sep.p2);
        w1 = j1.transpose() * -sep.normal;
        w2 = j2.transpose() * sep.normal;
        blended = 1;
    } else {
        let mut total = 0.0;
        for (b1, b2, d, p1, p2) in distance::pairs_within(model, data, sep.distance, BLEND_REACH) {
            let weight = (-(d - sep.distance) / BLEND_WIDTH).exp();
            let n = (p2 - p1) / d;
            let j1 = point_jacobian(&data.frames[0], bodies[b1].frame, &p1);
            let j2 = point_jacobian(&data.frames[1], bodies[b2].frame, &p2);
            d_rate += weight * n.dot(&(j2 * v2 - j1 * v1));
            w1 += j1.transpose() * (-n * weight);
            w2 += j2.transpose() * (n * weight);
            total += weight;
            blended += 1;
        }
        d_rate /= total;
        w1 /= total;
        w2 /= total;
    }

    let sample = impedance::Sample {
        d: sep.distance,
        d_rate,
        contact: sep.collision,
        dt,
    };
    let effective_mass = if impedance::needs_effective_mass(cfg, sep.distance, sep.collision) {
        1.0 / (dynamics::inverse_effective_mass(&data.frames[0], &w1)
            + dynamics::inverse_effective_mass(&data.frames[1], &w2))
    } else {
        f64::INFINITY
    };
    let (rep, next) = impedance::evaluate(cfg, &data.impedance, &sample, effective_mass);

    // Eq. 22 and 25: arm 1 is pushed along n21 = −n12, arm 2 along n12, Δτ = Jᵀ Δf; near a tie
    // each pair takes its weight's share of F.
    let t1 = w1 * rep.force;
    let t2 = w2 * rep.force;
    let n12 = sep.normal;
    let (m1, m2) = (limit_violations(&q1), limit_violations(&q2));
    let out = Output {
        dtau1: t1.into(),
        dtau2: t2.into(),
        distance: sep.distance,
        distance_rate: d_rate,
        p1: sep.p1.into(),
        p2: sep.p2.into(),
        normal: n12.into(),
        link1: sep.link1,
        link2: sep.link2,
        repulsion: rep,
        collision: sep.collision,
        penetration_depth: sep.depth,
        limit_warning: (m1 | m2) != 0,
        limit_mask1: m1,
        limit_mask2: m2,
        gjk_calls: sep.gjk_calls,
        gjk_iterations: sep.gjk_iterations,
        blended_pairs: blended,
    };
    if !(is_finite(&out) && next.prev_d_rate.is_finite() && next.ddf.is_finite()) {
        return Err(Error::Overflow);
    }
    data.impedance = next;
    Ok(out)
}

/// Width (m) of the blend between pairs that are about equally close.
///
/// The paper's law acts at the single closest pair. Where two pairs are about equally close (a
/// link's end next to its neighbour's, as at the elbow) the closest one changes from sample to
/// sample, and with it `ḋ`, the normal and the Jacobians; the damper and inertia terms, which
/// grow like `1/d²`, turn each change into a force step of hundreds of newtons, and the arms
/// chatter along the tie (scenario A at 18 mm: F swinging between 120 and 500 N every few
/// samples for as long as the arms stay there). So every pair within [`BLEND_REACH`] of the
/// minimum takes a share `exp(−(d_k − d_min)/BLEND_WIDTH)` (normalised) of the force and of
/// `ḋ`: the softmin's gradient, continuous in the configuration. An isolated closest pair —
/// every other pair more than `BLEND_REACH` further away — gets all of it, the paper's law.
pub const BLEND_WIDTH: f64 = 1e-3;

/// Pairs further than this from the minimum (m) take no share: their weight would be below
/// `exp(−12)` ≈ 6e-6.
pub const BLEND_REACH: f64 = 12.0 * BLEND_WIDTH;

fn is_finite(o: &Output) -> bool {
    let r = &o.repulsion;
    o.dtau1
        .iter()
        .chain(&o.dtau2)
        .chain(&o.p1)
        .chain(&o.p2)
        .chain(&o.normal)
        .chain(&[o.distance, o.distance_rate, o.penetration_depth])
        .chain(&[r.z, r.f, r.df, r.ddf, r.d_accel, r.force])
        .all(|x| x.is_finite())
}

/// The minimum distance for joint angles `q1, q2` only; the impedance state is not touched.
pub fn distance_only(
    model: &Model,
    data: &mut Data,
    q1: &[f64],
    q2: &[f64],
    mode: DistanceMode,
) -> Result<Separation, Error> {
    let q1 = joint_array("q1", q1)?;
    let q2 = joint_array("q2", q2)?;
    Ok(distance::distance(model, data, &q1, &q2, mode))
}
