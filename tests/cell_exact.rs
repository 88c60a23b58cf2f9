//! On every shipped cell: every body lies inside its computed coarse model (the property that
//! makes the coarse stage a lower bound), so the hierarchical search returns exactly the
//! all-pairs answer on random configurations.

mod common;

use common::{cell_config, cell_model, Rng, CELLS};
use dual_arm_guard::geometry::primitives::Coarse;
use dual_arm_guard::geometry::shape::Shape;
use dual_arm_guard::guard::{self, Body, Data, DistanceMode, Model, Owner};
use dual_arm_guard::Vec3;

/// Whether `p` lies inside `c`, with `tol` of slack (m). Written from the definition (segment
/// ⊕ elliptic disc, or ball), independently of the fitting code.
fn inside(c: &Coarse, p: &Vec3, tol: f64) -> bool {
    match c {
        Coarse::Sphere(s) => (p - s.center).norm() <= s.radius + tol,
        Coarse::Cylinder(e) => {
            let a = e.p1 - e.p0;
            let t = if a.norm_squared() > 0.0 {
                ((p - e.p0).dot(&a) / a.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let r = p - (e.p0 + a * t);
            // The part of r along the axis (beyond the segment's ends) must vanish.
            let axis = if a.norm() > 0.0 {
                a.normalize()
            } else {
                e.e1.cross(&e.e2)
            };
            let along = r.dot(&axis);
            let (u, w) = (r.dot(&e.e1), r.dot(&e.e2));
            let radial = (u / (e.l + tol)).powi(2) + (w / (e.s + tol)).powi(2);
            along.abs() <= tol && radial <= 1.0
        }
    }
}

/// Points of the body in its frame: hull or box vertices; a curved primitive densely sampled.
fn body_points(b: &Body) -> Vec<Vec3> {
    match &b.primitive {
        None => b.vertices.clone(),
        Some((shape, pose)) => {
            let n = if matches!(shape, Shape::Sphere { .. }) {
                96
            } else {
                720
            };
            shape
                .sample_points(n)
                .iter()
                .map(|p| pose.apply(p))
                .collect()
        }
    }
}

#[test]
fn every_body_of_every_cell_lies_inside_its_coarse_model() {
    for name in CELLS {
        let m = cell_model(name);
        let mut checked = 0;
        for owner in [Owner::Arm1, Owner::Arm2, Owner::Obstacle] {
            for i in 0..m.body_count(owner) {
                let b = m.body(owner, i);
                for p in body_points(b) {
                    assert!(
                        inside(&b.coarse, &p, 1e-12 * (1.0 + p.norm())),
                        "{name}: {} body {i} ({}): {p:?} outside {:?}",
                        owner_name(owner),
                        m.body_name(owner, i),
                        b.coarse
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{name}: only {checked} points");
    }
}

fn owner_name(o: Owner) -> &'static str {
    match o {
        Owner::Arm1 => "arm 1",
        Owner::Arm2 => "arm 2",
        Owner::Obstacle => "obstacle",
    }
}

fn modes_agree(m: &Model, configs: usize, seed: u64) -> (usize, f64) {
    let (mut dh, mut da) = (Data::new(m), Data::new(m));
    let mut rng = Rng(seed);
    let (mut contacts, mut calls) = (0, 0u64);
    for _ in 0..configs {
        let (q1, q2) = (cell_config(m, 0, &mut rng), cell_config(m, 1, &mut rng));
        let h = guard::distance_only(m, &mut dh, &q1, &q2, DistanceMode::Hierarchical).unwrap();
        let a = guard::distance_only(m, &mut da, &q1, &q2, DistanceMode::AllPairs).unwrap();
        assert!(
            (h.distance - a.distance).abs() <= 1e-12 && h.pair == a.pair,
            "{}: modes disagree at {q1:?} {q2:?}:\n{h:?}\n{a:?}",
            m.name()
        );
        assert_eq!(h.collision, a.collision);
        if !h.collision {
            assert!((h.p1 - a.p1).norm() <= 1e-12 && (h.p2 - a.p2).norm() <= 1e-12);
        }
        contacts += usize::from(h.collision);
        calls += u64::from(h.gjk_calls);
    }
    (contacts, calls as f64 / configs as f64)
}

#[test]
fn hierarchical_equals_all_pairs_on_every_cell() {
    for (k, name) in CELLS.iter().enumerate() {
        let m = cell_model(name);
        let (contacts, calls) = modes_agree(&m, 10_000, 100 + k as u64);
        eprintln!(
            "{name}: {} pairs, {calls:.2} GJK calls per query, {contacts} contacts in 10⁴",
            m.pair_count()
        );
        assert!(
            calls < m.pair_count() as f64,
            "{name}: the coarse stage pruned nothing"
        );
    }
}

#[test]
fn the_ur5_table_is_checked_against_both_arms_and_the_filtered_pairs_never_reported() {
    let m = cell_model("ur5_pair");
    assert_eq!(m.obstacles().len(), 1);
    assert_eq!(m.obstacles()[0].name, "table");
    let (n1, n2) = (m.body_count(Owner::Arm1), m.body_count(Owner::Arm2));
    // Every arm-arm pair, and the table with every body but the two filtered shoulders.
    assert_eq!(m.pair_count(), n1 * n2 + n1 + n2 - 2);
    // The filtered pair is not even in the list of pairs the search computes.
    for p in m.pairs() {
        let names = (
            m.body_name(p.side1.0, p.side1.1 as usize),
            m.body_name(p.side2.0, p.side2.1 as usize),
        );
        assert_ne!(names, ("shoulder_link", "table"));
        assert_ne!(names, ("table", "shoulder_link"));
    }
    let mut d = Data::new(&m);
    let mut rng = Rng(7);
    let mut table = [0usize; 2];
    for _ in 0..5000 {
        let (q1, q2) = (cell_config(&m, 0, &mut rng), cell_config(&m, 1, &mut rng));
        for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
            let s = guard::distance_only(&m, &mut d, &q1, &q2, mode).unwrap();
            let names = (
                m.body_name(s.owner1, s.body1),
                m.body_name(s.owner2, s.body2),
            );
            assert!(
                names != ("shoulder_link", "table") && names != ("table", "shoulder_link"),
                "{s:?}"
            );
            match (s.owner1, s.owner2) {
                (Owner::Arm1, Owner::Obstacle) => table[0] += 1,
                (Owner::Obstacle, Owner::Arm2) => table[1] += 1,
                (Owner::Arm1, Owner::Arm2) => {}
                other => panic!("sides {other:?}"),
            }
        }
    }
    assert!(
        table[0] > 100 && table[1] > 100,
        "table closest to arm 1 / arm 2: {table:?}"
    );
}
