//! The URDF arm's plant (`ChainPlant` on the UR5 of `cells/ur5_pair.toml`) against physics it
//! must obey, with references computed independently of the Newton–Euler recursion: energy from
//! the mass matrix and the links' centres of mass, gravity torque from the potential's numerical
//! gradient.

use dual_arm_guard::robot::chain::{Chain, ChainFrames, Pose};
use dual_arm_guard::Vec3;
use dual_arm_guard_harness::plant::{ChainPlant, Plant, Rk4, GRAVITY};
use std::path::PathBuf;

fn ur5() -> (Chain, Pose) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cells/ur5_pair.toml");
    let spec = dual_arm_guard::cell::load(&path).unwrap();
    let arm = &spec.arms[1];
    // Arm 2: based away from the origin and turned, so that the base pose is exercised.
    (arm.chain.clone(), arm.base)
}

/// A pose away from singularities and symmetric configurations.
const Q0: [f64; 6] = [0.3, -1.2, 1.1, -1.4, -1.3, 0.4];

/// `V(q) = −Σ m gᵀ c` over the links' centres of mass in the world.
fn potential(chain: &Chain, base: &Pose, q: &[f64], g: &Vec3) -> f64 {
    let mut f = ChainFrames::new(chain);
    chain.forward_kinematics(base, q, &mut f);
    chain
        .links
        .iter()
        .zip(&f.pose)
        .filter_map(|(l, p)| l.inertial.map(|i| -i.mass * g.dot(&p.apply(&i.com))))
        .sum()
}

/// `½ q̇ᵀ M(q) q̇`.
fn kinetic(plant: &mut ChainPlant, q: &[f64], dq: &[f64]) -> f64 {
    let m = plant.mass_matrix(q).unwrap();
    let n = dq.len();
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            e += 0.5 * dq[i] * m[i * n + j] * dq[j];
        }
    }
    e
}

/// Integrates 1 s at step `h` with zero torque and returns the largest energy drift relative to
/// the initial kinetic energy, and the joint travel summed over the joints.
fn energy_drift(gravity: Vec3, h: f64) -> (f64, f64) {
    let (chain, base) = ur5();
    let mut plant = ChainPlant::new(chain.clone(), base, gravity, &[]).unwrap();
    let mut rk = Rk4::new(6);
    let mut q = Q0.to_vec();
    let mut dq = vec![0.8, -0.6, 1.0, 1.5, -1.2, 2.0];
    let tau = [0.0; 6];
    let energy = |p: &mut ChainPlant, q: &[f64], dq: &[f64]| {
        kinetic(p, q, dq) + potential(&chain, &base, q, &gravity)
    };
    let e0 = energy(&mut plant, &q, &dq);
    let t0 = kinetic(&mut plant, &q, &dq);
    let mut worst: f64 = 0.0;
    let mut travelled: f64 = 0.0;
    for _ in 0..(1.0 / h).round() as usize {
        let before = q.clone();
        rk.step(&mut plant, &mut q, &mut dq, &tau, h).unwrap();
        travelled += before
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>();
        worst = worst.max((energy(&mut plant, &q, &dq) - e0).abs());
    }
    (worst / t0, travelled)
}

/// The drift is RK4's truncation error: small at 1 ms and shrinking with the step's fourth
/// power (a modelling error, a wrong Coriolis term say, would not shrink). Measured: 5e-14
/// without gravity (rounding), 3.3e-7 at 1 ms and 2.1e-8 at 0.5 ms under gravity.
fn check_energy(gravity: Vec3) {
    let (drift, travelled) = energy_drift(gravity, 1e-3);
    let (fine, _) = energy_drift(gravity, 0.5e-3);
    eprintln!("relative energy drift over 1 s: {drift:e} at 1 ms, {fine:e} at 0.5 ms");
    // The arm really moves (radians summed over the joints) while the energy stays put.
    assert!(travelled > 3.0, "moved only {travelled} rad");
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
    // Below 1e-11 the drift is rounding, which does not shrink with the step.
    assert!(
        fine < drift / 10.0 || drift < 1e-11,
        "{drift:e} at 1 ms, {fine:e} at 0.5 ms"
    );
}

