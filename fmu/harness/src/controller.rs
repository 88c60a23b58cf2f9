//! The joint-space tracking controller that produces `τ_cmd` from the plan (eq. 26's first
//! term): PD on the tracking error with velocity feed-forward, plus gravity compensation,
//!
//! `τ_cmd = g(q) + Kp (q_d − q) + Kd (q̇_d − q̇)`,
//!
//! sampled every integration step and held over it (a 1 kHz digital controller). It is chosen
//! over computed torque because the guard's `Δτ` then meets a known, per-joint stiffness `Kp`:
//! the deflection a repulsion can cause is `Δτ / Kp`, independent of the arm's pose, which is
//! what makes the guard's gains comparable between runs. Gravity is compensated exactly (the
//! model is the plant's), so a still arm holds its pose with zero error and any deflection is
//! the guard's doing.

use crate::scenario::ControllerGains;
use dual_arm_guard::robot::dynamics::gravity_torque;
use dual_arm_guard::robot::puma560::DOF;

/// `τ_cmd` for state `(q, dq)` and planned `(qd, dqd)`.
pub fn command(
    gains: &ControllerGains,
    q: &[f64; DOF],
    dq: &[f64; DOF],
    qd: &[f64; DOF],
    dqd: &[f64; DOF],
) -> [f64; DOF] {
    let g = gravity_torque(q);
    std::array::from_fn(|i| g[i] + gains.kp[i] * (qd[i] - q[i]) + gains.kd[i] * (dqd[i] - dq[i]))
}
