//! Rigid-body dynamics of a general `Chain`, against independent references: the PUMA 560's own
//! standard-DH dynamics (built here as a `Chain` by hand), kinetic and potential energy from
//! finite-difference link motion on random trees with prismatic and mimic joints, the
//! Lagrangian form of the velocity terms, a dense inverse, and a counting allocator.

mod common;

use common::Rng;
use dual_arm_guard::robot::chain::{
    Chain, ChainFrames, ChainLink, Inertial, JointKind, Motion, Pose,
};
use dual_arm_guard::robot::chain_dynamics::{
    effective_mass_scratch_len, forward_dynamics, inverse_dynamics, inverse_effective_mass,
    mass_matrix, DynamicsError, DynamicsWorkspace, MassFactor,
};
use dual_arm_guard::robot::dynamics::{self, DynOptions, COM, GEAR, INERTIA, JM, MASS};
use dual_arm_guard::robot::puma560::{self, BasePose, DH, DOF};
use dual_arm_guard::{Mat3, Vec3};
use nalgebra::{DMatrix, DVector};
use std::cell::Cell;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCATIONS, ARMED};

const GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.81);

// ---------------------------------------------------------------------------------------------
// Chains

fn link(
    name: String,
    parent: Option<usize>,
    origin: Pose,
    motion: Option<Motion>,
    inertial: Option<Inertial>,
) -> ChainLink {
    ChainLink {
        name,
        parent,
        origin,
        motion,
        inertial,
    }
}

/// The PUMA's standard-DH table as a chain: per row, a joint link turning about z (frame i−1's
/// z axis) and a fixed child at `Tz(d) Tx(a) Rx(α)` that is DH frame i and carries link i's
/// inertial. PUMA frame i is chain link 2i.
fn puma_chain() -> Chain {
    let mut links = vec![link("base".into(), None, Pose::IDENTITY, None, None)];
    for (i, row) in DH.iter().enumerate() {
        let parent = links.len() - 1;
        links.push(link(
            format!("joint{}", i + 1),
            Some(parent),
            Pose::IDENTITY,
            Some(Motion {
                kind: JointKind::Revolute,
                axis: Vec3::z(),
                input: i,
                multiplier: 1.0,
                offset: row.offset,
            }),
            None,
        ));
        let (sa, ca) = row.alpha.sin_cos();
        let origin = Pose {
            rot: Mat3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca),
            trans: Vec3::new(row.a, 0.0, row.d),
        };
        links.push(link(
            format!("link{}", i + 1),
            Some(parent + 1),
            origin,
            None,
            Some(Inertial {
                mass: MASS[i],
                com: Vec3::from(COM[i]),
                inertia: Mat3::from_diagonal(&Vec3::from(INERTIA[i])),
            }),
        ));
    }
    Chain {
        links,
        joint_names: (1..=DOF).map(|i| format!("joint{i}")).collect(),
        q_min: puma560::Q_MIN.to_vec(),
        q_max: puma560::Q_MAX.to_vec(),
    }
}

fn base_pose(b: &BasePose) -> Pose {
    Pose {
        rot: b.rotation(),
        trans: b.origin(),
    }
}

fn random_pose(rng: &mut Rng, reach: f64) -> Pose {
    Pose {
        rot: *rng.rotation().matrix(),
        trans: rng.vec(reach),
    }
}

/// Mass properties of a random solid: principal moments from positive second moments, so they
/// obey the triangle inequality, turned by a random rotation.
fn random_inertial(rng: &mut Rng) -> Inertial {
    let s = Vec3::new(
        rng.range(0.002, 0.03),
        rng.range(0.002, 0.03),
        rng.range(0.002, 0.03),
    );
    let mass = rng.range(0.3, 3.0);
    let principal = Vec3::new(s.y + s.z, s.x + s.z, s.x + s.y) * mass;
    let r = *rng.rotation().matrix();
    Inertial {
        mass,
        com: rng.vec(0.2),
        inertia: r * Mat3::from_diagonal(&principal) * r.transpose(),
    }
}

