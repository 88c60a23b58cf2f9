//! Coarse models fitted to boxes, cylinders, spheres and hulls: containment against an
//! independent membership test, the coarse bound against GJK on the exact shapes, and tightness
//! against the analytic models.

use dual_arm_guard::geometry::fit::{coarse_model, coarse_model_of_points, mean_half_width};
use dual_arm_guard::geometry::gjk::{distance, GjkConfig, GjkStatus};
use dual_arm_guard::geometry::primitives::{coarse_bound, least_area_ellipse, Coarse};
use dual_arm_guard::geometry::shape::{Shape, WorldShape};
use dual_arm_guard::robot::chain::Pose;
use dual_arm_guard::{Mat3, Vec3};

mod common;
use common::Rng;

use std::f64::consts::{PI, SQRT_2, TAU};

/// Model coordinates of `p` by solving `p − p0 = t (p1 − p0) + x e1 + y e2` (a 3×3 solve, not
/// the projections `Coarse::contains` uses), or `None` for a sphere.
fn model_coords(m: &Coarse, p: &Vec3) -> Option<(f64, f64, f64)> {
    match m {
        Coarse::Sphere(_) => None,
        Coarse::Cylinder(c) => {
            let a = Mat3::from_columns(&[c.p1 - c.p0, c.e1, c.e2]);
            let inv = a.try_inverse().expect("model frame is not degenerate");
            let k = inv * (p - c.p0);
            Some((k.x, k.y, k.z))
        }
    }
}

/// Independent membership: `t ∈ [0, 1]` and `(x/l)² + (y/s)² ≤ 1`, or the sphere's distance.
fn inside(m: &Coarse, p: &Vec3) -> bool {
    match m {
        Coarse::Sphere(s) => (p - s.center).norm() <= s.radius,
        Coarse::Cylinder(c) => {
            let (t, x, y) = model_coords(m, p).unwrap();
            (0.0..=1.0).contains(&t) && (x / c.l).powi(2) + (y / c.s).powi(2) <= 1.0
        }
    }
}

/// The struct invariants every fitted model must satisfy.
fn check_invariants(m: &Coarse) {
    match m {
        Coarse::Sphere(s) => {
            assert!(
                s.radius >= 0.0 && s.center.iter().all(|v| v.is_finite()),
                "{m:?}"
            )
        }
        Coarse::Cylinder(c) => {
            let d = c.p1 - c.p0;
            assert!(d.norm() > 0.0, "grown segments have positive length: {m:?}");
            let u = d.normalize();
            assert!((c.e1.norm() - 1.0).abs() < 1e-12, "{m:?}");
            assert!((c.e2.norm() - 1.0).abs() < 1e-12, "{m:?}");
            assert!(c.e1.dot(&c.e2).abs() < 1e-12, "{m:?}");
            assert!(
                c.e1.dot(&u).abs() < 1e-9 && c.e2.dot(&u).abs() < 1e-9,
                "{m:?}"
            );
            assert!(c.l >= c.s && c.s > 0.0, "{m:?}");
        }
    }
}

fn random_pose(rng: &mut Rng, reach: f64) -> Pose {
    Pose {
        rot: *rng.rotation().matrix(),
        trans: rng.vec(reach),
    }
}

fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (rng.range(lo.ln(), hi.ln())).exp()
}

/// A random point cloud of one of several kinds, at `scale`.
fn random_cloud(rng: &mut Rng, kind: usize, scale: f64) -> Vec<Vec3> {
    let n = 4 + (rng.next_u64() % 60) as usize;
    let aniso = Vec3::new(1.0, rng.range(0.05, 1.0), rng.range(0.01, 1.0)) * scale;
    let r = *rng.rotation().matrix();
    let off = rng.vec(scale);
    let pts: Vec<Vec3> = match kind {
        // General 3-D cloud.
        0 => (0..n).map(|_| rng.vec(1.0).component_mul(&aniso)).collect(),
        // Flat (coplanar).
        1 => (0..n)
            .map(|_| {
                let mut p = rng.vec(1.0).component_mul(&aniso);
                p.z = 0.0;
                p
            })
            .collect(),
        // Collinear.
        2 => (0..n)
            .map(|_| Vec3::new(rng.range(-1.0, 1.0) * scale, 0.0, 0.0))
            .collect(),
        // A single point (repeated).
        3 => vec![Vec3::zeros(); 1 + n % 3],
        // Two points.
        4 => vec![rng.vec(scale), rng.vec(scale)],
        // Points on a sphere (the sphere candidate should win).
        5 => (0..n).map(|_| rng.direction() * scale).collect(),
        // A coplanar grid with duplicates.
        _ => (0..n)
            .map(|i| Vec3::new((i % 5) as f64, (i / 5 % 3) as f64, 0.0) * scale)
            .collect(),
    };
    pts.iter().map(|p| r * p + off).collect()
}

