//! In-process tests of cell FMUs: the table built from a cell, its XML, instances of it
//! through the exported functions against the Rust API, FMU states, resources, and the
//! sample path's allocations. The cells are built in code (two arms of 7 and 5 joints, one
//! prismatic), so these tests do not depend on the cell-file reader.

use super::functions::*;
use super::instance::INIT_DT;
use super::logging::Logger;
use super::model_description::{model_identifier, xml_of};
use super::resources::pack;
use super::tests::{callbacks, Messages};
use super::types::*;
use super::variables::{guid, variables, xyz_rpy, Causality, Table, DEFAULT_FMU_PAIRS};
use crate::cell::{ArmSpec, BodySpec, CellSpec, GuardOverrides};
use crate::geometry::shape::Shape;
use crate::guard::{self, Data, Model};
use crate::robot::chain::{Chain, ChainLink, Inertial, JointKind, Motion, Pose};
use crate::testkit::{self, slices, Fmu, Sample};
use crate::{Mat3, Vec3};
use std::cell::Cell;
use std::ffi::CString;
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// A cell built in code
// ---------------------------------------------------------------------------------------------

/// A serial arm of `n` joints, alternately about z and y, 0.3 m apart, the last one prismatic
/// along z when `prismatic_last`; every moving link carries a box or a cylinder.
fn arm(n: usize, prefix: &str, base: Pose, prismatic_last: bool) -> ArmSpec {
    let mut links = vec![ChainLink {
        name: format!("{prefix}base_link"),
        parent: None,
        origin: Pose::IDENTITY,
        motion: None,
        inertial: None,
    }];
    let mut bodies = Vec::new();
    for k in 1..=n {
        let prismatic = prismatic_last && k == n;
        links.push(ChainLink {
            name: format!("{prefix}link{k}"),
            parent: Some(k - 1),
            origin: Pose::from_xyz_rpy([0.0, 0.0, if k == 1 { 0.1 } else { 0.3 }], [0.0; 3]),
            motion: Some(Motion {
                kind: if prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                axis: if k % 2 == 1 || prismatic {
                    Vec3::z()
                } else {
                    Vec3::y()
                },
                input: k - 1,
                multiplier: 1.0,
                offset: 0.0,
            }),
            inertial: Some(Inertial {
                mass: 2.0,
                com: Vec3::new(0.0, 0.0, 0.15),
                inertia: Mat3::identity() * 0.02,
            }),
        });
        bodies.push(BodySpec {
            link: k,
            link_name: format!("{prefix}link{k}"),
            origin: Pose::from_xyz_rpy([0.0, 0.0, 0.15], [0.0; 3]),
            shape: if k % 2 == 0 {
                Shape::Cylinder {
                    radius: 0.05,
                    half_length: 0.15,
                }
            } else {
                Shape::Box {
                    half: Vec3::new(0.05, 0.05, 0.15),
                }
            },
        });
    }
    ArmSpec {
        chain: Chain {
            links,
            joint_names: (1..=n).map(|k| format!("{prefix}joint_{k}")).collect(),
            q_min: vec![-3.0; n],
            q_max: vec![3.0; n],
        },
        base,
        bodies,
    }
}

/// Arm 1 (7 joints) at the origin; arm 2 (5 joints, the last prismatic) 0.9 m along x, turned
/// to face it and slightly tilted; its own guard settings.
fn test_cell() -> CellSpec {
    CellSpec {
        name: "test_pair".into(),
        arms: [
            arm(7, "a_", Pose::IDENTITY, false),
            arm(
                5,
                "b_",
                Pose::from_xyz_rpy([0.9, 0.03, 0.0], [0.02, -0.03, 3.0]),
                true,
            ),
        ],
        obstacles: Vec::new(),
        ignore_pairs: Vec::new(),
        guard: GuardOverrides {
            k1: Some(8.0),
            d0: Some(0.3),
            force_cap: Some(400.0),
            ..GuardOverrides::default()
        },
        files: Vec::new(),
    }
}

/// Inputs at `t`: arm 1's shoulder (joint 2, about y) tilts towards arm 2 at 0.9 rad/s, arm 2
/// holds a fixed pose.
fn inputs(t: f64) -> [Vec<f64>; 4] {
    let mut q1 = vec![0.0; 7];
    let mut dq1 = vec![0.0; 7];
    q1[1] = 0.9 * t;
    dq1[1] = 0.9;
    q1[3] = 0.2;
    let q2 = vec![0.1, -0.2, 0.05, 0.1, 0.02];
    [q1, dq1, q2, vec![0.0; 5]]
}

// ---------------------------------------------------------------------------------------------
// An instance of the cell's FMU, driven through the exported functions
// ---------------------------------------------------------------------------------------------