fn random_motion(rng: &mut Rng, input: usize, mimic: bool) -> Motion {
    let kind = if rng.unit() < 0.3 {
        JointKind::Prismatic
    } else {
        JointKind::Revolute
    };
    let (multiplier, offset) = if mimic {
        let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        (sign * rng.range(0.3, 2.0), rng.range(-0.5, 0.5))
    } else {
        (1.0, 0.0)
    };
    Motion {
        kind,
        axis: rng.direction(),
        input,
        multiplier,
        offset,
    }
}

/// A random tree of 6 to 8 links: link 0 the root (with an inertial; fixed, or sometimes a
/// mimic), links 1..=n each driven by their own input, the rest fixed or mimicking a random
/// input. Every moving link has mass, so `M` is positive definite; some fixed links have none.
fn random_chain(rng: &mut Rng) -> Chain {
    let count = 6 + (rng.next_u64() % 3) as usize;
    let dof = 3 + (rng.next_u64() % 2) as usize;
    // The root may move too (a mimic of some input): forward kinematics allows it, and it is
    // the one link whose motion is relative to the base itself.
    let root_motion = (rng.unit() < 0.4).then(|| {
        let input = (rng.next_u64() % dof as u64) as usize;
        random_motion(rng, input, true)
    });
    let mut links = vec![link(
        "root".into(),
        None,
        random_pose(rng, 0.3),
        root_motion,
        Some(random_inertial(rng)),
    )];
    let mut mimics = 0;
    for k in 1..count {
        let parent = (rng.next_u64() % k as u64) as usize;
        let origin = random_pose(rng, 0.4);
        let (motion, inertial) = if k <= dof {
            (
                Some(random_motion(rng, k - 1, false)),
                Some(random_inertial(rng)),
            )
        } else if rng.unit() < 0.7 || mimics == 0 {
            mimics += 1;
            let input = (rng.next_u64() % dof as u64) as usize;
            (
                Some(random_motion(rng, input, true)),
                Some(random_inertial(rng)),
            )
        } else {
            let inertial = (rng.unit() < 0.5).then(|| random_inertial(rng));
            (None, inertial)
        };
        links.push(link(
            format!("l{k}"),
            Some(parent),
            origin,
            motion,
            inertial,
        ));
    }
    Chain {
        links,
        joint_names: (0..dof).map(|i| format!("j{i}")).collect(),
        q_min: vec![f64::NEG_INFINITY; dof],
        q_max: vec![f64::INFINITY; dof],
    }
}

fn random_vec(rng: &mut Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.range(-scale, scale)).collect()
}

// ---------------------------------------------------------------------------------------------
// References and wrappers

fn frames_at(chain: &Chain, base: &Pose, q: &[f64]) -> ChainFrames {
    let mut f = ChainFrames::new(chain);
    chain.forward_kinematics(base, q, &mut f);
    f
}

fn mass_at(chain: &Chain, base: &Pose, q: &[f64]) -> DMatrix<f64> {
    let n = chain.dof();
    let mut m = vec![0.0; n * n];
    mass_matrix(chain, &frames_at(chain, base, q), &mut m).unwrap();
    DMatrix::from_row_slice(n, n, &m)
}

fn rnea(chain: &Chain, base: &Pose, q: &[f64], dq: &[f64], ddq: &[f64], g: &Vec3) -> Vec<f64> {
    let mut ws = DynamicsWorkspace::new(chain);
    let mut tau = vec![0.0; chain.dof()];
    inverse_dynamics(chain, base, q, dq, ddq, g, &mut tau, &mut ws).unwrap();
    tau
}

/// `½ Σ m v_c² + ωᵀ I ω` with each link's velocities from central differences of forward
/// kinematics along `dq` (nothing of the Jacobians or the recursion).
fn kinetic_energy_fd(chain: &Chain, base: &Pose, q: &[f64], dq: &[f64]) -> f64 {
    let h = 1e-5;
    let qp: Vec<f64> = q.iter().zip(dq).map(|(a, b)| a + h * b).collect();
    let qm: Vec<f64> = q.iter().zip(dq).map(|(a, b)| a - h * b).collect();
    let (f0, fp, fm) = (
        frames_at(chain, base, q),
        frames_at(chain, base, &qp),
        frames_at(chain, base, &qm),
    );
    let mut e = 0.0;
    for (k, l) in chain.links.iter().enumerate() {
        let Some(i) = &l.inertial else { continue };
        let v = (fp.pose[k].apply(&i.com) - fm.pose[k].apply(&i.com)) / (2.0 * h);
        // The skew part of R₊ R₋ᵀ = exp(2h [ω]) is sin(2h|ω|) ω/|ω|: well conditioned, unlike an
        // angle taken from the trace, and within 1e-10 of 2h ω at this step.
        let turn = fp.pose[k].rot * fm.pose[k].rot.transpose();
        let skew = (turn - turn.transpose()) * 0.5;
        let w = Vec3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]) / (2.0 * h);
        let r = f0.pose[k].rot;
        let inertia = r * i.inertia * r.transpose();
        e += 0.5 * i.mass * v.norm_squared() + 0.5 * w.dot(&(inertia * w));
    }
    e
}