#[test]
fn hull_models_contain_every_vertex() {
    let mut rng = Rng(11);
    let mut kinds = [[0usize; 2]; 7];
    for case in 0..420 {
        let kind = case % 7;
        let scale = log_uniform(&mut rng, 1e-4, 1e3);
        let local = random_cloud(&mut rng, kind, scale);
        let origin = random_pose(&mut rng, 2.0 * scale);
        let shape = Shape::Hull {
            vertices: local.clone(),
        };
        let m = coarse_model(&shape, &origin);
        check_invariants(&m);
        for p in &local {
            let w = origin.apply(p);
            assert!(inside(&m, &w), "case {case} kind {kind}: {w} outside {m:?}");
            assert!(m.contains(&w, 0.0), "case {case}: contains disagrees");
        }
        // Fitting the placed points directly is the same computation.
        let placed: Vec<Vec3> = local.iter().map(|p| origin.apply(p)).collect();
        assert_eq!(coarse_model_of_points(&placed), m, "deterministic");
        kinds[kind][usize::from(matches!(m, Coarse::Sphere(_)))] += 1;
        // Tight enough to be useful: no farther than the bounding sphere about the centroid.
        let c = placed.iter().sum::<Vec3>() / placed.len() as f64;
        let far = placed.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
        assert!(
            m.max_reach() <= 2.0 * far + 1e-9 * scale + 1e-14,
            "case {case}: reach {} vs {far}",
            m.max_reach()
        );
    }
    println!("cloud kind: [cylinders, spheres] = {kinds:?}");
    // Points on a sphere must give spheres most of the time, elongated clouds cylinders.
    assert!(kinds[5][1] > kinds[5][0], "{kinds:?}");
    assert!(
        kinds[2][0] > 0 && kinds[2][1] == 0,
        "collinear clouds are segments: {kinds:?}"
    );
}

#[test]
fn box_models_contain_the_corners() {
    let mut rng = Rng(12);
    for case in 0..2000 {
        let scale = log_uniform(&mut rng, 1e-4, 1e3);
        let half = Vec3::new(
            rng.range(0.01, 1.0),
            rng.range(0.01, 1.0),
            rng.range(0.01, 1.0),
        ) * scale;
        let shape = Shape::Box { half };
        let origin = random_pose(&mut rng, 3.0 * scale);
        let m = coarse_model(&shape, &origin);
        check_invariants(&m);
        for p in shape.sample_points(0) {
            let w = origin.apply(&p);
            assert!(inside(&m, &w), "case {case}: corner {w} outside {m:?}");
        }
    }
}

/// Whether the placed cylinder (end-disc centres `c±`, axis `w`, radius `r`) is inside `m`,
/// analytically: a disc is inside a convex set iff its support is below the set's along every
/// direction; for an elliptic cylinder with a parallel axis that is the end discs' supports in
/// the cross-section, `n·c + r ≤ √(l² n₁² + s² n₂²)`, over 3600 directions `n` of the plane.
fn cylinder_inside(m: &Coarse, ends: [Vec3; 2], w: &Vec3, r: f64) -> bool {
    match m {
        Coarse::Sphere(s) => ends.iter().all(|c| {
            let d = c - s.center;
            let along = d.dot(w);
            let across = (d - w * along).norm();
            (along * along + (across + r) * (across + r)).sqrt() <= s.radius
        }),
        Coarse::Cylinder(c) => {
            let u = (c.p1 - c.p0).normalize();
            assert!(u.cross(w).norm() < 1e-9, "model axis not parallel: {m:?}");
            ends.iter().all(|e| {
                let (t, x, y) = model_coords(m, e).unwrap();
                (0.0..=1.0).contains(&t)
                    && (0..3600).all(|k| {
                        let phi = k as f64 * TAU / 3600.0;
                        let (n1, n2) = (phi.cos(), phi.sin());
                        n1 * x + n2 * y + r <= (c.l * n1).hypot(c.s * n2)
                    })
            })
        }
    }
}