/// Fields drop in order: the instance (freed by its driver) before the messages its logger
/// writes to.
struct CellSlave {
    c: fmi2Component,
    fmu: Fmu,
    log: Box<Messages>,
    table: Arc<Table>,
}

impl CellSlave {
    fn new(spec: &CellSpec) -> Self {
        let log = Box::new(Messages::default());
        let table = Table::for_cell(spec).unwrap();
        let logger = Logger::new(callbacks(&log), c"cell".to_owned(), false);
        let inst = cell_instance(logger, spec.clone(), table.guid()).unwrap();
        let table = inst.table().clone();
        let c = Box::into_raw(Box::new(inst)) as fmi2Component;
        // SAFETY: a fresh instance of the cell's FMU, owned by the driver from here on.
        let fmu = unsafe { Fmu::from_raw(c, &table) }.unwrap();
        Self { c, fmu, log, table }
    }

    fn vr(&self, name: &str) -> u32 {
        self.table
            .variables()
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .vr
    }

    fn init(&self) {
        self.fmu.initialize().unwrap();
    }

    fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    fn get_real(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, fmi2Status::fmi2OK);
        out
    }

    fn get_integer(&self, vrs: &[u32]) -> Vec<i32> {
        let mut out = vec![-1; vrs.len()];
        let s = unsafe { fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, fmi2Status::fmi2OK);
        out
    }

    fn set_inputs(&self, u: &[Vec<f64>; 4]) {
        self.fmu.set_inputs(u).unwrap();
    }

    fn outputs(&self) -> Vec<f64> {
        self.fmu.outputs().unwrap()
    }

    /// The Rust API's sample (inputs `u`, torques `t1`, `t2`, output `o`) as `outputs` returns
    /// it.
    /// `model`'s step ran on `data`, from which the pair slots are ranked.
    fn rust_outputs(
        &self,
        u: &[Vec<f64>; 4],
        t: [&[f64]; 2],
        o: &guard::Output,
        (model, data): (&Model, &mut Data),
    ) -> Vec<f64> {
        let s = Sample {
            inputs: slices(u),
            dtau: t,
            output: o,
            pairs: None,
        };
        s.real_outputs_after(&self.table, model, data).unwrap()
    }

    fn last_message(&self) -> String {
        self.log
            .lock()
            .unwrap()
            .last()
            .map_or(String::new(), |m| m.2.clone())
    }
}

/// The test cell's inputs, in the order the driver sets them (an independent statement of the
/// table's order).
fn input_names() -> Vec<String> {
    let mut v = Vec::new();
    for (arm, n) in [(1, 7), (2, 5)] {
        for q in ["q", "dq"] {
            v.extend((1..=n).map(|j| format!("arm{arm}.{q}[{j}]")));
        }
    }
    v
}

/// The test cell's Real outputs, in the order the driver reads them.
fn real_output_names() -> Vec<String> {
    let mut v: Vec<String> = (1..=7).map(|j| format!("arm1.dtau[{j}]")).collect();
    v.extend((1..=5).map(|j| format!("arm2.dtau[{j}]")));
    v.push("distance".into());
    v.extend((1..=3).map(|i| format!("p1[{i}]")));
    v.extend((1..=3).map(|i| format!("p2[{i}]")));
    v.extend(["force", "damping_scale", "inertia_scale"].map(String::from));
    for k in 1..=DEFAULT_FMU_PAIRS {
        v.extend(["distance", "signed_distance"].map(|f| format!("pair[{k}].{f}")));
        for f in ["normal", "p1", "p2"] {
            v.extend((1..=3).map(|i| format!("pair[{k}].{f}[{i}]")));
        }
        v.extend((1..=12).map(|i| format!("pair[{k}].jd[{i}]")));
    }
    v
}

// ---------------------------------------------------------------------------------------------
// The table and its XML
// ---------------------------------------------------------------------------------------------

