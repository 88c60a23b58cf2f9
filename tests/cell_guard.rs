//! The general-chain path of the guard against the built-in PUMA 560 path: a cell whose arms
//! are the PUMA 560 written as URDF-style chains, with the same link boxes, must give the same
//! distances, witness points and torque corrections as the DH model (to rounding), and keep
//! the hierarchical ≡ all-pairs property.

mod common;

use common::Rng;
use dual_arm_guard::cell::{ArmSpec, BodyRef, BodySpec, CellSpec, GuardOverrides, ObstacleSpec};
use dual_arm_guard::geometry::shape::Shape;
use dual_arm_guard::guard::{self, Data, DistanceMode, GuardConfig, Model, Owner};
use dual_arm_guard::robot::chain::{Chain, ChainLink, JointKind, Motion, Pose};
use dual_arm_guard::robot::links::PUMA560_LINKS;
use dual_arm_guard::robot::puma560::{BasePose, DH, DOF, Q_MAX, Q_MIN};
use dual_arm_guard::{Mat3, Vec3};

/// The PUMA 560's standard-DH table as a chain: per row a joint link rotating about z, then a
/// fixed link `Tz(d) Tx(a) Rx(α)` that carries DH frame i (chain link 2i).
fn puma_chain() -> Chain {
    let mut links = vec![ChainLink {
        name: "base".into(),
        parent: None,
        origin: Pose::IDENTITY,
        motion: None,
        inertial: None,
    }];
    for (i, row) in DH.iter().enumerate() {
        let parent = links.len() - 1;
        links.push(ChainLink {
            name: format!("joint_frame{}", i + 1),
            parent: Some(parent),
            origin: Pose::IDENTITY,
            motion: Some(Motion {
                kind: JointKind::Revolute,
                axis: Vec3::z(),
                input: i,
                multiplier: 1.0,
                offset: row.offset,
            }),
            inertial: None,
        });
        let (s, c) = row.alpha.sin_cos();
        links.push(ChainLink {
            name: format!("link{}", i + 1),
            parent: Some(links.len() - 1),
            origin: Pose {
                rot: Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
                trans: Vec3::new(row.a, 0.0, row.d),
            },
            motion: None,
            inertial: None,
        });
    }
    Chain {
        links,
        joint_names: (1..=DOF).map(|i| format!("joint{i}")).collect(),
        q_min: Q_MIN.to_vec(),
        q_max: Q_MAX.to_vec(),
    }
}

fn puma_arm(base: &BasePose) -> ArmSpec {
    let bodies = PUMA560_LINKS
        .iter()
        .map(|l| {
            let lo = Vec3::from(l.box_lo);
            let hi = Vec3::from(l.box_hi);
            BodySpec {
                link: 2 * l.frame,
                link_name: format!("link{}", l.frame),
                origin: Pose {
                    rot: Mat3::identity(),
                    trans: (lo + hi) / 2.0,
                },
                shape: Shape::Box {
                    half: (hi - lo) / 2.0,
                },
            }
        })
        .collect();
    ArmSpec {
        chain: puma_chain(),
        base: Pose {
            rot: base.rotation(),
            trans: base.origin(),
        },
        bodies,
    }
}

fn puma_cell() -> CellSpec {
    CellSpec {
        name: "puma_chains".into(),
        arms: [puma_arm(&BasePose::ARM1), puma_arm(&BasePose::ARM2)],
        obstacles: Vec::new(),
        ignore_pairs: Vec::new(),
        guard: GuardOverrides::default(),
        files: Vec::new(),
    }
}

/// The limiter needs inertia the hand-made chains lack, so both models run without it.
fn no_limiter() -> GuardConfig {
    GuardConfig {
        mass_ratio_limit: 0.0,
        ..GuardConfig::default()
    }
}

fn cell_model(config: GuardConfig) -> Model {
    let spec = puma_cell();
    Model::from_cell_with(&spec, config, [spec.arms[0].base, spec.arms[1].base]).unwrap()
}

#[test]
fn the_chain_path_gives_the_dh_path_distances() {
    let (dh, chain) = (Model::new(no_limiter()).unwrap(), cell_model(no_limiter()));
    assert!(!chain.is_puma());
    assert_eq!((chain.dof(0), chain.dof(1)), (6, 6));
    let (mut a, mut b) = (Data::new(&dh), Data::new(&chain));
    let mut rng = Rng(11);
    for _ in 0..2000 {
        let (q1, q2) = (rng.config(), rng.config());
        for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
            let x = guard::distance_only(&dh, &mut a, &q1, &q2, mode).unwrap();
            let y = guard::distance_only(&chain, &mut b, &q1, &q2, mode).unwrap();
            assert!((x.distance - y.distance).abs() < 1e-12, "{x:?}\n{y:?}");
            assert_eq!(x.collision, y.collision);
            if x.distance > 1e-6 {
                assert_eq!((x.body1, x.body2), (y.body1, y.body2));
                assert!((x.p1 - y.p1).norm() < 1e-9 && (x.p2 - y.p2).norm() < 1e-9);
            }
        }
    }
}