#[test]
fn cylinder_and_sphere_models_contain_the_shape() {
    let mut rng = Rng(13);
    for case in 0..600 {
        let scale = log_uniform(&mut rng, 1e-4, 1e3);
        let (radius, half_length) = (rng.range(0.01, 1.0) * scale, rng.range(0.01, 1.0) * scale);
        let shape = Shape::Cylinder {
            radius,
            half_length,
        };
        let origin = random_pose(&mut rng, 3.0 * scale);
        let m = coarse_model(&shape, &origin);
        check_invariants(&m);
        for p in shape.sample_points(720) {
            let w = origin.apply(&p);
            assert!(inside(&m, &w), "case {case}: rim {w} outside {m:?}");
        }
        let axis = origin.rot * Vec3::z();
        let ends = [-half_length, half_length].map(|z| origin.apply(&Vec3::new(0.0, 0.0, z)));
        assert!(cylinder_inside(&m, ends, &axis, radius), "case {case}");

        let sphere = Shape::Sphere { radius };
        let m = coarse_model(&sphere, &origin);
        check_invariants(&m);
        match m {
            Coarse::Sphere(s) => {
                assert!(
                    (s.center - origin.trans).norm() + radius <= s.radius,
                    "{case}"
                );
                assert!(
                    s.radius - radius <= 1e-9 * scale,
                    "a sphere's model is itself"
                );
            }
            _ => panic!("a sphere's model is a sphere: {m:?}"),
        }
        for p in sphere.sample_points(64) {
            assert!(inside(&m, &origin.apply(&p)));
        }
    }
}

#[test]
fn degenerate_input_never_panics() {
    let id = Pose::IDENTITY;
    let empty = coarse_model(&Shape::Hull { vertices: vec![] }, &id);
    assert_eq!(empty.max_reach(), 0.0);
    let nan = coarse_model_of_points(&[Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros()]);
    assert_eq!(
        nan.max_reach(),
        f64::INFINITY,
        "non-finite input gets an unbounded model"
    );
    for s in [1e-300, 1e-150, 1e150, 1e300] {
        let pts = [
            Vec3::new(s, 0.0, 0.0),
            Vec3::new(-s, 0.5 * s, 0.0),
            Vec3::zeros(),
        ];
        let m = coarse_model_of_points(&pts);
        assert!(pts.iter().all(|p| m.contains(p, 0.0)), "{s}: {m:?}");
        assert!(m.max_reach().is_finite(), "{s}: {m:?}");
        let b = coarse_model(
            &Shape::Box {
                half: Vec3::repeat(s),
            },
            &id,
        );
        assert!(b.max_reach().is_finite(), "{s}: {b:?}");
    }
    let single = coarse_model_of_points(&[Vec3::new(1.0, 2.0, 3.0)]);
    assert!(single.contains(&Vec3::new(1.0, 2.0, 3.0), 0.0));
    assert!(single.max_reach() < 1e-9, "{single:?}");
    let bad_pose = Pose {
        rot: Mat3::from_element(f64::NAN),
        trans: Vec3::zeros(),
    };
    let m = coarse_model(&Shape::Sphere { radius: 1.0 }, &bad_pose);
    assert_eq!(m.max_reach(), f64::INFINITY);
}