#[test]
fn a_cells_table_is_sized_from_it_with_every_puma_scalar_and_full_bases() {
    let spec = test_cell();
    let t = Table::for_cell(&spec).unwrap();
    assert!(t.is_cell());
    assert_eq!((t.dof(0), t.dof(1)), (7, 5));
    let vars = t.variables();
    for (i, v) in vars.iter().enumerate() {
        assert_eq!(v.vr as usize, i, "{}", v.name);
        assert_eq!(t.lookup(v.vr).unwrap().0.name, v.signal.name);
    }
    assert!(t.lookup(vars.len() as u32).is_none());
    let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), vars.len(), "names are unique");
    let count = |c: Causality| vars.iter().filter(|v| v.signal.causality == c).count();
    assert_eq!(count(Causality::Input), 2 * 7 + 2 * 5);
    // `pair_count` and 4 slots of distance, signed distance, normal, p1, p2, a 12-column
    // Jacobian row and two links follow the PUMA's outputs.
    assert_eq!(
        count(Causality::Output),
        7 + 5 + 16 + 1 + 4 * (2 + 9 + 12 + 2)
    );
    assert_eq!(count(Causality::Parameter), 8 + 12);
    let find = |n: &str| vars.iter().find(|v| v.name == n);
    for n in input_names().iter().chain(&real_output_names()) {
        assert!(find(n).is_some(), "{n}");
    }
    let name = |vr: u32| t.name_of(vr);
    let kit_inputs: Vec<String> = testkit::input_vrs(&t).into_iter().map(name).collect();
    let kit_outputs: Vec<String> = testkit::real_output_vrs(&t).into_iter().map(name).collect();
    assert_eq!(
        (kit_inputs, kit_outputs),
        (input_names(), real_output_names())
    );
    assert!(find("arm1.q[8]").is_none() && find("arm2.dtau[6]").is_none());
    // Every PUMA variable that is not a joint element or a Jacobian column (sized and unit by
    // the cell's joints) keeps its name, type, causality, unit.
    for p in variables() {
        use super::variables::Index;
        if matches!(p.signal.index, Index::Joint | Index::Columns) {
            continue;
        }
        let c = find(&p.name).unwrap_or_else(|| panic!("{} missing", p.name));
        assert_eq!(
            (c.signal.kind, c.signal.causality, c.unit),
            (p.signal.kind, p.signal.causality, p.unit),
            "{}",
            p.name
        );
    }
    // Bases: six fixed parameters per arm, starting at the cell's poses.
    for (a, arm) in spec.arms.iter().enumerate() {
        let want = xyz_rpy(&arm.base);
        for (k, c) in ["x", "y", "z", "roll", "pitch", "yaw"].iter().enumerate() {
            let v = find(&format!("arm{}.base.{c}", a + 1)).unwrap();
            assert_eq!(v.signal.causality, Causality::Parameter);
            assert_eq!(v.signal.start, Some(want[k]), "{}", v.name);
        }
    }
    // Guard parameters start at the cell's [guard] values (the rest at the defaults).
    let start = |n: &str| find(n).unwrap().signal.start.unwrap();
    assert_eq!(start("k1"), 8.0);
    assert_eq!(start("d0"), 0.3);
    assert_eq!(start("force_cap"), 400.0);
    assert_eq!(start("k2"), crate::guard::GuardConfig::default().gains.k2);
    // Descriptions name the URDF joints; prismatic joints have linear units.
    let q3 = find("arm1.q[3]").unwrap();
    assert!(q3.description.contains("a_joint_3"), "{}", q3.description);
    assert_eq!(q3.unit, Some("rad"));
    assert_eq!(find("arm2.q[5]").unwrap().unit, Some("m"));
    assert_eq!(find("arm2.dq[5]").unwrap().unit, Some("m/s"));
    assert_eq!(find("arm2.dtau[5]").unwrap().unit, Some("N"));
    assert_eq!(find("arm2.dtau[4]").unwrap().unit, Some("N.m"));
    let link2 = find("link2").unwrap();
    assert!(
        link2.description.contains("1 = b_link1") && link2.description.contains("5 = b_link5"),
        "{}",
        link2.description
    );
}

#[test]
fn the_guid_covers_the_table_and_is_stable() {
    let spec = test_cell();
    let g = Table::for_cell(&spec).unwrap().guid().to_string();
    assert_eq!(g.len(), 38);
    assert_eq!(Table::for_cell(&spec).unwrap().guid(), g, "stable");
    assert_ne!(g, guid(), "differs from the PUMA FMU's");
    let mut other = test_cell();
    other.arms[1].chain.joint_names[2] = "renamed".into();
    assert_ne!(Table::for_cell(&other).unwrap().guid(), g);
    let mut other = test_cell();
    other.arms[0].base = Pose::from_xyz_rpy([0.0, 0.0, 0.01], [0.0; 3]);
    assert_ne!(Table::for_cell(&other).unwrap().guid(), g);
    let mut other = test_cell();
    other.guard.k3 = Some(-10.0);
    assert_ne!(Table::for_cell(&other).unwrap().guid(), g);
    let mut other = test_cell();
    other.arms[0] = arm(6, "a_", Pose::IDENTITY, false);
    assert_ne!(Table::for_cell(&other).unwrap().guid(), g);
    let mut other = test_cell();
    other.name = "another".into();
    assert_ne!(Table::for_cell(&other).unwrap().guid(), g);
}

#[test]
fn a_cell_the_guard_refuses_has_no_table() {
    let mut spec = test_cell();
    spec.guard.d0 = Some(-1.0);
    let e = Table::for_cell(&spec).unwrap_err();
    assert!(e.contains("d0"), "{e}");
}