#[test]
fn the_chain_path_gives_the_dh_path_torques() {
    let (dh, chain) = (Model::new(no_limiter()).unwrap(), cell_model(no_limiter()));
    let (mut a, mut b) = (Data::new(&dh), Data::new(&chain));
    let mut rng = Rng(12);
    let (mut acting, mut degenerate) = (0, 0);
    for k in 0..3000 {
        // Scenario A's neighbourhood, where the arms come close, and random poses.
        let (q1, q2) = if k % 2 == 0 {
            common::scenario_a(rng.range(0.5, 2.2))
        } else {
            (rng.config(), rng.config())
        };
        let (dq1, dq2) = (rng.joints(1.0), rng.joints(1.0));
        let x = guard::step(&dh, &mut a, 1e-3, &q1, &dq1, &q2, &dq2).unwrap();
        let (mut t1, mut t2) = ([0.0; DOF], [0.0; DOF]);
        let y =
            guard::step_into(&chain, &mut b, 1e-3, &q1, &dq1, &q2, &dq2, &mut t1, &mut t2).unwrap();
        let scale = 1.0 + x.repulsion.force;
        assert!((x.distance - y.distance).abs() < 1e-12);
        assert_eq!(x.collision, y.collision);
        if x.collision {
            // In contact the witness points and normal come from EPA, which rounding in the
            // frames can send to another face of a deep overlap: both paths then push at the
            // cap, along directions that need not agree.
            assert_eq!((x.repulsion.force, y.repulsion.force), (500.0, 500.0));
            continue;
        }
        let same_points = (Vec3::from(x.p1) - Vec3::from(y.p1)).norm() < 1e-9
            && (Vec3::from(x.p2) - Vec3::from(y.p2)).norm() < 1e-9;
        if !same_points {
            // Two box faces or edges parallel: the closest points are not unique and rounding
            // picks others along the feature (issue 15's jump); ḋ differs with them.
            degenerate += 1;
            continue;
        }
        assert!(
            (x.distance_rate - y.distance_rate).abs() < 1e-9,
            "{x:?}\n{y:?}"
        );
        assert!(
            (x.repulsion.force - y.repulsion.force).abs() < 1e-6 * scale,
            "{x:?}\n{y:?}"
        );
        for j in 0..DOF {
            assert!(
                (x.dtau1[j] - t1[j]).abs() < 1e-7 * scale,
                "{j}: {x:?}\n{t1:?}"
            );
            assert!(
                (x.dtau2[j] - t2[j]).abs() < 1e-7 * scale,
                "{j}: {x:?}\n{t2:?}"
            );
            assert_eq!((y.dtau1[j], y.dtau2[j]), (t1[j], t2[j]));
        }
        assert_eq!(x.limit_mask1, y.limit_mask1);
        assert_eq!(x.blended_pairs, y.blended_pairs);
        acting += usize::from(x.repulsion.force > 0.0);
    }
    assert!(acting > 500, "only {acting} samples exercised the force");
    assert!(
        degenerate < 150,
        "{degenerate} samples with non-unique closest points"
    );
}

#[test]
fn step_into_checks_every_length_and_writes_nothing_on_error() {
    let m = cell_model(GuardConfig::default());
    let mut d = Data::new(&m);
    let q = [0.1; DOF];
    let (mut t1, mut t2) = ([7.0; DOF], [7.0; DOF]);
    let short = [0.0; 5];
    for (args, name) in [
        ((&short[..], &q[..], &q[..], &q[..]), "q1"),
        ((&q[..], &short[..], &q[..], &q[..]), "dq1"),
        ((&q[..], &q[..], &short[..], &q[..]), "q2"),
        ((&q[..], &q[..], &q[..], &short[..]), "dq2"),
    ] {
        let e = guard::step_into(
            &m, &mut d, 1e-3, args.0, args.1, args.2, args.3, &mut t1, &mut t2,
        )
        .unwrap_err();
        assert_eq!(
            e,
            guard::Error::WrongLength {
                arg: name,
                expected: 6,
                got: 5
            }
        );
    }
    let e = guard::step_into(&m, &mut d, 1e-3, &q, &q, &q, &q, &mut t1[..5], &mut t2).unwrap_err();
    assert!(matches!(e, guard::Error::WrongLength { arg: "dtau1", .. }));
    let nan = [f64::NAN; DOF];
    let e = guard::step_into(&m, &mut d, 1e-3, &q, &nan, &q, &q, &mut t1, &mut t2).unwrap_err();
    assert_eq!(
        e,
        guard::Error::NonFinite {
            arg: "dq1",
            index: 0
        }
    );
    assert_eq!((t1, t2), ([7.0; DOF], [7.0; DOF]));
}