/// A random shape for the pair test: box, cylinder, sphere or a hull of a random cloud.
fn random_shape(rng: &mut Rng) -> Shape {
    let s = log_uniform(rng, 0.02, 0.5);
    match rng.next_u64() % 4 {
        0 => Shape::Box {
            half: Vec3::new(
                rng.range(0.1, 1.0),
                rng.range(0.1, 1.0),
                rng.range(0.1, 1.0),
            ) * s,
        },
        1 => Shape::Cylinder {
            radius: rng.range(0.1, 1.0) * s,
            half_length: rng.range(0.1, 1.0) * s,
        },
        2 => Shape::Sphere {
            radius: rng.range(0.1, 1.0) * s,
        },
        _ => {
            let kind = (rng.next_u64() % 3) as usize;
            Shape::Hull {
                vertices: random_cloud(rng, kind, s),
            }
        }
    }
}

#[test]
fn coarse_bound_is_below_the_exact_distance() {
    let mut rng = Rng(14);
    let cfg = GjkConfig::default();
    let shapes: Vec<(Shape, Pose)> = (0..300)
        .map(|_| (random_shape(&mut rng), random_pose(&mut rng, 0.2)))
        .collect();
    let models: Vec<Coarse> = shapes.iter().map(|(s, o)| coarse_model(s, o)).collect();
    let (mut positive, mut worst_slack, mut curved_iters, mut curved_max) = (0, 0.0f64, 0u64, 0);
    let (mut curved, mut capped) = (0, 0);
    let pairs = 12_000;
    let (mut near, mut near_positive, mut best_slack) = (0, 0, f64::INFINITY);
    for pair in 0..pairs {
        let i = (rng.next_u64() % shapes.len() as u64) as usize;
        let j = (rng.next_u64() % shapes.len() as u64) as usize;
        let (w1, mut w2) = (random_pose(&mut rng, 0.3), random_pose(&mut rng, 0.3));
        let (s1, o1) = &shapes[i];
        let (s2, o2) = &shapes[j];
        let query = |w1: &Pose, w2: &Pose| {
            let (p1, p2) = (w1.compose(o1), w2.compose(o2));
            let mut b1 = vec![Vec3::zeros(); s1.vertex_count()];
            let mut b2 = vec![Vec3::zeros(); s2.vertex_count()];
            let ws1 = WorldShape::place(s1, p1.rot, p1.trans, &mut b1);
            let ws2 = WorldShape::place(s2, p2.rot, p2.trans, &mut b2);
            let d = distance(&ws1, &ws2, &cfg);
            let m1 = models[i].transformed(&w1.rot, &w1.trans);
            let m2 = models[j].transformed(&w2.rot, &w2.trans);
            (d, coarse_bound(&m1, &m2))
        };
        let (mut d, mut cb) = query(&w1, &w2);
        // Every other pair is slid along its witness direction to within 1 cm of contact,
        // where a model that leaves part of its body outside would show.
        let slide = pair % 2 == 1 && d.distance > 0.0;
        if slide {
            let gap = rng.range(0.0, 0.01);
            w2.trans += (d.p1 - d.p2) * (1.0 - gap / d.distance);
            (d, cb) = query(&w1, &w2);
            if d.distance < 0.011 {
                near += 1;
                near_positive += usize::from(cb.bound > 0.0);
            }
        }
        assert!(
            cb.bound <= d.distance + 1e-9,
            "bound {} > distance {} for {s1:?} / {s2:?}",
            cb.bound,
            d.distance
        );
        if cb.bound > 0.0 {
            positive += 1;
            worst_slack = worst_slack.max(d.distance - cb.bound);
            best_slack = best_slack.min(d.distance - cb.bound);
        }
        let is_curved = |s: &Shape| matches!(s, Shape::Cylinder { .. } | Shape::Sphere { .. });
        if is_curved(s1) || is_curved(s2) {
            curved += 1;
            curved_iters += u64::from(d.iterations);
            curved_max = curved_max.max(d.iterations);
            capped += usize::from(d.status == GjkStatus::MaxIterations);
        }
    }
    println!(
        "{pairs} pairs: {positive} positive bounds (slack from {best_slack:.2e} to {worst_slack:.4} m); \
         {near} slid to within 1 cm of contact, {near_positive} of them with a positive bound; \
         {curved} with a curved shape: mean {:.1} / max {curved_max} GJK iterations \
         (cap {}), {capped} ended at the cap",
        curved_iters as f64 / curved.max(1) as f64,
        cfg.max_iterations
    );
    // Not vacuous: most separated pairs get a useful (positive) bound.
    assert!(positive > pairs / 4, "{positive}");
    assert!(near > pairs / 3, "{near}");
}

