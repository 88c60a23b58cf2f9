//! The closed loop: both arms' rigid-body dynamics, the tracking controller and the guard.
//!
//! * **Plant.** `M(q) q̈ = τ − C(q, q̇) q̇ − g(q) [+ f(q̇)]` for each arm
//!   ([`forward_dynamics`]), integrated with classical fourth-order Runge–Kutta at the
//!   scenario's fixed step `dt` (1 ms in the paper's runs). The applied torque is held constant
//!   over each step, so RK4 integrates the plant exactly as a zero-order-hold drive sees it.
//! * **Controller.** [`controller::command`] at every step (1 kHz).
//! * **Guard.** Sampled every `comm_step` (a whole number of steps) with the state at the start
//!   of that step; its `Δτ` is held until the next sample (zero-order hold), and
//!   `τ = τ_cmd + Δτ` (eq. 26) when the scenario applies it. Both arms receive their `Δτ`: the
//!   still arm yields too.
//! * **Monitor.** Independently of the guard, the exact distance is measured at every step with
//!   the library's distance query, so that runs with a slow communication step are judged on
//!   the true distance and not on what the guard last saw.

use crate::controller;
use crate::scenario::Scenario;
use crate::{GuardBackend, GuardSample};
use dual_arm_guard::guard::{self, Data, DistanceMode, Model};
use dual_arm_guard::robot::dynamics::{forward_dynamics, DynOptions};
use dual_arm_guard::robot::puma560::{limit_violations, DOF};
use std::time::Instant;

/// One integration step's record, at its start time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Record {
    /// Time (s).
    pub t: f64,
    /// Joint angles of arms 1 and 2 (rad).
    pub q: [[f64; DOF]; 2],
    /// Joint velocities (rad/s).
    pub dq: [[f64; DOF]; 2],
    /// Planned joint angles (rad).
    pub qd: [[f64; DOF]; 2],
    /// Commanded torques `τ_cmd` (N·m).
    pub tau_cmd: [[f64; DOF]; 2],
    /// The guard's last output (held between samples), whether or not it is applied.
    pub guard: GuardSample,
    /// Whether the guard was sampled at this step (with this step's `q`, `dq`).
    pub sampled: bool,
    /// The monitor's exact distance at this step (m).
    pub d_true: f64,
    /// The monitor's contact flag.
    pub contact: bool,
    /// The monitor's closest links `(arm 1, arm 2)`.
    pub links: (u8, u8),
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The run's parameters.
    pub scenario: Scenario,
    /// One record per integration step.
    pub records: Vec<Record>,
    /// Wall-clock time of every guard call (s).
    pub guard_times: Vec<f64>,
    /// Joints that went beyond their limits at any step, bit `i` for joint `i + 1`, per arm.
    pub limit_mask: [u8; 2],
}

/// Runs `sc` with `backend` in the loop.
pub fn run(sc: &Scenario, backend: &mut dyn GuardBackend) -> Result<Trace, String> {
    let opts = DynOptions {
        gravity: true,
        friction: sc.friction,
    };
    let monitor_model = Model::new(sc.guard_config()).map_err(|e| e.to_string())?;
    let mut monitor = Data::new(&monitor_model);
    let n = sc.steps();
    let every = sc.steps_per_sample();
    let guard_dt = every as f64 * sc.dt;

    let mut q = sc.q0;
    let mut dq = [[0.0; DOF]; 2];
    let mut held = GuardSample::default();
    let mut records = Vec::with_capacity(n + 1);
    let mut guard_times = Vec::with_capacity(n / every + 1);
    let mut limit_mask = [0u8; 2];

    for k in 0..=n {
        let t = k as f64 * sc.dt;
        let sampled = k % every == 0;
        if sampled {
            let start = Instant::now();
            held = backend.step(t, guard_dt, &q[0], &dq[0], &q[1], &dq[1])?;
            guard_times.push(start.elapsed().as_secs_f64());
        }
        let sep = guard::distance_only(
            &monitor_model,
            &mut monitor,
            &q[0],
            &q[1],
            DistanceMode::Hierarchical,
        )
        .map_err(|e| e.to_string())?;
        let [qd, dqd, _] = sc.plan(t);
        let tau_cmd: [[f64; DOF]; 2] = std::array::from_fn(|a| {
            controller::command(&sc.controller, &q[a], &dq[a], &qd[a], &dqd[a])
        });
        for (m, qa) in limit_mask.iter_mut().zip(&q) {
            *m |= limit_violations(qa);
        }
        records.push(Record {
            t,
            q,
            dq,
            qd,
            tau_cmd,
            guard: held,
            sampled,
            d_true: sep.distance,
            contact: sep.collision,
            links: (sep.link1, sep.link2),
        });
        if k == n {
            break;
        }
        let dtau = [held.dtau1, held.dtau2];
        for a in 0..2 {
            let tau: [f64; DOF] = std::array::from_fn(|i| {
                tau_cmd[a][i] + if sc.guard.apply { dtau[a][i] } else { 0.0 }
            });
            let (qn, dqn) = rk4(&q[a], &dq[a], &tau, sc.dt, &opts)?;
            q[a] = qn;
            dq[a] = dqn;
        }
    }
    Ok(Trace {
        scenario: sc.clone(),
        records,
        guard_times,
        limit_mask,
    })
}

/// One RK4 step of `q̈ = FD(q, q̇, τ)` with `τ` held.
fn rk4(
    q: &[f64; DOF],
    dq: &[f64; DOF],
    tau: &[f64; DOF],
    h: f64,
    opts: &DynOptions,
) -> Result<([f64; DOF], [f64; DOF]), String> {
    let acc = |q: &[f64; DOF], dq: &[f64; DOF]| {
        forward_dynamics(q, dq, tau, opts).map_err(|e| e.to_string())
    };
    let add = |x: &[f64; DOF], v: &[f64; DOF], s: f64| -> [f64; DOF] {
        std::array::from_fn(|i| x[i] + s * v[i])
    };
    let k1v = *dq;
    let k1a = acc(q, dq)?;
    let k2v = add(dq, &k1a, h / 2.0);
    let k2a = acc(&add(q, &k1v, h / 2.0), &k2v)?;
    let k3v = add(dq, &k2a, h / 2.0);
    let k3a = acc(&add(q, &k2v, h / 2.0), &k3v)?;
    let k4v = add(dq, &k3a, h);
    let k4a = acc(&add(q, &k3v, h), &k4v)?;
    let qn =
        std::array::from_fn(|i| q[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]));
    let dqn =
        std::array::from_fn(|i| dq[i] + h / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]));
    Ok((qn, dqn))
}