#[test]
fn free_motion_without_gravity_conserves_kinetic_energy() {
    check_energy(Vec3::zeros());
}

#[test]
fn free_motion_under_gravity_conserves_kinetic_plus_potential_energy() {
    check_energy(Vec3::from(GRAVITY));
}

#[test]
fn gravity_torque_is_the_gradient_of_the_potential() {
    let (chain, base) = ur5();
    let g = Vec3::from(GRAVITY);
    let mut plant = ChainPlant::new(chain.clone(), base, g, &[]).unwrap();
    let mut tau = [0.0; 6];
    plant.gravity_torque(&Q0, &mut tau).unwrap();
    let h = 1e-6;
    for j in 0..6 {
        let (mut a, mut b) = (Q0, Q0);
        a[j] += h;
        b[j] -= h;
        let grad =
            (potential(&chain, &base, &a, &g) - potential(&chain, &base, &b, &g)) / (2.0 * h);
        assert!(
            (tau[j] - grad).abs() < 1e-6 * (1.0 + grad.abs()),
            "joint {}: g = {} but dV/dq = {grad}",
            j + 1,
            tau[j]
        );
    }
    // The shoulder and elbow carry real load at this pose (so the check is not of zeros).
    assert!(tau[1].abs() > 10.0 && tau[2].abs() > 3.0, "{tau:?}");
}

#[test]
fn gravity_compensation_holds_the_arm_still() {
    let (chain, base) = ur5();
    let mut plant = ChainPlant::new(chain, base, Vec3::from(GRAVITY), &[]).unwrap();
    let mut rk = Rk4::new(6);
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 6]);
    let mut tau = vec![0.0; 6];
    for _ in 0..1000 {
        plant.gravity_torque(&q, &mut tau).unwrap();
        rk.step(&mut plant, &mut q, &mut dq, &tau, 1e-3).unwrap();
    }
    let moved = q
        .iter()
        .zip(&Q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let speed = dq.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(
        moved < 1e-9 && speed < 1e-9,
        "drifted {moved:e} rad, {speed:e} rad/s"
    );
    // Without the compensation the same arm falls: the hold is the torque's doing.
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 6]);
    for _ in 0..100 {
        rk.step(&mut plant, &mut q, &mut dq, &[0.0; 6], 1e-3)
            .unwrap();
    }
    assert!(dq.iter().any(|v| v.abs() > 0.1), "{dq:?}");
}

#[test]
fn viscous_friction_dissipates_energy() {
    let (chain, base) = ur5();
    let mut plant = ChainPlant::new(chain, base, Vec3::zeros(), &[0.5; 6]).unwrap();
    let mut rk = Rk4::new(6);
    let (mut q, mut dq) = (Q0.to_vec(), vec![1.0; 6]);
    let mut last = kinetic(&mut plant, &q, &dq);
    for _ in 0..200 {
        rk.step(&mut plant, &mut q, &mut dq, &[0.0; 6], 1e-3)
            .unwrap();
        let e = kinetic(&mut plant, &q, &dq);
        assert!(e < last, "kinetic energy rose from {last} to {e}");
        last = e;
    }
}

#[test]
fn bad_sizes_are_errors_not_panics() {
    let (chain, base) = ur5();
    assert!(ChainPlant::new(chain.clone(), base, Vec3::zeros(), &[0.1; 5]).is_err());
    assert!(ChainPlant::new(chain.clone(), base, Vec3::zeros(), &[-1.0; 6]).is_err());
    let mut plant = ChainPlant::new(chain, base, Vec3::zeros(), &[]).unwrap();
    let mut ddq = [0.0; 6];
    assert!(plant
        .acceleration(&[0.0; 5], &[0.0; 6], &[0.0; 6], &mut ddq)
        .is_err());
    assert!(plant
        .acceleration(&[0.0; 6], &[0.0; 6], &[0.0; 7], &mut ddq)
        .is_err());
    let mut rk = Rk4::new(6);
    assert!(rk
        .step(&mut plant, &mut [0.0; 5], &mut [0.0; 6], &[0.0; 6], 1e-3)
        .is_err());
}