/// Prism over a regular `n`-gon of circumradius `rho` around the cylinder's axis.
fn prism(r: &Mat3, t: &Vec3, rho: f64, h: f64, n: usize) -> Vec<Vec3> {
    let mut v = Vec::with_capacity(2 * n);
    for z in [-h, h] {
        for k in 0..n {
            let a = k as f64 * TAU / n as f64;
            v.push(r * Vec3::new(rho * a.cos(), rho * a.sin(), z) + t);
        }
    }
    v
}

#[test]
fn exact_cylinder_distance_is_between_inscribed_and_circumscribed_prisms() {
    let mut rng = Rng(15);
    let cfg = GjkConfig::default();
    let n = 720;
    let grow = 1.0 / (PI / n as f64).cos();
    let (mut max_iter, mut capped, mut total) = (0, 0, 0u64);
    for case in 0..300 {
        let cyl: Vec<(f64, f64, Pose)> = (0..2)
            .map(|_| {
                (
                    rng.range(0.02, 0.3),
                    rng.range(0.02, 0.3),
                    random_pose(&mut rng, 0.5),
                )
            })
            .collect();
        let shapes: Vec<Shape> = cyl
            .iter()
            .map(|&(radius, half_length, _)| Shape::Cylinder {
                radius,
                half_length,
            })
            .collect();
        let (mut e1, mut e2) = (Vec::new(), Vec::new());
        let ws1 = WorldShape::place(&shapes[0], cyl[0].2.rot, cyl[0].2.trans, &mut e1);
        let ws2 = WorldShape::place(&shapes[1], cyl[1].2.rot, cyl[1].2.trans, &mut e2);
        let exact = distance(&ws1, &ws2, &cfg);
        max_iter = max_iter.max(exact.iterations);
        total += u64::from(exact.iterations);
        capped += usize::from(exact.status == GjkStatus::MaxIterations);
        let poly =
            |k: usize, f: f64| prism(&cyl[k].2.rot, &cyl[k].2.trans, cyl[k].0 * f, cyl[k].1, n);
        let inner = distance(poly(0, 1.0).as_slice(), poly(1, 1.0).as_slice(), &cfg);
        let outer = distance(poly(0, grow).as_slice(), poly(1, grow).as_slice(), &cfg);
        assert!(
            outer.distance <= exact.distance + 1e-9 && exact.distance <= inner.distance + 1e-9,
            "case {case}: {} ≤ {} ≤ {}",
            outer.distance,
            exact.distance,
            inner.distance
        );
    }
    println!(
        "cylinder pairs: mean {:.1} / max {max_iter} GJK iterations (cap {}), {capped} at the cap",
        total as f64 / 300.0,
        cfg.max_iterations
    );
}

#[test]
fn box_and_cylinder_models_are_the_analytic_ones() {
    let mut rng = Rng(16);
    for case in 0..500 {
        let a = rng.range(0.1, 1.0);
        let (b, c) = (a * rng.range(0.05, 0.6), a * rng.range(0.05, 0.6));
        let (b, c) = (b.max(c), b.min(c));
        let mut half = Vec3::new(a, b, c);
        // Put the long side on a random frame axis.
        let k = (rng.next_u64() % 3) as usize;
        half.swap_rows(0, k);
        let origin = random_pose(&mut rng, 1.0);
        let m = coarse_model(&Shape::Box { half }, &origin);
        let Coarse::Cylinder(cy) = m else {
            panic!("case {case}: an elongated box gets a cylinder, not {m:?}");
        };
        let (l, s) = least_area_ellipse(b, c);
        assert!((m.max_reach() - SQRT_2 * b).abs() < 1e-9, "case {case}");
        assert!(
            (cy.l - l).abs() < 1e-9 && (cy.s - s).abs() < 1e-9,
            "case {case}"
        );
        assert!(
            ((cy.p1 - cy.p0).norm() - 2.0 * a).abs() < 1e-9,
            "case {case}"
        );
        let axis = origin.rot.column(k).into_owned();
        assert!((cy.p1 - cy.p0).normalize().cross(&axis).norm() < 1e-12);

        let (r, h) = (rng.range(0.01, 1.0), rng.range(0.01, 1.0));
        let m = coarse_model(
            &Shape::Cylinder {
                radius: r,
                half_length: h,
            },
            &origin,
        );
        let Coarse::Cylinder(cy) = m else {
            panic!("a cylinder's model is the cylinder: {m:?}");
        };
        let ends = [-h, h].map(|z| origin.apply(&Vec3::new(0.0, 0.0, z)));
        let near = |p: &Vec3, q: &Vec3| (p - q).norm() < 1e-9;
        assert!(
            (near(&cy.p0, &ends[0]) && near(&cy.p1, &ends[1]))
                || (near(&cy.p0, &ends[1]) && near(&cy.p1, &ends[0])),
            "{cy:?}"
        );
        assert!((cy.l - r).abs() < 1e-9 && (cy.s - r).abs() < 1e-9);
    }
}