/// `V(q) = −Σ m g · c` from forward kinematics alone.
fn potential_energy(chain: &Chain, base: &Pose, q: &[f64], g: &Vec3) -> f64 {
    let f = frames_at(chain, base, q);
    chain
        .links
        .iter()
        .enumerate()
        .filter_map(|(k, l)| {
            l.inertial
                .map(|i| -i.mass * g.dot(&f.pose[k].apply(&i.com)))
        })
        .sum()
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let scale = want.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
    for (k, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= tol * scale,
            "{what}[{k}]: {a} vs {b} (tolerance {tol} × {scale})\n got  {got:?}\n want {want:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 1. PUMA 560

#[test]
fn puma_as_chain_matches_dh_kinematics_mass_matrix_and_rne() {
    let chain = puma_chain();
    let mut rng = Rng(560);
    let mut ws = DynamicsWorkspace::new(&chain);
    let mut m = vec![0.0; DOF * DOF];
    let mut tau = vec![0.0; DOF];
    let with_gravity = DynOptions {
        gravity: true,
        friction: false,
    };
    for sample in 0..200 {
        let b = BasePose::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-0.5, 0.5),
            rng.range(-3.0, 3.0),
        );
        let base = base_pose(&b);
        let q = rng.config();
        let dq = rng.joints(2.0);
        let ddq = rng.joints(5.0);

        let reference = puma560::frames(&b, &q);
        let frames = frames_at(&chain, &base, &q);
        for i in 0..=DOF {
            let p = &frames.pose[2 * i];
            assert!(
                (p.rot - reference.rot[i]).amax() < 1e-12
                    && (p.trans - reference.origin[i]).amax() < 1e-12,
                "sample {sample}: frame {i}"
            );
        }

        // The PUMA's M carries the reflected motor inertia on its diagonal; a chain has none.
        let mut want = dynamics::mass_matrix_from_frames(&reference);
        for j in 0..DOF {
            want[(j, j)] -= JM[j] * GEAR[j] * GEAR[j];
        }
        mass_matrix(&chain, &frames, &mut m).unwrap();
        let want_rows: Vec<f64> = (0..DOF * DOF).map(|k| want[(k / DOF, k % DOF)]).collect();
        assert_close("puma M", &m, &want_rows, 1e-10);

        // rne's upward base acceleration is the chain's world gravity (0, 0, −9.81) for an
        // upright base of any yaw.
        let mut want = dynamics::rne(&q, &dq, &ddq, &with_gravity);
        for j in 0..DOF {
            want[j] -= JM[j] * GEAR[j] * GEAR[j] * ddq[j];
        }
        inverse_dynamics(&chain, &base, &q, &dq, &ddq, &GRAVITY, &mut tau, &mut ws).unwrap();
        assert!(
            tau.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-9),
            "sample {sample}: {tau:?} vs {want:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Random trees with prismatic and mimic joints

#[test]
fn mass_matrix_is_spd_and_is_the_kinetic_energy_of_finite_difference_link_motion() {
    let mut rng = Rng(7);
    for trial in 0..40 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let m = mass_at(&chain, &base, &q);
        assert_eq!(m, m.transpose(), "trial {trial}: M not symmetric");
        let eig = m.clone().symmetric_eigenvalues();
        assert!(
            eig.min() > 1e-9 * eig.max(),
            "trial {trial}: eigenvalues {eig}"
        );

        // Polarisation: T(e_i + e_j) − T(e_i) − T(e_j) = M_ij, T(e_i) = ½ M_ii.
        let unit = |i: usize| -> Vec<f64> { (0..n).map(|k| f64::from(u8::from(k == i))).collect() };
        let t: Vec<f64> = (0..n)
            .map(|i| kinetic_energy_fd(&chain, &base, &q, &unit(i)))
            .collect();
        let mut reference = DMatrix::zeros(n, n);
        for i in 0..n {
            reference[(i, i)] = 2.0 * t[i];
            for j in 0..i {
                let both: Vec<f64> = (0..n)
                    .map(|k| f64::from(u8::from(k == i || k == j)))
                    .collect();
                let tij = kinetic_energy_fd(&chain, &base, &q, &both);
                reference[(i, j)] = tij - t[i] - t[j];
                reference[(j, i)] = reference[(i, j)];
            }
        }
        let err = (&m - &reference).amax();
        assert!(
            err < 1e-7 * (1.0 + m.amax()),
            "trial {trial}: M\n{m}\nvs kinetic energy\n{reference}"
        );

        // And at a random velocity, ½ q̇ᵀ M q̇ directly.
        let dq = random_vec(&mut rng, n, 2.0);
        let v = DVector::from_vec(dq.clone());
        let t_m = 0.5 * v.dot(&(&m * &v));
        let t_fd = kinetic_energy_fd(&chain, &base, &q, &dq);
        assert!(
            (t_m - t_fd).abs() < 1e-7 * (1.0 + t_fd),
            "trial {trial}: {t_m} vs {t_fd}"
        );
    }
}

#[test]
fn gravity_torque_is_the_potential_energy_gradient() {
    let mut rng = Rng(11);
    let g = Vec3::new(0.3, -0.5, -9.81);
    for trial in 0..40 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let zero = vec![0.0; n];
        let tau = rnea(&chain, &base, &q, &zero, &zero, &g);
        let h = 1e-6;
        let grad: Vec<f64> = (0..n)
            .map(|i| {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                (potential_energy(&chain, &base, &qp, &g)
                    - potential_energy(&chain, &base, &qm, &g))
                    / (2.0 * h)
            })
            .collect();
        assert_close(&format!("trial {trial}: g(q)"), &tau, &grad, 1e-7);
    }
}