#[test]
fn xyz_rpy_inverts_from_xyz_rpy() {
    let mut worst = 0.0f64;
    for i in 0..400 {
        let f = i as f64;
        let rpy = [
            (f * 0.731).sin() * 3.1,
            (f * 0.377).cos() * 1.55,
            (f * 1.113).sin() * 3.1,
        ];
        let p = Pose::from_xyz_rpy([f, -f, 0.5], rpy);
        let back = xyz_rpy(&p);
        let q = Pose::from_xyz_rpy([back[0], back[1], back[2]], [back[3], back[4], back[5]]);
        worst = worst.max((p.rot - q.rot).abs().max());
        assert_eq!(p.trans, q.trans);
    }
    // Gimbal lock: pitch exactly ±90°.
    for pitch in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
        let p = Pose::from_xyz_rpy([0.0; 3], [0.4, pitch, -1.0]);
        let b = xyz_rpy(&p);
        let q = Pose::from_xyz_rpy([0.0; 3], [b[3], b[4], b[5]]);
        worst = worst.max((p.rot - q.rot).abs().max());
    }
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn a_cells_xml_lists_the_table_with_its_units_and_identifier() {
    let t = Table::for_cell(&test_cell()).unwrap();
    let x = xml_of(&t);
    let doc = roxmltree::Document::parse(&x).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("guid"), Some(t.guid()));
    assert_eq!(root.attribute("modelName"), Some("test_pair"));
    let cs = root
        .children()
        .find(|n| n.has_tag_name("CoSimulation"))
        .unwrap();
    assert_eq!(cs.attribute("modelIdentifier"), Some("test_pair"));
    let units: Vec<&str> = root
        .descendants()
        .filter(|n| n.has_tag_name("Unit"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    let vars: Vec<_> = root
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
        .collect();
    assert_eq!(vars.len(), t.variable_count());
    for (i, (node, v)) in vars.iter().zip(t.variables()).enumerate() {
        assert_eq!(node.attribute("name"), Some(v.name.as_str()));
        assert_eq!(
            node.attribute("valueReference"),
            Some(i.to_string().as_str())
        );
        let ty = node.first_element_child().unwrap();
        assert_eq!(ty.tag_name().name(), v.signal.kind.name());
        if let Some(u) = ty.attribute("unit") {
            assert!(units.contains(&u), "unit {u} of {} is defined", v.name);
        }
    }
    assert!(units.contains(&"m/s"));
    let outputs = root
        .descendants()
        .find(|n| n.has_tag_name("Outputs"))
        .unwrap()
        .children()
        .filter(|n| n.is_element())
        .count();
    assert_eq!(outputs, 7 + 5 + 16 + 1 + 4 * (2 + 9 + 12 + 2));
    let mut odd = test_cell();
    odd.name = "7 odd-name".into();
    assert_eq!(
        model_identifier(&Table::for_cell(&odd).unwrap()),
        "_7_odd_name"
    );
}

// ---------------------------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------------------------

#[test]
fn cell_fmu_steps_equal_the_rust_api() {
    let spec = test_cell();
    let model = Model::from_cell(&spec).unwrap();
    let mut data = Data::new(&model);
    let s = CellSlave::new(&spec);
    assert_eq!(
        unsafe { fmi2SetupExperiment(s.c, 0, 0.0, 0.0, 0, 0.0) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2EnterInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    s.set_inputs(&inputs(0.0));
    // Initialization shows the response to the start inputs without a sample.
    let [q1, dq1, q2, dq2] = inputs(0.0);
    let (mut t1, mut t2) = (vec![0.0; 7], vec![0.0; 5]);
    let mut fresh = Data::new(&model);
    let o = guard::step_into(
        &model, &mut fresh, INIT_DT, &q1, &dq1, &q2, &dq2, &mut t1, &mut t2,
    )
    .unwrap();
    assert_eq!(
        s.outputs(),
        s.rust_outputs(&inputs(0.0), [&t1, &t2], &o, (&model, &mut fresh))
    );
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    let dt = 1e-2;
    let (mut pushed, mut touched, mut closest) = (false, false, f64::INFINITY);
    let links = [s.vr("link1"), s.vr("link2")];
    for k in 0..150 {
        let t = k as f64 * dt;
        let u = inputs(t);
        s.set_inputs(&u);
        assert_eq!(unsafe { fmi2DoStep(s.c, t, dt, 1) }, fmi2Status::fmi2OK);
        let [q1, dq1, q2, dq2] = &u;
        let o =
            guard::step_into(&model, &mut data, dt, q1, dq1, q2, dq2, &mut t1, &mut t2).unwrap();
        assert_eq!(
            s.outputs(),
            s.rust_outputs(&u, [&t1, &t2], &o, (&model, &mut data)),
            "t = {t}"
        );
        assert_eq!(s.get_integer(&links), vec![o.link1 as i32, o.link2 as i32]);
        pushed |= o.repulsion.force > 0.0 && t1.iter().any(|x| *x != 0.0);
        touched |= o.collision;
        closest = closest.min(o.distance);
    }
    assert!(
        pushed && closest < 0.3,
        "the sweep must bring the guard into action"
    );
    assert!(touched, "and into contact");
}

#[test]
fn base_parameters_move_the_arms() {
    let spec = test_cell();
    let s = CellSlave::new(&spec);
    assert_eq!(
        unsafe { fmi2SetupExperiment(s.c, 0, 0.0, 0.0, 0, 0.0) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2EnterInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    s.set_inputs(&inputs(0.5));
    let d = [s.vr("distance")];
    let near = s.get_real(&d)[0];
    assert_eq!(
        s.set_real(&[s.vr("arm2.base.x")], &[3.0]),
        fmi2Status::fmi2OK
    );
    let far = s.get_real(&d)[0];
    assert!(far > near + 1.5, "{far} vs {near}");
    // The same as the Rust API with that base.
    let mut moved = spec.clone();
    let b = xyz_rpy(&spec.arms[1].base);
    moved.arms[1].base = Pose::from_xyz_rpy([3.0, b[1], b[2]], [b[3], b[4], b[5]]);
    let model = Model::from_cell(&moved).unwrap();
    let [q1, _, q2, _] = inputs(0.5);
    let sep = guard::distance_only(
        &model,
        &mut Data::new(&model),
        &q1,
        &q2,
        crate::guard::DistanceMode::AllPairs,
    )
    .unwrap();
    assert!(
        (sep.distance - far).abs() < 1e-9,
        "{} vs {far}",
        sep.distance
    );
    assert_eq!(
        unsafe { fmi2ExitInitializationMode(s.c) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        s.set_real(&[s.vr("arm1.base.yaw")], &[1.0]),
        fmi2Status::fmi2Error
    );
    assert!(
        s.last_message().contains("arm1.base.yaw"),
        "{}",
        s.last_message()
    );
}

#[test]
fn wrong_lengths_names_and_values_are_refused_for_a_cell() {
    let s = CellSlave::new(&test_cell());
    s.init();
    let n = s.table.variable_count() as u32;
    let mut out = [0.0];
    assert_eq!(
        unsafe { fmi2GetReal(s.c, [n].as_ptr(), 1, out.as_mut_ptr()) },
        fmi2Status::fmi2Error
    );
    assert!(s
        .last_message()
        .contains(&format!("unknown value reference {n}")));
    assert_eq!(unsafe { fmi2Reset(s.c) }, fmi2Status::fmi2OK);
    s.init();
    let q = s.vr("arm2.q[5]");
    assert_eq!(s.set_real(&[q], &[f64::NAN]), fmi2Status::fmi2Error);
    assert!(
        s.last_message().contains("arm2.q[5]"),
        "{}",
        s.last_message()
    );
}

#[test]
fn cell_fmu_states_round_trip_and_another_fmus_state_is_refused() {
    let spec = test_cell();
    let s = CellSlave::new(&spec);
    s.init();
    let dt = 1e-2;
    let run = |s: &CellSlave, from: usize, to: usize| -> Vec<Vec<f64>> {
        (from..to)
            .map(|k| {
                let t = k as f64 * dt;
                s.set_inputs(&inputs(t));
                assert_eq!(unsafe { fmi2DoStep(s.c, t, dt, 0) }, fmi2Status::fmi2OK);
                s.outputs()
            })
            .collect()
    };
    run(&s, 0, 40);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2GetFMUstate(s.c, &mut state) },
        fmi2Status::fmi2OK
    );
    let ahead = run(&s, 40, 70);
    assert_eq!(unsafe { fmi2SetFMUstate(s.c, state) }, fmi2Status::fmi2OK);
    assert_eq!(run(&s, 40, 70), ahead);
    let mut size = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(s.c, state, &mut size) },
        fmi2Status::fmi2OK
    );
    let mut bytes = vec![0i8; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(s.c, state, bytes.as_mut_ptr(), size) },
        fmi2Status::fmi2OK
    );
    let other = CellSlave::new(&spec);
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut restored) },
        fmi2Status::fmi2OK
    );
    assert_eq!(
        unsafe { fmi2SetFMUstate(other.c, restored) },
        fmi2Status::fmi2OK
    );
    assert_eq!(run(&other, 40, 70), ahead);
    // Every single-byte corruption of a cell's state is refused too.
    for k in 0..size {
        let mut corrupt = bytes.clone();
        corrupt[k] ^= 0x10;
        let mut bad: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi2DeSerializeFMUstate(other.c, corrupt.as_ptr(), size, &mut bad) },
            fmi2Status::fmi2Error,
            "byte {k} was accepted"
        );
        assert!(bad.is_null());
    }

    // A PUMA state, serialized or in memory, is not a state of the cell's FMU, nor the other
    // way round.
    let puma_fmu = Fmu::puma("puma").unwrap();
    let puma = puma_fmu.component();
    let mut puma_state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2GetFMUstate(puma, &mut puma_state) },
        fmi2Status::fmi2OK
    );
    let mut puma_size = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(puma, puma_state, &mut puma_size) },
        fmi2Status::fmi2OK
    );
    assert_ne!(puma_size, size);
    let mut puma_bytes = vec![0i8; puma_size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(puma, puma_state, puma_bytes.as_mut_ptr(), puma_size) },
        fmi2Status::fmi2OK
    );
    let mut bad: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(other.c, puma_bytes.as_ptr(), puma_size, &mut bad) },
        fmi2Status::fmi2Error
    );
    assert!(other.last_message().contains("not a state of this FMU"));
    assert!(bad.is_null());
    assert_eq!(unsafe { fmi2Reset(other.c) }, fmi2Status::fmi2OK);
    assert_eq!(
        unsafe { fmi2SetFMUstate(other.c, puma_state) },
        fmi2Status::fmi2Error
    );
    assert!(
        other
            .last_message()
            .contains("belongs to the FMU with GUID"),
        "{}",
        other.last_message()
    );
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(puma, bytes.as_ptr(), size, &mut bad) },
        fmi2Status::fmi2Error
    );
    for (c, st) in [
        (s.c, &mut state),
        (other.c, &mut restored),
        (puma, &mut puma_state),
    ] {
        assert_eq!(unsafe { fmi2FreeFMUstate(c, st) }, fmi2Status::fmi2OK);
    }
}