#[test]
fn hull_of_a_box_gets_the_box_model() {
    let mut rng = Rng(17);
    for _ in 0..100 {
        let half = Vec3::new(
            rng.range(0.5, 1.0),
            rng.range(0.05, 0.4),
            rng.range(0.05, 0.4),
        );
        let origin = random_pose(&mut rng, 1.0);
        let shape = Shape::Box { half };
        let corners = shape.sample_points(0);
        let from_box = coarse_model(&shape, &origin);
        let from_hull = coarse_model(&Shape::Hull { vertices: corners }, &origin);
        let (Coarse::Cylinder(a), Coarse::Cylinder(b)) = (from_box, from_hull) else {
            panic!("{from_box:?} {from_hull:?}");
        };
        assert!(
            (a.l - b.l).abs() < 1e-7 && (a.s - b.s).abs() < 1e-7,
            "{a:?} {b:?}"
        );
        let seg = |c: &dual_arm_guard::geometry::primitives::EllipticCylinder| (c.p1 - c.p0).norm();
        assert!((seg(&a) - seg(&b)).abs() < 1e-9);
    }
}

#[test]
fn sampled_elliptic_cylinder_recovers_its_generator() {
    let mut rng = Rng(18);
    for case in 0..40 {
        let l0 = rng.range(0.05, 0.2);
        let s0 = l0 * rng.range(0.3, 0.9);
        let h0 = rng.range(0.2, 0.6);
        let origin = random_pose(&mut rng, 1.0);
        let mut local = Vec::new();
        for z in [-h0, -0.3 * h0, 0.5 * h0, h0] {
            for k in 0..120 {
                let t = k as f64 * TAU / 120.0 + 0.01 * z;
                local.push(Vec3::new(l0 * t.cos(), s0 * t.sin(), z));
            }
        }
        let m = coarse_model(&Shape::Hull { vertices: local }, &origin);
        let Coarse::Cylinder(c) = m else {
            panic!("case {case}: {m:?}");
        };
        let axis = origin.rot.column(2).into_owned();
        let u = (c.p1 - c.p0).normalize();
        assert!(
            u.cross(&axis).norm() < 1e-6,
            "case {case}: axis {u} vs {axis}"
        );
        assert!(
            (c.l / l0 - 1.0).abs() < 0.01,
            "case {case}: l {} vs {l0}",
            c.l
        );
        assert!(
            (c.s / s0 - 1.0).abs() < 0.01,
            "case {case}: s {} vs {s0}",
            c.s
        );
        assert!(
            ((c.p1 - c.p0).norm() / (2.0 * h0) - 1.0).abs() < 1e-6,
            "case {case}"
        );
        let e1 = origin.rot.column(0).into_owned();
        assert!(
            c.e1.dot(&e1).abs() > 0.999,
            "case {case}: long axis {}",
            c.e1
        );
    }
}