#[test]
fn velocity_terms_follow_from_the_mass_matrix_by_lagrange() {
    // C(q, q̇) q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, with M already checked against kinetic energy.
    let mut rng = Rng(13);
    for trial in 0..40 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let dq = random_vec(&mut rng, n, 2.0);
        let zero = vec![0.0; n];
        let tau = rnea(&chain, &base, &q, &dq, &zero, &Vec3::zeros());

        let h = 1e-6;
        let shifted = |dir: &[f64], s: f64| -> Vec<f64> {
            q.iter().zip(dir).map(|(a, b)| a + s * b).collect()
        };
        let v = DVector::from_vec(dq.clone());
        let m_dot = (mass_at(&chain, &base, &shifted(&dq, h))
            - mass_at(&chain, &base, &shifted(&dq, -h)))
            / (2.0 * h);
        let first = &m_dot * &v;
        let want: Vec<f64> = (0..n)
            .map(|i| {
                let e: Vec<f64> = (0..n).map(|k| f64::from(u8::from(k == i))).collect();
                let tp = v.dot(&(mass_at(&chain, &base, &shifted(&e, h)) * &v));
                let tm = v.dot(&(mass_at(&chain, &base, &shifted(&e, -h)) * &v));
                first[i] - 0.25 * (tp - tm) / h
            })
            .collect();
        assert_close(&format!("trial {trial}: C q̇"), &tau, &want, 1e-6);
    }
}