#[test]
fn a_cell_fmu_of_any_pair_slot_count_is_recognized_by_its_guid() {
    for k in [0, 2, super::variables::MAX_FMU_PAIRS] {
        let table = Table::for_cell_with_pairs(&test_cell(), k).unwrap();
        assert_eq!(table.pair_slots(), k);
        let logger = Logger::new(callbacks(&Messages::default()), c"x".to_owned(), false);
        let inst = cell_instance(logger, test_cell(), table.guid()).unwrap();
        assert_eq!(inst.table().guid(), table.guid());
        assert_eq!(inst.table().pair_slots(), k);
    }
    assert!(Table::for_cell_with_pairs(&test_cell(), 17).is_err());
}

#[test]
fn cell_instance_refuses_a_guid_not_of_its_table() {
    let logger = Logger::new(callbacks(&Messages::default()), c"x".to_owned(), false);
    let e = cell_instance(logger, test_cell(), guid()).err().unwrap();
    assert!(e.contains("does not match the GUID"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// fmi2Instantiate and resources
// ---------------------------------------------------------------------------------------------

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("dag-fmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `fmi2Instantiate` with a GUID that is not the PUMA's and `location`; the log's messages.
fn instantiate_with(location: Option<&str>) -> (fmi2Component, Vec<String>) {
    let log = Messages::default();
    let cb = callbacks(&log);
    let loc = location.map(|l| CString::new(l).unwrap());
    let c = unsafe {
        fmi2Instantiate(
            c"cell".as_ptr(),
            FMI2_CO_SIMULATION,
            c"{00000000-0000-0000-0000-000000000001}".as_ptr(),
            loc.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    let m = log.lock().unwrap().iter().map(|m| m.2.clone()).collect();
    (c, m)
}

#[test]
fn instantiate_without_a_readable_cell_fails_with_the_reason() {
    let (c, m) = instantiate_with(None);
    assert!(c.is_null());
    assert!(
        m.last().unwrap().contains("fmuResourceLocation is NULL"),
        "{m:?}"
    );
    let dir = temp_dir("nores");
    let uri = format!("file://{}", dir.display());
    let (c, m) = instantiate_with(Some(&uri));
    assert!(c.is_null());
    let last = m.last().unwrap();
    assert!(
        last.contains("cannot be read") && last.contains("cell.toml: no such file"),
        "{last}"
    );
    std::fs::write(dir.join("cell.toml"), "name = [unclosed").unwrap();
    let (c, m) = instantiate_with(Some(&uri));
    assert!(c.is_null());
    assert!(m.last().unwrap().contains("cell.toml"), "{m:?}");
    let (c, m) = instantiate_with(Some("http://example.com/resources"));
    assert!(c.is_null());
    assert!(m.last().unwrap().contains("not a file: URI"), "{m:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn packing_copies_every_file_below_their_common_root_and_rewrites_the_cell_file() {
    let dir = temp_dir("pack");
    let cells = dir.join("cells");
    let robots = dir.join("data").join("robots");
    std::fs::create_dir_all(&cells).unwrap();
    std::fs::create_dir_all(robots.join("meshes")).unwrap();
    let cell_file = cells.join("pair.toml");
    std::fs::write(
        &cell_file,
        "name = \"pair\"\n\n[[arm]]\nurdf = \"../data/robots/r.urdf\"\nroot = \"base_link\"\n\n\
         [[arm]]\nurdf = \"../data/robots/r.urdf\"\nroot = \"base_link\"\nxyz = [1.0, 0.5, 0.0]\n\n\
         [packages]\nr = \"../data/robots\"\n",
    )
    .unwrap();
    std::fs::write(robots.join("r.urdf"), "<robot name=\"r\"/>").unwrap();
    std::fs::write(robots.join("meshes").join("l1.stl"), b"solid\nendsolid\n").unwrap();
    let mut spec = test_cell();
    spec.files = vec![
        cell_file.clone(),
        robots.join("r.urdf"),
        robots.join("meshes/../meshes/l1.stl"),
    ];
    let files = pack(&spec).unwrap();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "resources/cell.toml",
            "resources/files/cells/pair.toml",
            "resources/files/data/robots/r.urdf",
            "resources/files/data/robots/meshes/l1.stl",
        ]
    );
    assert_eq!(files[2].1, b"<robot name=\"r\"/>");
    let rewritten: toml::Table = std::str::from_utf8(&files[0].1).unwrap().parse().unwrap();
    let original: toml::Table = std::fs::read_to_string(&cell_file)
        .unwrap()
        .parse()
        .unwrap();
    let arms = rewritten["arm"].as_array().unwrap();
    assert_eq!(arms[0]["urdf"].as_str(), Some("files/data/robots/r.urdf"));
    assert_eq!(
        arms[1]["root"].as_str(),
        Some("base_link"),
        "names are kept"
    );
    assert_eq!(arms[1]["xyz"], original["arm"][1]["xyz"]);
    assert_eq!(
        rewritten["packages"]["r"].as_str(),
        Some("files/data/robots")
    );
    assert_eq!(rewritten["name"], original["name"]);
    // Relative paths resolve from resources/ as they did from the cell file.
    let unpacked = dir.join("unpacked");
    for (n, b) in &files {
        let p = unpacked.join(n);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b).unwrap();
    }
    let res = unpacked.join("resources");
    assert_eq!(
        std::fs::read(res.join("files/data/robots/r.urdf")).unwrap(),
        std::fs::read(robots.join("r.urdf")).unwrap()
    );
    spec.files = vec![dir.join("missing.toml")];
    assert!(pack(&spec).unwrap_err().contains("missing.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// The sample path allocates nothing
// ---------------------------------------------------------------------------------------------

// The tests' counting allocator, in the library's own test build.
#[path = "../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCATIONS, ARMED};

#[test]
fn the_counter_sees_allocations_on_the_armed_thread() {
    let before = ALLOCATIONS.with(Cell::get);
    ARMED.with(|a| a.set(true));
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    ARMED.with(|a| a.set(false));
    assert_eq!(v.len(), 3);
    assert!(ALLOCATIONS.with(Cell::get) > before);
}

/// `fmi2SetReal` of the inputs, `fmi2DoStep`, `fmi2GetReal` of the Real outputs and
/// `fmi2GetInteger` of the links on a cell instance without a logger, in and out of contact.
#[test]
fn cell_fmu_sample_path_never_allocates() {
    let spec = test_cell();
    let table = Table::for_cell(&spec).unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let inst = cell_instance(Logger::new(cb, c"a".to_owned(), false), spec, table.guid()).unwrap();
    // SAFETY: a fresh instance of the cell's FMU, owned by the driver from here on.
    let fmu =
        unsafe { Fmu::from_raw(Box::into_raw(Box::new(inst)) as fmi2Component, &table) }.unwrap();
    fmu.initialize().unwrap();
    let find = |n: &str| table.variables().iter().find(|v| v.name == n).unwrap().vr;
    let int_vr = [find("link1"), find("link2"), find("gjk_calls")];
    let samples: Vec<[Vec<f64>; 4]> = (0..300).map(|k| inputs(k as f64 * 5e-3)).collect();
    let (mut y, mut links) = (vec![0.0; fmu.real_output_vrs().len()], [0i32; 3]);
    let distance = fmu
        .real_output_vrs()
        .iter()
        .position(|&vr| vr == find("distance"))
        .unwrap();
    let (mut contacts, mut apart) = (0, 0);
    let before = ALLOCATIONS.with(Cell::get);
    ARMED.with(|a| a.set(true));
    for (k, u) in samples.iter().enumerate() {
        assert_eq!(fmu.sample_into(k as f64 * 5e-3, 5e-3, u, &mut y), Ok(()));
        assert_eq!(fmu.get_integer(&int_vr, &mut links), Ok(()));
        if y[distance] == 0.0 {
            contacts += 1;
        } else {
            apart += 1;
        }
    }
    ARMED.with(|a| a.set(false));
    let n = ALLOCATIONS.with(Cell::get) - before;
    drop(fmu);
    assert_eq!(n, 0, "{n} allocations on the cell FMU's sample path");
    assert!(contacts > 0 && apart > 0, "{contacts} / {apart}");
}

#[test]
fn the_puma_instance_still_reads_no_resources() {
    // A PUMA FMU's GUID never looks at fmuResourceLocation, even a bogus one.
    let log = Messages::default();
    let cb = callbacks(&log);
    let g = CString::new(guid()).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"puma".as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            c"http://nowhere".as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null());
    unsafe { fmi2FreeInstance(c) };
}

/// A shipped cell end to end in-process: packed as `cargo fmu --cell` packs it, unpacked into
/// a directory whose name needs percent-encoding, instantiated from its `file:` URI through
/// `fmi2Instantiate`, and stepped against the Rust API.
#[test]
fn a_packed_shipped_cell_instantiates_from_its_resources_and_equals_the_rust_api() {
    let cell_file = concat!(env!("CARGO_MANIFEST_DIR"), "/cells/ur5_pair.toml");
    let spec = crate::cell::load(std::path::Path::new(cell_file)).unwrap();
    let table = Table::for_cell(&spec).unwrap();
    let dir = temp_dir("e2e").join("unpacked fmu #1");
    for (name, bytes) in pack(&spec).unwrap() {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    let uri = format!(
        "file://{}",
        dir.join("resources")
            .display()
            .to_string()
            .replace('%', "%25")
            .replace(' ', "%20")
            .replace('#', "%23")
    );
    let log = Messages::default();
    let cb = callbacks(&log);
    let (g, loc) = (
        CString::new(table.guid()).unwrap(),
        CString::new(uri).unwrap(),
    );
    let c = unsafe {
        fmi2Instantiate(
            c"ur5".as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            loc.as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    // SAFETY: NULL or a fresh instance of the cell's FMU, owned by the driver from here on.
    let fmu = unsafe { Fmu::from_raw(c, &table) }
        .unwrap_or_else(|e| panic!("{e}: {:?}", log.lock().unwrap()));
    fmu.initialize().unwrap();
    let model = Model::from_cell(&spec).unwrap();
    let mut data = Data::new(&model);
    let (mut t1, mut t2) = ([0.0; 6], [0.0; 6]);
    let mut y = vec![0.0; fmu.real_output_vrs().len()];
    let mut closest = f64::INFINITY;
    let dt = 1e-2;
    for k in 0..200 {
        let t = k as f64 * dt;
        // Shoulder lift of arm 1 sweeping towards arm 2 and back, arm 2 still.
        let q1 = [0.0, -1.57 + 1.2 * (0.8 * t).sin(), 0.3, 0.0, 0.0, 0.0];
        let dq1 = [0.0, 1.2 * 0.8 * (0.8 * t).cos(), 0.0, 0.0, 0.0, 0.0];
        let q2 = [0.0, -1.2, 0.4, 0.0, 0.0, 0.0];
        let u = [q1, dq1, q2, [0.0; 6]];
        fmu.sample_into(t, dt, &u, &mut y).unwrap();
        let o = guard::step_into(
            &model, &mut data, dt, &q1, &dq1, &q2, &[0.0; 6], &mut t1, &mut t2,
        )
        .unwrap();
        let want = Sample {
            inputs: slices(&u),
            dtau: [&t1, &t2],
            output: &o,
            pairs: None,
        };
        let want = want.real_outputs_after(&table, &model, &mut data);
        assert_eq!(y, want.unwrap(), "t = {t}");
        closest = closest.min(o.distance);
    }
    drop(fmu);
    assert!(closest < spec.guard.d0.unwrap_or(0.3), "{closest}");
    std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
}

#[test]
fn committed_cell_model_descriptions_match_their_tables() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for entry in std::fs::read_dir(root.join("cells")).unwrap() {
        let path = entry.unwrap().path();
        if !path.extension().is_some_and(|x| x == "toml") {
            continue;
        }
        let spec = crate::cell::load(&path).unwrap();
        let table = Table::for_cell(&spec).unwrap();
        let xml_path = root.join(format!("modelDescription/{}.xml", model_identifier(&table)));
        let committed = std::fs::read_to_string(&xml_path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}: run `cargo fmu --cell {}`",
                xml_path.display(),
                path.display()
            )
        });
        assert!(
            committed == xml_of(&table),
            "{} differs from the cell's variable table: run `cargo fmu --cell {}`",
            xml_path.display(),
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 3, "the shipped cells");
}
