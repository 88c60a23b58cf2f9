//! The cell readers: the shipped cells against the URDFs' numbers (joint counts, names, limits,
//! bodies, sizes, forward kinematics computed here independently), mesh hulls against their
//! STL files, every documented error with its file, line and key, and garbage input.

// The URDFs write π/2, π, 2π to 11 or 12 digits; the tests use their numbers as written.
#![allow(clippy::approx_constant)]

use dual_arm_guard::cell::{self, stl, urdf, BodyRef, CellError, CellSpec};
use dual_arm_guard::geometry::shape::Shape;
use dual_arm_guard::guard::DistanceMode;
use dual_arm_guard::robot::chain::{ChainFrames, JointKind, Pose};
use dual_arm_guard::{Mat3, Vec3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load_cell(name: &str) -> CellSpec {
    let p = root().join("cells").join(format!("{name}.toml"));
    cell::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Deterministic uniform numbers in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                2.0 * self.next() - 1.0,
                2.0 * self.next() - 1.0,
                2.0 * self.next() - 1.0,
            );
            if v.norm() > 0.1 && v.norm() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

// ---------------------------------------------------------------- independent kinematics

fn rx(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// One joint as the URDF writes it: origin xyz, rpy, and the (axis-aligned) rotation axis.
struct J {
    xyz: [f64; 3],
    rpy: [f64; 3],
    /// 0 = x, 1 = y, 2 = z; `None` = fixed.
    axis: Option<usize>,
}

/// `(R, p)` of the last frame: products of 3×3 rotations about coordinate axes, written out
/// here rather than taken from the crate.
fn fk(joints: &[J], q: &[f64]) -> (Mat3, Vec3) {
    let mut r = Mat3::identity();
    let mut p = Vec3::zeros();
    let mut k = 0;
    for j in joints {
        p += r * Vec3::from(j.xyz);
        r = r * rz(j.rpy[2]) * ry(j.rpy[1]) * rx(j.rpy[0]);
        if let Some(a) = j.axis {
            r *= match a {
                0 => rx(q[k]),
                1 => ry(q[k]),
                _ => rz(q[k]),
            };
            k += 1;
        }
    }
    (r, p)
}

const H: f64 = 1.57079632679;

/// ur5_robot.urdf, base_link → tool0.
fn ur5_joints() -> Vec<J> {
    vec![
        J {
            xyz: [0.0, 0.0, 0.089159],
            rpy: [0.0; 3],
            axis: Some(2),
        },
        J {
            xyz: [0.0, 0.13585, 0.0],
            rpy: [0.0, H, 0.0],
            axis: Some(1),
        },
        J {
            xyz: [0.0, -0.1197, 0.425],
            rpy: [0.0; 3],
            axis: Some(1),
        },
        J {
            xyz: [0.0, 0.0, 0.39225],
            rpy: [0.0, H, 0.0],
            axis: Some(1),
        },
        J {
            xyz: [0.0, 0.093, 0.0],
            rpy: [0.0; 3],
            axis: Some(2),
        },
        J {
            xyz: [0.0, 0.0, 0.09465],
            rpy: [0.0; 3],
            axis: Some(1),
        },
        J {
            xyz: [0.0, 0.0823, 0.0],
            rpy: [-H, 0.0, 0.0],
            axis: None,
        },
    ]
}

/// panda.urdf, panda_link0 → panda_hand.
fn panda_joints() -> Vec<J> {
    let h = std::f64::consts::FRAC_PI_2;
    vec![
        J {
            xyz: [0.0, 0.0, 0.333],
            rpy: [0.0; 3],
            axis: Some(2),
        },
        J {
            xyz: [0.0; 3],
            rpy: [-h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.0, -0.316, 0.0],
            rpy: [h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.0825, 0.0, 0.0],
            rpy: [h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [-0.0825, 0.384, 0.0],
            rpy: [-h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.0; 3],
            rpy: [h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.088, 0.0, 0.0],
            rpy: [h, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.0, 0.0, 0.107],
            rpy: [0.0; 3],
            axis: None,
        },
        J {
            xyz: [0.0; 3],
            rpy: [0.0, 0.0, -0.7853981633974483],
            axis: None,
        },
    ]
}

fn link_index(spec: &cell::ArmSpec, name: &str) -> usize {
    spec.chain
        .links
        .iter()
        .position(|l| l.name == name)
        .unwrap_or_else(|| panic!("no link {name}"))
}

fn frames(arm: &cell::ArmSpec, q: &[f64]) -> ChainFrames {
    let mut f = ChainFrames::new(&arm.chain);
    arm.chain.forward_kinematics(&arm.base, q, &mut f);
    f
}

fn assert_pose(got: &Pose, want: &(Mat3, Vec3), tol: f64, what: &str) {
    assert!(
        (got.rot - want.0).amax() < tol && (got.trans - want.1).amax() < tol,
        "{what}: got {got:?}, want {want:?}"
    );
}

// ---------------------------------------------------------------- shipped cells

#[test]
fn ur5_pair_matches_the_urdf() {
    let c = load_cell("ur5_pair");
    assert_eq!(c.name, "ur5_pair");
    let names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    for arm in &c.arms {
        assert_eq!(arm.chain.joint_names, names);
        let two_pi = 6.28318530718;
        let pi = 3.14159265359;
        assert_eq!(
            arm.chain.q_min,
            [-two_pi, -two_pi, -pi, -two_pi, -two_pi, -two_pi]
        );
        assert_eq!(
            arm.chain.q_max,
            [two_pi, two_pi, pi, two_pi, two_pi, two_pi]
        );
        // base_link (the fixed root) has no body; tool0 and `base` have no collision.
        let body_links: Vec<&str> = arm.bodies.iter().map(|b| b.link_name.as_str()).collect();
        assert_eq!(
            body_links,
            [
                "shoulder_link",
                "upper_arm_link",
                "forearm_link",
                "wrist_1_link",
                "wrist_2_link",
                "wrist_3_link",
                "ee_link"
            ]
        );
        let ee = arm.bodies.last().unwrap();
        assert_eq!(
            ee.shape,
            Shape::Box {
                half: Vec3::new(0.005, 0.005, 0.005)
            }
        );
        assert_eq!(ee.origin.trans, Vec3::new(-0.01, 0.0, 0.0));
        for b in &arm.bodies[..6] {
            assert!(matches!(&b.shape, Shape::Hull { vertices } if vertices.len() >= 4));
        }
        // Topological order, root first.
        assert_eq!(arm.chain.links[0].name, "base_link");
        for (i, l) in arm.chain.links.iter().enumerate().skip(1) {
            assert!(l.parent.unwrap() < i);
        }
        let upper = &arm.chain.links[link_index(arm, "upper_arm_link")];
        let inertial = upper.inertial.unwrap();
        assert_eq!(inertial.mass, 8.393);
        assert_eq!(inertial.com, Vec3::new(0.0, 0.0, 0.28));
        assert_eq!(inertial.inertia[(2, 2)], 0.0151074);
    }
    assert_eq!(c.arms[0].base, Pose::IDENTITY);
    assert!((c.arms[1].base.trans - Vec3::new(0.9, 0.0, 0.0)).norm() < 1e-15);
    assert!((c.arms[1].base.rot - rz(std::f64::consts::PI)).amax() < 1e-15);

    // Files: cell, URDF once, the six moved links' meshes once (not base.stl).
    assert_eq!(c.files.len(), 8, "{:?}", c.files);
    assert!(c.files[0].ends_with("cells/ur5_pair.toml"));
    assert!(c.files[1].ends_with("ur5_robot.urdf"));
    assert!(!c.files.iter().any(|f| f.ends_with("base.stl")));
    assert_eq!(c.files.iter().collect::<HashSet<_>>().len(), c.files.len());

    assert_eq!(c.obstacles.len(), 1);
    assert_eq!(c.obstacles[0].name, "table");
    assert_eq!(
        c.obstacles[0].shape,
        Shape::Box {
            half: Vec3::new(1.0, 0.7, 0.025)
        }
    );
    assert_eq!(
        c.ignore_pairs,
        [
            (
                BodyRef::Arm1("shoulder_link".into()),
                BodyRef::Obstacle("table".into())
            ),
            (
                BodyRef::Arm2("shoulder_link".into()),
                BodyRef::Obstacle("table".into())
            )
        ]
    );
    assert_eq!(c.guard.d0, Some(0.30));
    assert_eq!(c.guard.k1, None);
}

#[test]
fn ur5_forward_kinematics_matches_the_urdf_numbers() {
    let c = load_cell("ur5_pair");
    let arm = &c.arms[0];
    let tool0 = link_index(arm, "tool0");
    // q = 0 by hand: the arm stretched along +x, tool0 at the classic UR5 zero position.
    let f = frames(arm, &[0.0; 6]);
    let p = f.pose[tool0].trans;
    assert!(
        (p - Vec3::new(0.81725, 0.19145, -0.005491)).norm() < 1e-9,
        "{p:?}"
    );
    let mut rng = Rng(7);
    for _ in 0..50 {
        let q: Vec<f64> = (0..6).map(|_| 6.0 * rng.next() - 3.0).collect();
        let want = fk(&ur5_joints(), &q);
        assert_pose(&frames(arm, &q).pose[tool0], &want, 1e-12, "arm1 tool0");
        // Arm 2: the same chain behind its base.
        let arm2 = &c.arms[1];
        let got = frames(arm2, &q).pose[link_index(arm2, "tool0")];
        let b = rz(std::f64::consts::PI);
        let want2 = (b * want.0, b * want.1 + Vec3::new(0.9, 0.0, 0.0));
        assert_pose(&got, &want2, 1e-12, "arm2 tool0");
    }
}

#[test]
fn panda_pair_matches_the_urdf() {
    let c = load_cell("panda_pair");
    let lower = [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let upper = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    for arm in &c.arms {
        let names: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
        assert_eq!(arm.chain.joint_names, names);
        assert_eq!(arm.chain.q_min, lower);
        assert_eq!(arm.chain.q_max, upper);
        // link1..7 and the hand: meshes; each finger: 4 boxes.
        assert_eq!(arm.bodies.len(), 16);
        let count = |n: &str| arm.bodies.iter().filter(|b| b.link_name == n).count();
        assert_eq!(count("panda_link0"), 0);
        assert_eq!(count("panda_hand"), 1);
        assert_eq!(count("panda_leftfinger"), 4);
        assert_eq!(count("panda_rightfinger"), 4);
        let first_left = arm
            .bodies
            .iter()
            .find(|b| b.link_name == "panda_leftfinger")
            .unwrap();
        assert_eq!(
            first_left.shape,
            Shape::Box {
                half: Vec3::new(0.011, 0.0075, 0.01)
            }
        );
        assert_eq!(first_left.origin.trans, Vec3::new(0.0, 18.5e-3, 11e-3));
        // Fingers held at 0.02 (the right one mimics the left, axis −y): folded into origins.
        let left = &arm.chain.links[link_index(arm, "panda_leftfinger")];
        let right = &arm.chain.links[link_index(arm, "panda_rightfinger")];
        assert!(left.motion.is_none() && right.motion.is_none());
        assert!((left.origin.trans - Vec3::new(0.0, 0.02, 0.0584)).norm() < 1e-15);
        assert!((right.origin.trans - Vec3::new(0.0, -0.02, 0.0584)).norm() < 1e-15);
        // panda_link1's inertia: symmetric, as written.
        let i1 = arm.chain.links[link_index(arm, "panda_link1")]
            .inertial
            .unwrap();
        assert_eq!(i1.inertia[(0, 2)], 0.006772);
        assert_eq!(i1.inertia[(2, 0)], 0.006772);
    }
    assert!((c.arms[1].base.trans - Vec3::new(0.0, 0.8, 0.0)).norm() < 1e-15);
    assert!(c.obstacles.is_empty() && c.ignore_pairs.is_empty());
    // 7 link meshes + hand, once each, although both arms use them.
    assert_eq!(c.files.len(), 2 + 8);
}

#[test]
fn panda_forward_kinematics_matches_the_urdf_numbers() {
    let c = load_cell("panda_pair");
    let arm = &c.arms[0];
    let link8 = link_index(arm, "panda_link8");
    let hand = link_index(arm, "panda_hand");
    let f = frames(arm, &[0.0; 7]);
    // q = 0: the flange at (a4 − a5 + a7, 0, d1 + d3 + d5 − d_flange), pointing down.
    assert!((f.pose[link8].trans - Vec3::new(0.088, 0.0, 0.926)).norm() < 1e-12);
    assert!((f.pose[link8].rot * Vec3::z() - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    let mut rng = Rng(11);
    for _ in 0..50 {
        let q: Vec<f64> = (0..7).map(|_| 5.0 * rng.next() - 2.5).collect();
        let want = fk(&panda_joints(), &q);
        assert_pose(&frames(arm, &q).pose[hand], &want, 1e-12, "hand");
    }
}

/// baxter.urdf, torso → left_gripper.
fn baxter_left_joints() -> Vec<J> {
    vec![
        J {
            xyz: [0.024645, 0.219645, 0.118588],
            rpy: [0.0, 0.0, 0.7854],
            axis: None,
        },
        J {
            xyz: [0.055695, 0.0, 0.011038],
            rpy: [0.0; 3],
            axis: Some(2),
        },
        J {
            xyz: [0.069, 0.0, 0.27035],
            rpy: [-H, 0.0, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.102, 0.0, 0.0],
            rpy: [H, 0.0, H],
            axis: Some(2),
        },
        J {
            xyz: [0.069, 0.0, 0.26242],
            rpy: [-H, -H, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.10359, 0.0, 0.0],
            rpy: [H, 0.0, H],
            axis: Some(2),
        },
        J {
            xyz: [0.01, 0.0, 0.2707],
            rpy: [-H, -H, 0.0],
            axis: Some(2),
        },
        J {
            xyz: [0.115975, 0.0, 0.0],
            rpy: [H, 0.0, H],
            axis: Some(2),
        },
        J {
            xyz: [0.0, 0.0, 0.11355],
            rpy: [0.0; 3],
            axis: None,
        },
        J {
            xyz: [0.0, 0.0, 0.025],
            rpy: [0.0; 3],
            axis: None,
        },
        J {
            xyz: [0.0, 0.0, 0.1327],
            rpy: [0.0; 3],
            axis: None,
        },
    ]
}

#[test]
fn baxter_forward_kinematics_matches_the_urdf_numbers() {
    let c = load_cell("baxter");
    let arm = &c.arms[0];
    let tip = link_index(arm, "left_gripper");
    let mut rng = Rng(13);
    for _ in 0..50 {
        let q: Vec<f64> = (0..7).map(|_| 3.0 * rng.next() - 1.5).collect();
        let want = fk(&baxter_left_joints(), &q);
        assert_pose(&frames(arm, &q).pose[tip], &want, 1e-12, "left_gripper");
    }
}

#[test]
fn baxter_arms_come_from_one_urdf() {
    let c = load_cell("baxter");
    // One URDF read once, no mesh (the DAE meshes hang on fixed links).
    assert_eq!(c.files.len(), 2, "{:?}", c.files);
    for (arm, side, s) in [(&c.arms[0], "left", "l"), (&c.arms[1], "right", "r")] {
        let names: Vec<String> = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
            .iter()
            .map(|j| format!("{side}_{j}"))
            .collect();
        assert_eq!(arm.chain.joint_names, names);
        assert_eq!(arm.chain.q_min[0], -1.70167993878);
        assert_eq!(arm.chain.q_max[0], 1.70167993878);
        assert_eq!(arm.bodies.len(), 17);
        // Every body is on this side's arm or gripper.
        for b in &arm.bodies {
            assert!(
                b.link_name.starts_with(&format!("{side}_"))
                    || b.link_name.starts_with(&format!("{s}_gripper")),
                "{}",
                b.link_name
            );
        }
        let shoulder = arm
            .bodies
            .iter()
            .find(|b| b.link_name == format!("{side}_upper_shoulder"))
            .unwrap();
        assert_eq!(
            shoulder.shape,
            Shape::Cylinder {
                radius: 0.06,
                half_length: 0.1361
            }
        );
        assert_eq!(shoulder.origin.trans, Vec3::new(0.0, 0.0, 0.1361));
        // The fixed `_visual` links behind movable joints carry bodies too.
        assert!(arm
            .bodies
            .iter()
            .any(|b| b.link_name == format!("{side}_upper_elbow_visual")));
        assert_eq!(arm.chain.links[0].name, "torso");
        // The head (behind the held head_pan joint) is a link but moves with nothing.
        let head = &arm.chain.links[link_index(arm, "head")];
        assert!(head.motion.is_none());
    }
    // The right gripper's right finger mimics its left one (multiplier −1), held at 0.
    let arm = &c.arms[1];
    let rf = &arm.chain.links[link_index(arm, "r_gripper_r_finger")];
    assert!(rf.motion.is_none());
    assert!((rf.origin.trans - Vec3::new(0.0, 0.0015, 0.02)).norm() < 1e-15);
}

#[test]
fn mesh_hulls_are_subsets_of_their_stl_and_contain_it() {
    let c = load_cell("ur5_pair");
    let mesh_dir = root().join("tests/data/robots/ur_description/meshes/ur5/collision");
    let mut rng = Rng(3);
    let files = [
        ("shoulder_link", "shoulder.stl"),
        ("upper_arm_link", "upperarm.stl"),
        ("forearm_link", "forearm.stl"),
        ("wrist_1_link", "wrist1.stl"),
        ("wrist_2_link", "wrist2.stl"),
        ("wrist_3_link", "wrist3.stl"),
    ];
    for (link, file) in files {
        let path = mesh_dir.join(file);
        let bytes = std::fs::read(&path).unwrap();
        // Independent read of the binary STL: every triangle's three vertices.
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
        assert_eq!(bytes.len(), 84 + 50 * n);
        let mut raw = Vec::new();
        for t in 0..n {
            for k in 0..3 {
                let o = 84 + 50 * t + 12 + 12 * k;
                let f = |i: usize| {
                    f32::from_le_bytes(bytes[o + 4 * i..o + 4 * i + 4].try_into().unwrap()) as f64
                };
                raw.push(Vec3::new(f(0), f(1), f(2)));
            }
        }
        let raw_set: HashSet<[u64; 3]> = raw
            .iter()
            .map(|v| v.map(|c| (c + 0.0).to_bits()).into())
            .collect();
        assert_eq!(stl::parse(&bytes, &path).unwrap().len(), raw_set.len());
        let body = c.arms[0]
            .bodies
            .iter()
            .find(|b| b.link_name == link)
            .unwrap();
        let Shape::Hull { vertices } = &body.shape else {
            panic!("{link} is not a hull");
        };
        // These collision meshes are convex already: the hull keeps (nearly) all points.
        assert!(
            vertices.len() <= raw_set.len() && vertices.len() >= 4,
            "{link}"
        );
        for v in vertices {
            let key: [u64; 3] = v.map(|c| c.to_bits()).into();
            assert!(raw_set.contains(&key), "{link}: {v:?} is not an STL vertex");
        }
        for _ in 0..200 {
            let d = rng.dir();
            let hull_max = vertices.iter().map(|v| v.dot(&d)).fold(f64::MIN, f64::max);
            let stl_max = raw.iter().map(|v| v.dot(&d)).fold(f64::MIN, f64::max);
            assert!(stl_max <= hull_max + 1e-9, "{link}: {stl_max} > {hull_max}");
            assert!(hull_max <= stl_max);
        }
    }
}

// ---------------------------------------------------------------- in-memory cells

/// A loader over in-memory files under `/mem`.
fn mem(cell_text: &str, files: &[(&str, Vec<u8>)]) -> Result<CellSpec, CellError> {
    let map: HashMap<PathBuf, Vec<u8>> = files
        .iter()
        .map(|(p, b)| (Path::new("/mem").join(p), b.clone()))
        .collect();
    cell::load_str_with(
        cell_text,
        Path::new("/mem"),
        Path::new("/mem/cell.toml"),
        &mut |p, _| {
            map.get(p)
                .cloned()
                .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
        },
    )
}

/// A two-joint arm `base → l1 → l2 → tip` whose bodies are given per link.
fn test_urdf(l1_collision: &str, extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="t">
  <link name="base"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <link name="l1">
    {l1_collision}
  </link>
  <link name="l2"><collision><geometry><sphere radius="0.1"/></geometry></collision><inertial><origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 1"/><axis xyz="0 0 2"/><limit lower="-1" upper="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
  {extra}
</robot>
"#
    )
}

const BOX_L1: &str =
    r#"<collision><origin xyz="0.5 0 0"/><geometry><box size="1 0.2 0.2"/></geometry></collision>"#;

fn cell_text(arm_extra: &str, tail: &str) -> String {
    format!(
        r#"name = "t"
[[arm]]
urdf = "r.urdf"
root = "base"
tip = "tip"
base = {{ xyz = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.0] }}
{arm_extra}

[[arm]]
urdf = "r.urdf"
root = "base"
tip = "tip"
base = {{ xyz = [0.0, 3.0, 0.0] }}
{tail}
"#
    )
}

fn stl_binary(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]);
        for v in t {
            for c in v {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

fn stl_ascii(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut s = String::from("solid test\n");
    for t in tris {
        s.push_str("  facet normal 0 0 1\n    outer loop\n");
        for v in t {
            s.push_str(&format!("      vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid test\n");
    s.into_bytes()
}

/// A closed tetrahedron plus a point inside it on every face's triangle fan.
fn tetra_with_interior() -> Vec<[[f32; 3]; 3]> {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let c = [0.2, 0.2, 0.2];
    vec![
        [p[0], p[2], p[1]],
        [p[0], p[1], p[3]],
        [p[0], p[3], p[2]],
        [p[1], p[2], p[3]],
        [c, p[1], p[2]],
    ]
}

#[test]
fn a_small_arm_resolves_as_written() {
    let urdf = test_urdf(BOX_L1, "");
    let spec = mem(
        &cell_text(
            "",
            r#"
[guard]
k1 = 1.5
k3 = -2.0
distance_mode = "all_pairs"

[[obstacle]]
name = "post"
pose = { xyz = [2.0, 0.0, 0.0] }
cylinder = { radius = 0.1, length = 2.0 }

[[obstacle]]
name = "rock"
mesh = { file = "rock.stl", scale = [2.0, 2.0, 2.0] }
"#,
        ),
        &[
            ("r.urdf", urdf.into_bytes()),
            ("rock.stl", stl_ascii(&tetra_with_interior())),
        ],
    )
    .unwrap();
    let arm = &spec.arms[0];
    assert_eq!(arm.chain.joint_names, ["j1", "j2"]);
    assert_eq!(arm.chain.q_min, [-1.0, f64::NEG_INFINITY]);
    assert_eq!(arm.chain.q_max, [1.0, f64::INFINITY]);
    let m = arm.chain.links[1].motion.unwrap();
    assert_eq!(
        (m.kind, m.axis, m.input),
        (JointKind::Revolute, Vec3::z(), 0)
    );
    // The base's box is on the fixed root: not a body.
    assert_eq!(arm.bodies.len(), 2);
    assert_eq!(arm.bodies[0].link_name, "l1");
    assert_eq!(arm.bodies[1].shape, Shape::Sphere { radius: 0.1 });
    // tip at q = (π/2, 0): (0, 0, 1) + Rz(π/2) (1.5, 0, 0).
    let f = frames(arm, &[std::f64::consts::FRAC_PI_2, 0.0]);
    assert!((f.pose[3].trans - Vec3::new(0.0, 1.5, 1.0)).norm() < 1e-12);
    // l2's inertia, given in a frame turned 90° about z, in the link frame: x and y swap.
    let i2 = arm.chain.links[2].inertial.unwrap();
    assert_eq!(i2.mass, 2.0);
    assert_eq!(i2.com, Vec3::new(0.1, 0.0, 0.0));
    assert!((i2.inertia - Mat3::from_diagonal(&Vec3::new(2.0, 1.0, 3.0))).amax() < 1e-15);
    assert!(arm.chain.links[1].inertial.is_none());
    assert_eq!(spec.guard.k1, Some(1.5));
    assert_eq!(spec.guard.k3, Some(-2.0));
    assert_eq!(spec.guard.distance_mode, Some(DistanceMode::AllPairs));
    assert_eq!(
        spec.obstacles[0].shape,
        Shape::Cylinder {
            radius: 0.1,
            half_length: 1.0
        }
    );
    // The interior point is dropped, the rest scaled.
    let Shape::Hull { vertices } = &spec.obstacles[1].shape else {
        panic!()
    };
    let mut got: Vec<[f64; 3]> = vertices.iter().map(|v| [v.x, v.y, v.z]).collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(
        got,
        [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [0.0, 2.0, 0.0],
            [2.0, 0.0, 0.0]
        ]
    );
    assert_eq!(
        spec.files,
        [
            PathBuf::from("/mem/cell.toml"),
            PathBuf::from("/mem/r.urdf"),
            PathBuf::from("/mem/rock.stl")
        ]
    );
}

#[test]
fn mimic_of_an_input_keeps_its_motion_and_held_joints_fold() {
    // j3 mimics the input j2; jh is off the path, held at 0.5 (prismatic along z); jm mimics
    // the held jh: 2 · 0.5 + 0.1.
    let extra = r#"
  <link name="m"/><link name="h"/><link name="hm"/>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="m"/><axis xyz="1 0 0"/>
    <limit lower="-9" upper="9"/><mimic joint="j2" multiplier="-2" offset="0.25"/></joint>
  <joint name="jh" type="prismatic"><parent link="l1"/><child link="h"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="1"/></joint>
  <joint name="jm" type="prismatic"><parent link="l1"/><child link="hm"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="9"/><mimic joint="jh" multiplier="2" offset="0.1"/></joint>
"#;
    let urdf = test_urdf(BOX_L1, extra);
    let spec = mem(
        &cell_text("hold = { jh = 0.5 }", ""),
        &[("r.urdf", urdf.into_bytes())],
    )
    .unwrap();
    let arm = &spec.arms[0];
    assert_eq!(arm.chain.joint_names, ["j1", "j2"]);
    let m = arm.chain.links[link_index(arm, "m")].motion.unwrap();
    assert_eq!((m.input, m.multiplier, m.offset), (1, -2.0, 0.25));
    let h = &arm.chain.links[link_index(arm, "h")];
    assert!(h.motion.is_none());
    assert_eq!(h.origin.trans, Vec3::new(0.0, 0.0, 0.5));
    let hm = &arm.chain.links[link_index(arm, "hm")];
    assert!((hm.origin.trans - Vec3::new(0.0, 0.0, 1.1)).norm() < 1e-15);
    // Arm 2 has no hold: jh at 0, jm at 0.1.
    let arm2 = &spec.arms[1];
    assert_eq!(
        arm2.chain.links[link_index(arm2, "h")].origin.trans,
        Vec3::zeros()
    );
}

// ---------------------------------------------------------------- errors

#[track_caller]
fn expect_err(
    r: Result<CellSpec, CellError>,
    file: &str,
    line: Option<usize>,
    key: Option<&str>,
    text: &str,
) {
    let e = match r {
        Ok(_) => panic!("expected an error containing '{text}'"),
        Err(e) => e,
    };
    assert_eq!(e.file, Path::new(file), "{e}");
    assert_eq!(e.line, line, "{e}");
    assert_eq!(e.key.as_deref(), key, "{e}");
    assert!(
        e.message.contains(text),
        "'{}' does not contain '{text}'",
        e.message
    );
    // Display carries all of it.
    assert!(e.to_string().contains(text));
}

fn ok_urdf() -> Vec<u8> {
    test_urdf(BOX_L1, "").into_bytes()
}

#[test]
fn cell_file_errors_name_their_line_and_key() {
    let u = || [("r.urdf", ok_urdf())];
    // Missing URDF.
    expect_err(
        mem(&cell_text("", ""), &[]),
        "/mem/cell.toml",
        Some(3),
        Some("arm[1].urdf"),
        "cannot read '/mem/r.urdf'",
    );
    // TOML syntax.
    expect_err(
        mem("name = \"t\"\n[[arm]\n", &u()),
        "/mem/cell.toml",
        Some(2),
        None,
        "expected `]`",
    );
    // Wrong value type.
    expect_err(
        mem("name = \"t\"\n[[arm]]\nurdf = 3\n", &u()),
        "/mem/cell.toml",
        Some(3),
        None,
        "expected a string",
    );
    // Unknown key (a typo).
    expect_err(
        mem(&cell_text("tipp = \"tip\"", ""), &u()),
        "/mem/cell.toml",
        Some(7),
        None,
        "unknown field `tipp`",
    );
    expect_err(
        mem(&cell_text("", "[guard]\nd_0 = 1.0"), &u()),
        "/mem/cell.toml",
        Some(15),
        None,
        "unknown field `d_0`",
    );
    // Wrong arm count.
    let one =
        "name = \"t\"\n[[arm]]\nurdf = \"r.urdf\"\nroot = \"base\"\ntip = \"tip\"\nbase = {}\n";
    expect_err(
        mem(one, &u()),
        "/mem/cell.toml",
        Some(2),
        Some("arm"),
        "exactly two [[arm]] tables, this one has 1",
    );
    // Bad name.
    expect_err(
        mem(
            &cell_text("", "").replace("name = \"t\"", "name = \"1x\""),
            &u(),
        ),
        "/mem/cell.toml",
        Some(1),
        Some("name"),
        "not a valid name",
    );
    // Unknown link, tip not below root, no movable joint.
    let with = |root: &str, tip: &str| {
        cell_text("", "").replacen(
            "root = \"base\"\ntip = \"tip\"",
            &format!("root = \"{root}\"\ntip = \"{tip}\""),
            1,
        )
    };
    expect_err(
        mem(&with("nope", "tip"), &u()),
        "/mem/cell.toml",
        Some(4),
        Some("arm[1].root"),
        "has no link 'nope'",
    );
    expect_err(
        mem(&with("base", "nope"), &u()),
        "/mem/cell.toml",
        Some(5),
        Some("arm[1].tip"),
        "has no link 'nope'",
    );
    expect_err(
        mem(&with("l2", "l1"), &u()),
        "/mem/cell.toml",
        Some(5),
        Some("arm[1].tip"),
        "not below root",
    );
    expect_err(
        mem(&with("l2", "tip"), &u()),
        "/mem/cell.toml",
        Some(5),
        Some("arm[1].tip"),
        "no movable joint",
    );
    let floating = test_urdf(BOX_L1, "").replace(
        r#"name="j2" type="continuous""#,
        r#"name="j2" type="floating""#,
    );
    expect_err(
        mem(&cell_text("", ""), &[("r.urdf", floating.into_bytes())]),
        "/mem/cell.toml",
        Some(5),
        Some("arm[1].tip"),
        "is Floating",
    );
    // NaN / inf / huge in poses (TOML has nan and inf literals).
    let base = |b: &str| {
        cell_text("", "").replacen(
            "base = { xyz = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.0] }",
            b,
            1,
        )
    };
    expect_err(
        mem(&base("base = { xyz = [nan, 0.0, 0.0] }"), &u()),
        "/mem/cell.toml",
        Some(6),
        Some("arm[1].base.xyz"),
        "not finite",
    );
    expect_err(
        mem(&base("base = { rpy = [0.0, inf, 0.0] }"), &u()),
        "/mem/cell.toml",
        Some(6),
        Some("arm[1].base.rpy"),
        "not finite",
    );
    expect_err(
        mem(&base("base = { xyz = [0.0, 1001.0, 0.0] }"), &u()),
        "/mem/cell.toml",
        Some(6),
        Some("arm[1].base.xyz"),
        "beyond ±1000 m",
    );
    // Obstacles: sizes, shapes, names.
    let obst = |body: &str| cell_text("", &format!("\n[[obstacle]]\nname = \"o\"\n{body}\n"));
    expect_err(
        mem(&obst("box = { size = [1.0, -inf, 1.0] }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].box.size"),
        "finite and > 0",
    );
    expect_err(
        mem(&obst("box = { size = [1.0, 0.0, 1.0] }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].box.size"),
        "finite and > 0",
    );
    expect_err(
        mem(&obst("sphere = { radius = nan }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].sphere.radius"),
        "finite and > 0",
    );
    expect_err(
        mem(&obst("sphere = { radius = 3000.0 }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].sphere.radius"),
        "beyond",
    );
    expect_err(
        mem(
            &obst("pose = { xyz = [0.0, 0.0, -1e4] }\nsphere = { radius = 1.0 }"),
            &u(),
        ),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].pose.xyz"),
        "beyond ±1000 m",
    );
    expect_err(
        mem(
            &obst("sphere = { radius = 1.0 }\nbox = { size = [1.0, 1.0, 1.0] }"),
            &u(),
        ),
        "/mem/cell.toml",
        Some(15),
        Some("obstacle[1]"),
        "exactly one of",
    );
    expect_err(
        mem(&obst(""), &u()),
        "/mem/cell.toml",
        Some(15),
        Some("obstacle[1]"),
        "has 0",
    );
    expect_err(
        mem(&obst("capsule = { radius = 1.0 }"), &u()),
        "/mem/cell.toml",
        Some(17),
        None,
        "unknown field `capsule`",
    );
    expect_err(
        mem(&obst("mesh = { file = \"o.dae\" }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].mesh.file"),
        "unsupported mesh format '.dae'",
    );
    expect_err(
        mem(&obst("mesh = { file = \"gone.stl\" }"), &u()),
        "/mem/cell.toml",
        Some(17),
        Some("obstacle[1].mesh.file"),
        "cannot read '/mem/gone.stl'",
    );
    let dup = cell_text("", "[[obstacle]]\nname = \"o\"\nsphere = { radius = 1.0 }\n[[obstacle]]\nname = \"o\"\nsphere = { radius = 1.0 }");
    expect_err(
        mem(&dup, &u()),
        "/mem/cell.toml",
        Some(18),
        Some("obstacle[2].name"),
        "a second obstacle named 'o'",
    );
    // Pair filter.
    let pairs = |p: &str| {
        cell_text("", "").replacen(
            "name = \"t\"",
            &format!("name = \"t\"\nignore_pairs = [{p}]"),
            1,
        )
    };
    expect_err(
        mem(&pairs(r#"["arm1:l1", "arm2:nope"]"#), &u()),
        "/mem/cell.toml",
        Some(2),
        Some("ignore_pairs[1]"),
        "arm2's chain has no link 'nope'",
    );
    expect_err(
        mem(&pairs(r#"["arm1:l1", "obstacle:o"]"#), &u()),
        "/mem/cell.toml",
        Some(2),
        Some("ignore_pairs[1]"),
        "no obstacle 'o'",
    );
    expect_err(
        mem(&pairs(r#"["arm3:l1", "arm1:l1"]"#), &u()),
        "/mem/cell.toml",
        Some(2),
        Some("ignore_pairs[1]"),
        "is not \"arm1:LINK\"",
    );
    expect_err(
        mem(&pairs(r#"["arm1:l1"]"#), &u()),
        "/mem/cell.toml",
        Some(2),
        Some("ignore_pairs[1]"),
        "two entries",
    );
    let good = mem(&pairs(r#"["arm1:l1", "arm2:l2"]"#), &u()).unwrap();
    assert_eq!(
        good.ignore_pairs,
        [(BodyRef::Arm1("l1".into()), BodyRef::Arm2("l2".into()))]
    );
    // Hold.
    expect_err(
        mem(&cell_text("hold = { j9 = 0.0 }", ""), &u()),
        "/mem/cell.toml",
        Some(7),
        Some("arm[1].hold.j9"),
        "no joint 'j9'",
    );
    expect_err(
        mem(&cell_text("hold = { j1 = 0.0 }", ""), &u()),
        "/mem/cell.toml",
        Some(7),
        Some("arm[1].hold.j1"),
        "it is an input",
    );
    expect_err(
        mem(&cell_text("hold = { jt = 0.0 }", ""), &u()),
        "/mem/cell.toml",
        Some(7),
        Some("arm[1].hold.jt"),
        "not movable",
    );
    // Guard values.
    expect_err(
        mem(&cell_text("", "[guard]\nd0 = -1.0"), &u()),
        "/mem/cell.toml",
        Some(15),
        Some("guard.d0"),
        "must be finite and > 0",
    );
    expect_err(
        mem(&cell_text("", "[guard]\nk2 = nan"), &u()),
        "/mem/cell.toml",
        Some(15),
        Some("guard.k2"),
        "must be finite",
    );
    expect_err(
        mem(&cell_text("", "[guard]\ndistance_mode = \"fast\""), &u()),
        "/mem/cell.toml",
        Some(15),
        Some("guard.distance_mode"),
        "not \"hierarchical\"",
    );
}

#[test]
fn urdf_and_mesh_errors_name_their_file_and_line() {
    let cell = cell_text("package_dirs = { pkg = \"meshes\" }", "").replace(
        "base = { xyz = [0.0, 3.0, 0.0] }",
        "base = { xyz = [0.0, 3.0, 0.0] }\npackage_dirs = { pkg = \"meshes\" }",
    );
    let with_l1 = |c: &str| test_urdf(c, "").into_bytes();
    let coll = |g: &str| format!("<collision><geometry>{g}</geometry></collision>");
    // Line 5 of the URDF holds l1's collision, line 18 the extra elements.
    let cases: Vec<(String, &str)> = vec![
        (
            coll(r#"<capsule radius="1" length="1"/>"#),
            "unsupported collision geometry: <capsule>",
        ),
        (coll(r#"<box size="1 0 1"/>"#), "must be finite and > 0"),
        (
            coll(r#"<cylinder radius="-1" length="1"/>"#),
            "must be finite and > 0",
        ),
        (
            coll(r#"<mesh filename="package://pkg/a.dae"/>"#),
            "unsupported mesh format '.dae'",
        ),
        (
            coll(r#"<mesh filename="a.obj"/>"#),
            "unsupported mesh format '.obj'",
        ),
        (
            coll(r#"<mesh filename="package://other/a.stl"/>"#),
            "package 'other'",
        ),
        (
            coll(r#"<mesh filename="http://x/a.stl"/>"#),
            "only package://",
        ),
        (
            coll(r#"<mesh filename="package://pkg/missing.stl"/>"#),
            "cannot read '/mem/meshes/missing.stl'",
        ),
        ("<collision/>".into(), "without <geometry>"),
    ];
    for (c, text) in cases {
        expect_err(
            mem(&cell, &[("r.urdf", with_l1(&c))]),
            "/mem/r.urdf",
            Some(5),
            Some("link 'l1' <collision> 1"),
            text,
        );
    }
    // Errors found while parsing.
    let parse_cases: Vec<(String, usize, Option<&str>, &str)> = vec![
        (coll(r#"<box size="1 nan 1"/>"#), 5, Some("link 'l1' <collision> 1 <box> `size`"), "not 3 finite numbers"),
        (coll(r#"<box size="1 1"/>"#), 5, Some("link 'l1' <collision> 1 <box> `size`"), "not 3 finite numbers"),
        ("<collision><origin xyz=\"0 0 2e3\"/><geometry><sphere radius=\"1\"/></geometry></collision>".to_string(), 5, Some("link 'l1' <collision> 1 <origin> `xyz`"), "within ±1000 m"),
        ("<inertial><mass value=\"-1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>".into(), 5, Some("link 'l1' <inertial> <mass>"), "negative"),
        ("<inertial><mass value=\"1\"/></inertial>".into(), 5, Some("link 'l1' <inertial>"), "needs <inertia>"),
    ];
    for (c, line, key, text) in parse_cases {
        expect_err(
            mem(&cell, &[("r.urdf", with_l1(&c))]),
            "/mem/r.urdf",
            Some(line),
            key,
            text,
        );
    }
    // Tree errors.
    let u = |extra: &str| test_urdf(BOX_L1, extra).into_bytes();
    let two_parents =
        r#"<joint name="jx" type="fixed"><parent link="base"/><child link="l2"/></joint>"#;
    expect_err(
        mem(&cell, &[("r.urdf", u(two_parents))]),
        "/mem/r.urdf",
        Some(18),
        Some("joint 'jx'"),
        "at most one parent",
    );
    let cycle = r#"<link name="a"/><link name="b"/>
  <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint>"#;
    expect_err(
        mem(&cell, &[("r.urdf", u(cycle))]),
        "/mem/r.urdf",
        Some(18),
        Some("link 'a'"),
        "cycle",
    );
    let zero_axis =
        test_urdf(BOX_L1, "").replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 0"/>"#);
    expect_err(
        mem(&cell, &[("r.urdf", zero_axis.into_bytes())]),
        "/mem/r.urdf",
        Some(11),
        Some("joint 'j1' <axis>"),
        "must not be zero",
    );
    let dup = r#"<link name="l1"/>"#;
    expect_err(
        mem(&cell, &[("r.urdf", u(dup))]),
        "/mem/r.urdf",
        Some(18),
        Some("link 'l1'"),
        "a second link",
    );
    let unknown_child =
        r#"<joint name="jx" type="fixed"><parent link="base"/><child link="zz"/></joint>"#;
    expect_err(
        mem(&cell, &[("r.urdf", u(unknown_child))]),
        "/mem/r.urdf",
        Some(18),
        Some("joint 'jx' <child>"),
        "unknown link 'zz'",
    );
    let mimic_cycle = r#"<link name="a"/><link name="b"/>
  <joint name="ja" type="revolute"><parent link="l1"/><child link="a"/><mimic joint="jb"/></joint>
  <joint name="jb" type="revolute"><parent link="l1"/><child link="b"/><mimic joint="ja"/></joint>"#;
    expect_err(
        mem(&cell, &[("r.urdf", u(mimic_cycle))]),
        "/mem/r.urdf",
        Some(19),
        Some("joint 'ja' <mimic>"),
        "cycle",
    );
    let no_limit = test_urdf(BOX_L1, "").replace(r#"<limit lower="-1" upper="1"/>"#, "");
    expect_err(
        mem(&cell, &[("r.urdf", no_limit.into_bytes())]),
        "/mem/r.urdf",
        Some(9),
        Some("joint 'j1' <limit>"),
        "needs <limit",
    );
    // XML syntax, with roxmltree's position.
    expect_err(
        mem(
            &cell,
            &[("r.urdf", b"<robot>\n<link name='a'>\n</robot>".to_vec())],
        ),
        "/mem/r.urdf",
        Some(3),
        None,
        "XML",
    );
    // Mesh errors name the mesh.
    let mesh_urdf = with_l1(&coll(
        r#"<mesh filename="package://pkg/m.stl" scale="0.5 0.5 0.5"/>"#,
    ));
    let with_mesh = |m: Vec<u8>| mem(&cell, &[("r.urdf", mesh_urdf.clone()), ("meshes/m.stl", m)]);
    expect_err(
        with_mesh(stl_binary(&[])),
        "/mem/meshes/m.stl",
        None,
        None,
        "no triangles",
    );
    expect_err(
        with_mesh(Vec::new()),
        "/mem/meshes/m.stl",
        None,
        None,
        "not an STL mesh",
    );
    expect_err(
        with_mesh(b"solid x\nendsolid x\n".to_vec()),
        "/mem/meshes/m.stl",
        Some(2),
        None,
        "no triangles",
    );
    let mut huge = vec![0u8; 100];
    huge[80..84].copy_from_slice(&4_000_000_000u32.to_le_bytes());
    expect_err(
        with_mesh(huge),
        "/mem/meshes/m.stl",
        None,
        None,
        "header gives 4000000000 triangles",
    );
    let mut nan = stl_binary(&tetra_with_interior());
    nan[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    expect_err(
        with_mesh(nan),
        "/mem/meshes/m.stl",
        None,
        None,
        "not finite",
    );
    let far = stl_binary(&[[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 5000.0, 0.0]]]);
    expect_err(
        with_mesh(far),
        "/mem/r.urdf",
        Some(5),
        Some("link 'l1' <collision> 1"),
        "beyond ±1000 m",
    );
    // The binary and the ASCII spelling of one mesh give the same hull, scaled.
    let a = with_mesh(stl_binary(&tetra_with_interior())).unwrap();
    let b = with_mesh(stl_ascii(&tetra_with_interior())).unwrap();
    assert_eq!(a.arms[0].bodies[0].shape, b.arms[0].bodies[0].shape);
    let Shape::Hull { vertices } = &a.arms[0].bodies[0].shape else {
        panic!()
    };
    assert_eq!(vertices.len(), 4);
    assert!(vertices.iter().all(|v| v.amax() == 0.5 || v.amax() == 0.0));
    // A big mesh: a triangle fan over a sphere's points (all hull vertices) is refused, a
    // dense cloud inside a tetrahedron reduces to it, exactly.
    let mut rng = Rng(17);
    let sphere: Vec<[f32; 3]> = (0..5000)
        .map(|_| {
            let d = rng.dir();
            [d.x as f32, d.y as f32, d.z as f32]
        })
        .collect();
    let fan: Vec<[[f32; 3]; 3]> = sphere.windows(3).map(|w| [w[0], w[1], w[2]]).collect();
    expect_err(
        with_mesh(stl_binary(&fan)),
        "/mem/r.urdf",
        Some(5),
        Some("link 'l1' <collision> 1"),
        "more than 4096 vertices",
    );
    let mut cloud = tetra_with_interior();
    for _ in 0..1500 {
        let (a, b, c) = (rng.next() as f32, rng.next() as f32, rng.next() as f32);
        let s = (a + b + c).max(1.0) * 1.01;
        cloud.push([
            [a / s, b / s, c / s],
            [b / s, c / s, a / s],
            [c / s, a / s, b / s],
        ]);
    }
    let t = with_mesh(stl_binary(&cloud)).unwrap();
    let Shape::Hull { vertices } = &t.arms[0].bodies[0].shape else {
        panic!()
    };
    assert_eq!(vertices.len(), 4, "{vertices:?}");
    // A flat mesh is kept as its points.
    let flat = stl_binary(&[[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]);
    let f = with_mesh(flat).unwrap();
    assert!(matches!(&f.arms[0].bodies[0].shape, Shape::Hull { vertices } if vertices.len() == 3));
}

#[test]
fn broken_cells_on_disk() {
    let dir = root().join("tests/data/cells");
    let cases = [
        (
            "missing_urdf.toml",
            "missing_urdf.toml",
            Some(4),
            Some("arm[1].urdf"),
            "cannot read",
        ),
        (
            "unknown_key.toml",
            "unknown_key.toml",
            Some(8),
            None,
            "unknown field `bse`",
        ),
        (
            "nan_pose.toml",
            "nan_pose.toml",
            Some(8),
            Some("arm[1].base.xyz"),
            "not finite",
        ),
        (
            "three_arms.toml",
            "three_arms.toml",
            Some(3),
            Some("arm"),
            "has 3",
        ),
    ];
    for (file, err_file, line, key, text) in cases {
        let r = cell::load(&dir.join(file));
        expect_err(r, dir.join(err_file).to_str().unwrap(), line, key, text);
    }
    let r = cell::load(&dir.join("no_such_cell.toml"));
    expect_err(
        r,
        dir.join("no_such_cell.toml").to_str().unwrap(),
        None,
        None,
        "cannot read the cell file",
    );
}

// ---------------------------------------------------------------- garbage in

#[test]
fn parsers_survive_garbage_truncation_and_huge_counts() {
    let ur5 =
        std::fs::read(root().join("tests/data/robots/ur_description/urdf/ur5_robot.urdf")).unwrap();
    let mesh = std::fs::read(
        root().join("tests/data/robots/panda_description/meshes/collision/finger.stl"),
    )
    .unwrap();
    let ascii = stl_ascii(&tetra_with_interior());
    let cellf = std::fs::read(root().join("cells/panda_pair.toml")).unwrap();
    let p = Path::new("x");
    let mut rng = Rng(99);
    for input in [&ur5, &mesh, &ascii, &cellf] {
        // Every truncation, then random byte flips.
        let step = (input.len() / 300).max(1);
        for n in (0..input.len()).step_by(step) {
            let cut = &input[..n];
            let _ = stl::parse(cut, p);
            if let Ok(t) = std::str::from_utf8(cut) {
                let _ = urdf::parse(t, p);
                let _ = cell::load_str(t, Path::new("/nonexistent"), p);
            }
        }
        for _ in 0..300 {
            let mut b = input.clone();
            for _ in 0..1 + (rng.next() * 8.0) as usize {
                let i = (rng.next() * b.len() as f64) as usize % b.len();
                b[i] = (rng.next() * 256.0) as u8;
            }
            let _ = stl::parse(&b, p);
            let t = String::from_utf8_lossy(&b);
            let _ = urdf::parse(&t, p);
            let _ = cell::load_str(&t, Path::new("/nonexistent"), p);
        }
    }
    // Huge claimed counts and deep nesting.
    for n in [1u32, 2, 1000, u32::MAX] {
        let mut b = vec![0u8; 84 + 50];
        b[80..84].copy_from_slice(&n.to_le_bytes());
        let r = stl::parse(&b, p);
        assert_eq!(r.is_ok(), n == 1, "{n}");
    }
    let deep =
        "<robot>".to_string() + &"<a>".repeat(100_000) + &"</a>".repeat(100_000) + "</robot>";
    assert!(urdf::parse(&deep, p).is_err());
    let many_links: String = (0..10_001)
        .map(|i| format!("<link name='l{i}'/>"))
        .collect();
    let e = urdf::parse(&format!("<robot>{many_links}</robot>"), p).unwrap_err();
    assert!(e.message.contains("more than 10000 links"), "{e}");
    // TOML nesting: arrays, inline tables, dotted keys, table headers.
    let nowhere = Path::new("/nonexistent");
    for deep in [
        format!("name = {}{}", "[".repeat(100_000), "]".repeat(100_000)),
        format!("x = {}1{}", "{a = ".repeat(50_000), "}".repeat(50_000)),
        format!("{} = 1", vec!["a"; 100_000].join(".")),
        format!("[{}]", vec!["a"; 100_000].join(".")),
    ] {
        assert!(cell::load_str(&deep, nowhere, p).is_err());
    }
    let dtd = "<!DOCTYPE r [<!ENTITY a \"aaaa\">]><robot name='&a;'/>";
    assert!(urdf::parse(dtd, p).is_err());
}

/// Holds for any subset of points: the hull's vertices are among them and bound them.
#[test]
fn hull_reduction_bounds_random_point_clouds() {
    let mut rng = Rng(5);
    for n in [4usize, 10, 100, 2000] {
        let pts: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng.next() - 0.5, 2.0 * rng.next(), 0.1 * rng.next()))
            .collect();
        let Some(idx) = dual_arm_guard::geometry::hull::hull_vertex_indices(&pts) else {
            continue;
        };
        assert!(idx.windows(2).all(|w| w[0] < w[1]));
        for _ in 0..200 {
            let d = rng.dir();
            let all = pts.iter().map(|v| v.dot(&d)).fold(f64::MIN, f64::max);
            let hull = idx.iter().map(|&i| pts[i].dot(&d)).fold(f64::MIN, f64::max);
            assert!(all <= hull + 1e-9, "{n}: {all} > {hull}");
        }
    }
}