#[test]
fn newton_euler_acceleration_part_is_the_mass_matrix() {
    let mut rng = Rng(17);
    for trial in 0..40 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let dq = random_vec(&mut rng, n, 2.0);
        let ddq = random_vec(&mut rng, n, 4.0);
        let zero = vec![0.0; n];
        let full = rnea(&chain, &base, &q, &dq, &ddq, &GRAVITY);
        let bias = rnea(&chain, &base, &q, &dq, &zero, &GRAVITY);
        let m = mass_at(&chain, &base, &q);
        let want = &m * DVector::from_vec(ddq.clone());
        let got: Vec<f64> = full.iter().zip(&bias).map(|(a, b)| a - b).collect();
        assert_close(&format!("trial {trial}: M q̈"), &got, want.as_slice(), 1e-11);
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut rng = Rng(19);
    for trial in 0..60 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let dq = random_vec(&mut rng, n, 2.0);
        let ddq = random_vec(&mut rng, n, 4.0);
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut tau = vec![0.0; n];
        inverse_dynamics(&chain, &base, &q, &dq, &ddq, &GRAVITY, &mut tau, &mut ws).unwrap();
        let mut back = vec![0.0; n];
        forward_dynamics(&chain, &base, &q, &dq, &tau, &GRAVITY, &mut back, &mut ws).unwrap();
        assert_close(&format!("trial {trial}: q̈"), &back, &ddq, 1e-9);
    }
    // The PUMA chain too, whose M (without motor inertia) is much worse conditioned.
    let chain = puma_chain();
    let mut ws = DynamicsWorkspace::new(&chain);
    for trial in 0..60 {
        let base = base_pose(&BasePose::ARM2);
        let q = rng.config();
        let dq = rng.joints(2.0);
        let ddq = rng.joints(4.0);
        let mut tau = vec![0.0; DOF];
        inverse_dynamics(&chain, &base, &q, &dq, &ddq, &GRAVITY, &mut tau, &mut ws).unwrap();
        let mut back = vec![0.0; DOF];
        forward_dynamics(&chain, &base, &q, &dq, &tau, &GRAVITY, &mut back, &mut ws).unwrap();
        assert_close(&format!("puma trial {trial}: q̈"), &back, &ddq, 1e-9);
    }
}