#[test]
fn obstacles_are_checked_against_both_arms_and_filtered_pairs_never_reported() {
    let mut spec = puma_cell();
    // A slab between the arms at y = 0.3: whichever arm reaches towards the other meets it.
    spec.obstacles.push(ObstacleSpec {
        name: "wall".into(),
        pose: Pose::from_xyz_rpy([0.0, 0.3, 0.5], [0.0, 0.0, 0.0]),
        shape: Shape::Box {
            half: Vec3::new(1.0, 0.01, 1.0),
        },
    });
    let config = no_limiter();
    let bases = [spec.arms[0].base, spec.arms[1].base];
    let m = Model::from_cell_with(&spec, config, bases).unwrap();
    assert_eq!(m.pair_count(), 16 + 4 + 4);
    let mut d = Data::new(&m);
    let mut rng = Rng(13);
    let mut seen = [false; 2];
    for _ in 0..3000 {
        let (q1, q2) = (rng.config(), rng.config());
        let h = guard::distance_only(&m, &mut d, &q1, &q2, DistanceMode::Hierarchical).unwrap();
        let a = guard::distance_only(&m, &mut d, &q1, &q2, DistanceMode::AllPairs).unwrap();
        assert!((h.distance - a.distance).abs() < 1e-12);
        assert_eq!(h.pair, a.pair);
        match (h.owner1, h.owner2) {
            (Owner::Arm1, Owner::Obstacle) => seen[0] = true,
            (Owner::Obstacle, Owner::Arm2) => seen[1] = true,
            (Owner::Arm1, Owner::Arm2) => {}
            other => panic!("unexpected sides {other:?}"),
        }
        // The wall is between the bases: arm 2 is on its far side.
        if h.owner1 == Owner::Obstacle && !h.collision {
            assert!(h.p2[1] > 0.0 && h.normal[1] > 0.0, "{h:?}");
        }
    }
    assert!(seen[0] && seen[1], "the obstacle was closest to {seen:?}");

    // Ignore every pair with the wall and arm 1's forearm (link3), and arm 1's upper arm
    // (link2) against arm 2's upper arm.
    spec.ignore_pairs = vec![
        (
            BodyRef::Arm1("link3".into()),
            BodyRef::Obstacle("wall".into()),
        ),
        (BodyRef::Arm2("link2".into()), BodyRef::Arm1("link2".into())),
    ];
    let f = Model::from_cell_with(&spec, config, bases).unwrap();
    assert_eq!(f.pair_count(), 24 - 2);
    let mut d = Data::new(&f);
    for _ in 0..3000 {
        let (q1, q2) = (rng.config(), rng.config());
        for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
            let s = guard::distance_only(&f, &mut d, &q1, &q2, mode).unwrap();
            let names = (
                f.body_name(s.owner1, s.body1),
                f.body_name(s.owner2, s.body2),
            );
            assert_ne!(names, ("link3", "wall"));
            assert_ne!(names, ("link2", "link2"));
        }
    }
}

#[test]
fn a_malformed_hand_built_chain_is_refused_not_a_panic() {
    type Breakage = fn(&mut Chain);
    let breakages: [(&str, Breakage); 5] = [
        ("input", |c| {
            if let Some(m) = &mut c.links[1].motion {
                m.input = 6;
            }
        }),
        ("parent", |c| c.links[3].parent = Some(5)),
        ("axis", |c| {
            if let Some(m) = &mut c.links[1].motion {
                m.axis = Vec3::new(0.0, 0.0, 2.0);
            }
        }),
        ("limits", |c| c.q_max.truncate(5)),
        ("origin", |c| c.links[2].origin.trans.x = f64::NAN),
    ];
    for (what, breakage) in breakages {
        let mut spec = puma_cell();
        breakage(&mut spec.arms[1].chain);
        let bases = [spec.arms[0].base, spec.arms[1].base];
        let e = Model::from_cell_with(&spec, no_limiter(), bases).unwrap_err();
        assert!(matches!(e, guard::Error::InvalidConfig(_)), "{what}: {e:?}");
    }
}