#[test]
fn sampled_sphere_gets_a_sphere() {
    let mut rng = Rng(19);
    for case in 0..40 {
        let r0 = rng.range(0.05, 0.5);
        let centre = rng.vec(1.0);
        let pts: Vec<Vec3> = Shape::Sphere { radius: r0 }
            .sample_points(24)
            .iter()
            .map(|p| p + centre)
            .collect();
        let m = coarse_model_of_points(&pts);
        let Coarse::Sphere(s) = m else {
            panic!("case {case}: {m:?}");
        };
        assert!(
            (s.radius / r0 - 1.0).abs() < 1e-9,
            "case {case}: {} vs {r0}",
            s.radius
        );
        assert!((s.center - centre).norm() < 1e-6 * r0, "case {case}");
    }
}

/// The selection criterion against a direct average of the support function over a
/// Fibonacci sphere of directions.
#[test]
fn mean_half_width_is_the_average_support() {
    let mut rng = Rng(20);
    let n = 200_000;
    for _ in 0..5 {
        let origin = random_pose(&mut rng, 1.0);
        let half = Vec3::new(
            rng.range(0.1, 1.0),
            rng.range(0.1, 1.0),
            rng.range(0.1, 1.0),
        );
        let m = coarse_model(&Shape::Box { half }, &origin);
        let Coarse::Cylinder(c) = m else { continue };
        let golden = PI * (3.0 - 5f64.sqrt());
        let mean = (0..n)
            .map(|i| {
                let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let t = golden * i as f64;
                let d = Vec3::new(r * t.cos(), r * t.sin(), z);
                0.5 * (c.p1 - c.p0).dot(&d).abs() + m.reach(&d)
            })
            .sum::<f64>()
            / n as f64;
        assert!(
            (mean - mean_half_width(&m)).abs() < 1e-4 * mean,
            "{mean} vs {m:?}"
        );
    }
}

#[test]
fn contains_matches_the_reference_membership() {
    let mut rng = Rng(21);
    let (mut agree, mut tested) = (0, 0);
    for _ in 0..200 {
        let cloud = random_cloud(&mut rng, 0, 1.0);
        let m = coarse_model_of_points(&cloud);
        for _ in 0..200 {
            let p = rng.vec(2.0);
            tested += 1;
            agree += usize::from(m.contains(&p, 0.0) == inside(&m, &p));
            // Tolerance only ever adds points.
            if m.contains(&p, 0.0) {
                assert!(m.contains(&p, 1e-3));
            }
        }
    }
    // Exact agreement except for points within rounding of the boundary.
    assert!(agree + tested / 10_000 >= tested, "{agree} / {tested}");
}

/// A prism over a triangle: the least-area ellipse around a triangle is its Steiner
/// circumellipse, centred on the centroid, of area `4π/(3√3)` times the triangle's; the
/// bounding-rectangle centre alone was up to 5 % worse for these triangles.
#[test]
fn triangular_prism_gets_the_steiner_ellipse() {
    let mut rng = Rng(22);
    let mut worst = 0.0f64;
    for case in 0..30 {
        let tri = [
            [0.0, 0.0],
            [rng.range(0.1, 0.3), 0.0],
            [rng.range(-0.05, 0.2), rng.range(0.08, 0.25)],
        ];
        let h = rng.range(0.5, 1.0);
        let origin = random_pose(&mut rng, 1.0);
        let local: Vec<Vec3> = [-h, h]
            .iter()
            .flat_map(|&z| tri.iter().map(move |p| Vec3::new(p[0], p[1], z)))
            .collect();
        let m = coarse_model(&Shape::Hull { vertices: local }, &origin);
        let Coarse::Cylinder(c) = m else {
            panic!("case {case}: {m:?}");
        };
        let tri_area = 0.5 * (tri[1][0] * tri[2][1] - tri[2][0] * tri[1][1]).abs();
        let steiner = 4.0 * PI / (3.0 * 3f64.sqrt()) * tri_area;
        let area = PI * c.l * c.s;
        assert!(
            area >= steiner * (1.0 - 1e-9),
            "case {case}: below the optimum"
        );
        worst = worst.max(area / steiner);
        assert!(
            area <= steiner * 1.001,
            "case {case}: {area} vs Steiner {steiner}"
        );
        let axis = origin.rot.column(2).into_owned();
        assert!(
            (c.p1 - c.p0).normalize().cross(&axis).norm() < 1e-9,
            "case {case}"
        );
    }
    println!("triangle sections: fitted area / Steiner area at most {worst:.6}");
}