#[test]
fn inverse_effective_mass_matches_a_dense_inverse() {
    let mut rng = Rng(23);
    for trial in 0..60 {
        let chain = random_chain(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let frames = frames_at(&chain, &base, &q);
        let w = random_vec(&mut rng, n, 1.0);
        let mut scratch = vec![0.0; effective_mass_scratch_len(&chain)];
        let got = inverse_effective_mass(&chain, &frames, &w, &mut scratch).unwrap();
        let m = mass_at(&chain, &base, &q);
        let inverse = m.try_inverse().unwrap();
        let wv = DVector::from_vec(w.clone());
        let want = wv.dot(&(&inverse * &wv));
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "trial {trial}: {got} vs {want}"
        );

        // One factor, several queries: the same answers, and M⁻¹ b.
        let mut factor = MassFactor::new(&chain);
        assert_eq!(factor.factor(&chain, &frames), Ok(true));
        assert!(factor.is_positive_definite());
        assert_eq!(factor.inverse_effective_mass(&w), Ok(got));
        for _ in 0..4 {
            let w = random_vec(&mut rng, n, 1.0);
            let wv = DVector::from_vec(w.clone());
            let want = wv.dot(&(&inverse * &wv));
            let got = factor.inverse_effective_mass(&w).unwrap();
            assert!((got - want).abs() <= 1e-9 * want.abs(), "trial {trial}");
            let mut b = w.clone();
            factor.solve(&mut b).unwrap();
            assert_close(
                &format!("trial {trial}: M⁻¹ b"),
                &b,
                (&inverse * &wv).as_slice(),
                1e-9,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Degenerate chains and bad input

/// A random chain plus a last input that only moves a link without inertial.
fn chain_with_massless_joint(rng: &mut Rng) -> Chain {
    let mut chain = random_chain(rng);
    let input = chain.dof();
    let parent = chain.links.len() - 1;
    chain.links.push(link(
        "massless".into(),
        Some(parent),
        random_pose(rng, 0.3),
        Some(random_motion(rng, input, false)),
        None,
    ));
    chain.joint_names.push("free".into());
    chain.q_min.push(f64::NEG_INFINITY);
    chain.q_max.push(f64::INFINITY);
    chain
}

#[test]
fn a_joint_that_moves_no_mass_makes_the_point_infinitely_mobile() {
    let mut rng = Rng(29);
    for trial in 0..20 {
        let mut chain = chain_with_massless_joint(&mut rng);
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let q = random_vec(&mut rng, n, 3.0);
        let dq = random_vec(&mut rng, n, 1.0);
        let w = random_vec(&mut rng, n, 1.0);
        let mut scratch = vec![0.0; effective_mass_scratch_len(&chain)];
        let frames = frames_at(&chain, &base, &q);
        let got = inverse_effective_mass(&chain, &frames, &w, &mut scratch).unwrap();
        assert_eq!(got, f64::INFINITY, "trial {trial}");
        let mut factor = MassFactor::new(&chain);
        assert_eq!(factor.factor(&chain, &frames), Ok(false));
        assert_eq!(factor.inverse_effective_mass(&w), Ok(f64::INFINITY));
        let mut b = w.clone();
        assert_eq!(
            factor.solve(&mut b),
            Err(DynamicsError::NotPositiveDefinite)
        );
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut ddq = vec![0.0; n];
        let tau = vec![0.0; n];
        assert_eq!(
            forward_dynamics(&chain, &base, &q, &dq, &tau, &GRAVITY, &mut ddq, &mut ws),
            Err(DynamicsError::NotPositiveDefinite),
            "trial {trial}"
        );

        // No inertia anywhere: the same answers.
        for l in &mut chain.links {
            l.inertial = None;
        }
        let got = inverse_effective_mass(&chain, &frames, &w, &mut scratch).unwrap();
        assert_eq!(got, f64::INFINITY, "trial {trial}, no inertia");
        assert_eq!(
            forward_dynamics(&chain, &base, &q, &dq, &tau, &GRAVITY, &mut ddq, &mut ws),
            Err(DynamicsError::NotPositiveDefinite),
        );
        // ...and nothing to hold either.
        assert_eq!(rnea(&chain, &base, &q, &dq, &dq, &GRAVITY), vec![0.0; n]);
    }
}

#[test]
fn bad_input_is_reported_not_panicked_on() {
    let mut rng = Rng(31);
    let chain = random_chain(&mut rng);
    let n = chain.dof();
    let base = Pose::IDENTITY;
    let q = vec![0.1; n];
    let frames = frames_at(&chain, &base, &q);
    let mut ws = DynamicsWorkspace::new(&chain);
    let mut tau = vec![0.0; n];
    let mut m = vec![0.0; n * n];
    let mut scratch = vec![0.0; effective_mass_scratch_len(&chain)];

    assert!(matches!(
        mass_matrix(&chain, &frames, &mut m[1..]),
        Err(DynamicsError::Length {
            what: "mass matrix",
            ..
        })
    ));
    assert!(matches!(
        inverse_effective_mass(&chain, &frames, &q[1..], &mut scratch),
        Err(DynamicsError::Length { what: "w", .. })
    ));
    assert!(matches!(
        inverse_effective_mass(&chain, &frames, &q, &mut scratch[1..]),
        Err(DynamicsError::Length {
            what: "scratch",
            ..
        })
    ));
    let mut bad_w = q.clone();
    bad_w[0] = f64::NAN;
    assert_eq!(
        inverse_effective_mass(&chain, &frames, &bad_w, &mut scratch),
        Err(DynamicsError::NonFinite { what: "w" })
    );
    assert!(matches!(
        inverse_dynamics(&chain, &base, &q, &q[1..], &q, &GRAVITY, &mut tau, &mut ws),
        Err(DynamicsError::Length { what: "dq", .. })
    ));
    assert!(matches!(
        forward_dynamics(&chain, &base, &q, &q, &q, &GRAVITY, &mut tau[1..], &mut ws),
        Err(DynamicsError::Length { what: "ddq", .. })
    ));

    // A workspace or frames of another chain.
    let other = puma_chain();
    let mut other_ws = DynamicsWorkspace::new(&other);
    assert!(matches!(
        inverse_dynamics(&chain, &base, &q, &q, &q, &GRAVITY, &mut tau, &mut other_ws),
        Err(DynamicsError::Length { .. })
    ));
    let mut other_factor = MassFactor::new(&other);
    assert!(matches!(
        other_factor.factor(&chain, &frames),
        Err(DynamicsError::Length { .. })
    ));
    let mut factor = MassFactor::new(&chain);
    // Not factored yet: nothing is known, so the conservative answer.
    assert_eq!(factor.inverse_effective_mass(&q), Ok(f64::INFINITY));
    assert_eq!(factor.factor(&chain, &frames), Ok(true));
    assert!(matches!(
        factor.inverse_effective_mass(&q[1..]),
        Err(DynamicsError::Length { what: "w", .. })
    ));
    assert!(matches!(
        factor.solve(&mut tau[1..]),
        Err(DynamicsError::Length { what: "b", .. })
    ));
    let other_frames = ChainFrames::new(&other);
    assert!(matches!(
        mass_matrix(&chain, &other_frames, &mut m),
        Err(DynamicsError::Length { .. })
    ));

    // Malformed chains: an input beyond the joints, a parent after its child.
    let mut bad = chain.clone();
    if let Some(mo) = bad.links[1].motion.as_mut() {
        mo.input = n;
    }
    assert_eq!(
        mass_matrix(&bad, &frames, &mut m),
        Err(DynamicsError::BadChain {
            link: 1,
            reason: "motion input is not one of the chain's joints"
        })
    );
    let mut bad = chain.clone();
    bad.links[2].parent = Some(2);
    assert!(matches!(
        inverse_dynamics(&bad, &base, &q, &q, &q, &GRAVITY, &mut tau, &mut ws),
        Err(DynamicsError::BadChain { link: 2, .. })
    ));
    assert!(matches!(
        forward_dynamics(&bad, &base, &q, &q, &q, &GRAVITY, &mut tau, &mut ws),
        Err(DynamicsError::BadChain { link: 2, .. })
    ));

    // A non-finite state cannot be integrated.
    let mut nan_q = q.clone();
    nan_q[0] = f64::NAN;
    assert_eq!(
        forward_dynamics(&chain, &base, &nan_q, &q, &q, &GRAVITY, &mut tau, &mut ws),
        Err(DynamicsError::NotPositiveDefinite)
    );
}

// ---------------------------------------------------------------------------------------------
// 3. No allocation

#[test]
fn dynamics_never_allocate() {
    let mut rng = Rng(37);
    let mut chains: Vec<Chain> = (0..5).map(|_| random_chain(&mut rng)).collect();
    chains.push(puma_chain());
    chains.push(chain_with_massless_joint(&mut rng));
    for chain in &chains {
        let n = chain.dof();
        let base = random_pose(&mut rng, 1.0);
        let mut frames = ChainFrames::new(chain);
        let mut ws = DynamicsWorkspace::new(chain);
        let mut m = vec![0.0; n * n];
        let mut scratch = vec![0.0; effective_mass_scratch_len(chain)];
        let states: Vec<[Vec<f64>; 4]> = (0..50)
            .map(|_| {
                [
                    random_vec(&mut rng, n, 3.0),
                    random_vec(&mut rng, n, 2.0),
                    random_vec(&mut rng, n, 4.0),
                    random_vec(&mut rng, n, 1.0),
                ]
            })
            .collect();
        let mut factor = MassFactor::new(chain);
        let mut b = vec![0.0; n];
        let mut tau = vec![0.0; n];
        let mut ddq = vec![0.0; n];
        let mut sink = 0.0;
        let before = ALLOCATIONS.with(Cell::get);
        ARMED.with(|a| a.set(true));
        for [q, dq, acc, w] in &states {
            chain.forward_kinematics(&base, q, &mut frames);
            let _ = mass_matrix(chain, &frames, &mut m);
            if let Ok(v) = inverse_effective_mass(chain, &frames, w, &mut scratch) {
                sink += v;
            }
            let _ = factor.factor(chain, &frames);
            for _ in 0..3 {
                if let Ok(v) = factor.inverse_effective_mass(w) {
                    sink += v;
                }
            }
            b.copy_from_slice(w);
            let _ = factor.solve(&mut b);
            if let Ok(v) = ws.mass_factor().inverse_effective_mass(w) {
                sink += v;
            }
            let _ = inverse_dynamics(chain, &base, q, dq, acc, &GRAVITY, &mut tau, &mut ws);
            let _ = forward_dynamics(chain, &base, q, dq, &tau, &GRAVITY, &mut ddq, &mut ws);
            // Errors are reported without allocating too.
            let _ = inverse_dynamics(chain, &base, q, &dq[1..], acc, &GRAVITY, &mut tau, &mut ws);
            let _ = inverse_effective_mass(chain, &frames, w, &mut scratch[1..]);
        }
        ARMED.with(|a| a.set(false));
        let after = ALLOCATIONS.with(Cell::get);
        assert_eq!(after - before, 0, "{} allocations", after - before);
        std::hint::black_box(sink);
    }
}
