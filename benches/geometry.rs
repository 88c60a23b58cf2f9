//! Geometry kernels: segment–segment closest points, one coarse bound, and GJK per class of the
//! reference polytope data set — ours cold, ours warm-started, and parry3d-f64 on the same
//! pairs and poses (after checking that both agree with the reference on every distance).

mod common;

use common::{load_pairs, Rng};
use criterion::{criterion_group, criterion_main, Criterion};
use dual_arm_guard::geometry::gjk::{self, GjkConfig, WarmStart};
use dual_arm_guard::geometry::hull::ConvexHull;
use dual_arm_guard::geometry::primitives::{coarse_bound, Coarse, EllipticCylinder, Sphere};
use dual_arm_guard::geometry::segment;
use dual_arm_guard::Vec3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{ConvexPolyhedron, Segment, Shape};
use std::hint::black_box;

/// Agreement demanded of the two libraries (and of each with the reference), metres.
const AGREE: f64 = 1e-9;

fn segments(c: &mut Criterion) {
    let mut rng = Rng(11);
    let mut v = || {
        Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        )
    };
    // Random pairs plus a quarter exactly parallel, as in the data set's segment class.
    let segs: Vec<[Vec3; 4]> = (0..1024)
        .map(|k| {
            let (p0, p1, q0) = (v(), v(), v());
            let q1 = if k % 4 == 0 {
                q0 + (p1 - p0) * 0.7
            } else {
                v()
            };
            [p0, p1, q0, q1]
        })
        .collect();
    let mut i = 0;
    c.bench_function("segment/closest_points", |b| {
        b.iter(|| {
            let s = &segs[i & 1023];
            i += 1;
            black_box(segment::closest_points(
                black_box(&s[0]),
                &s[1],
                &s[2],
                &s[3],
            ))
        })
    });

    // One coarse bound: an elliptic cylinder against another, and against a sphere, with
    // random axes and orientations.
    let models: Vec<(Coarse, Coarse)> = segs
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let d = (s[1] - s[0]).normalize();
            let e1 = d.cross(&Vec3::z()).normalize();
            let e2 = d.cross(&e1);
            let a = Coarse::Cylinder(EllipticCylinder {
                p0: s[0],
                p1: s[1],
                e1,
                e2,
                l: 0.2,
                s: 0.08,
            });
            let b = if k % 4 == 3 {
                Coarse::Sphere(Sphere {
                    center: s[2],
                    radius: 0.1,
                })
            } else {
                let d = (s[3] - s[2]).normalize();
                let e1 = d.cross(&Vec3::x()).normalize();
                Coarse::Cylinder(EllipticCylinder {
                    p0: s[2],
                    p1: s[3],
                    e1,
                    e2: d.cross(&e1),
                    l: 0.11,
                    s: 0.085,
                })
            };
            (a, b)
        })
        .collect();
    let mut i = 0;
    c.bench_function("coarse/bound", |b| {
        b.iter(|| {
            let (m1, m2) = &models[i & 1023];
            i += 1;
            black_box(coarse_bound(black_box(m1), m2))
        })
    });
}

fn to_parry(v: &[Vec3]) -> Vec<Vector> {
    v.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect()
}

/// A parry shape for a vertex list: a segment for 2 vertices, else the convex hull (built here,
/// outside any timed loop).
fn parry_shape(v: &[Vec3]) -> Box<dyn Shape> {
    let p = to_parry(v);
    if p.len() == 2 {
        Box::new(Segment::new(p[0], p[1]))
    } else {
        Box::new(ConvexPolyhedron::from_convex_hull(&p).expect("hull of reference polytope"))
    }
}

fn gjk_classes(c: &mut Criterion) {
    let cfg = GjkConfig::default();
    let id = Pose::identity();
    for set in load_pairs() {
        let shapes: Vec<(Box<dyn Shape>, Box<dyn Shape>)> = set
            .pairs
            .iter()
            .map(|(a, b, _)| (parry_shape(a), parry_shape(b)))
            .collect();
        // Both libraries must agree with the reference, and so with each other, on every pair
        // before either is timed: a fast wrong answer is not a result.
        let mut worst = (0.0f64, 0.0f64);
        for ((a, b, reference), (sa, sb)) in set.pairs.iter().zip(&shapes) {
            let ours = gjk::distance(&a[..], &b[..], &cfg);
            let ours = if ours.intersecting {
                0.0
            } else {
                ours.distance
            };
            let theirs = parry3d_f64::query::distance(&id, sa.as_ref(), &id, sb.as_ref())
                .expect("parry supports the pair")
                .distance;
            assert!(
                (ours - reference).abs() <= AGREE && (theirs - reference).abs() <= AGREE,
                "{}: ours {ours}, parry {theirs}, reference {reference}",
                set.class
            );
            worst.0 = worst.0.max((ours - reference).abs());
            worst.1 = worst.1.max((theirs - ours).abs());
        }
        eprintln!(
            "gjk/{}: {} pairs agree: |ours - reference| <= {:.1e}, |parry - ours| <= {:.1e}",
            set.class,
            set.pairs.len(),
            worst.0,
            worst.1
        );

        let n = set.pairs.len();
        let mut g = c.benchmark_group(format!("gjk/{}", set.class));
        let mut i = 0;
        g.bench_function("ours_cold", |bch| {
            bch.iter(|| {
                let (a, b, _) = &set.pairs[i % n];
                i += 1;
                black_box(gjk::distance(black_box(&a[..]), &b[..], &cfg))
            })
        });
        // Warm start from this pair's previous result: what a control loop re-querying a pair
        // whose closest features have not changed pays.
        let mut warm = vec![WarmStart::default(); n];
        let mut i = 0;
        g.bench_function("ours_warm", |bch| {
            bch.iter(|| {
                let k = i % n;
                i += 1;
                let (a, b, _) = &set.pairs[k];
                black_box(gjk::distance_warm(
                    black_box(&a[..]),
                    &b[..],
                    &cfg,
                    &mut warm[k],
                ))
            })
        });
        // Hill-climbing support over the hull's edge graph (construction outside the loop),
        // where every polytope of the class has a hull (not for segments).
        let hulls: Option<Vec<(ConvexHull, ConvexHull)>> = set
            .pairs
            .iter()
            .map(|(a, b, _)| Some((ConvexHull::new(a.clone())?, ConvexHull::new(b.clone())?)))
            .collect();
        if let Some(hulls) = &hulls {
            for ((ha, hb), (_, _, reference)) in hulls.iter().zip(&set.pairs) {
                let r = gjk::distance(ha, hb, &cfg);
                let d = if r.intersecting { 0.0 } else { r.distance };
                assert!(
                    (d - reference).abs() <= AGREE,
                    "{}: hill-climbing {d} vs reference {reference}",
                    set.class
                );
            }
            let mut i = 0;
            g.bench_function("ours_hill", |bch| {
                bch.iter(|| {
                    let (ha, hb) = &hulls[i % n];
                    i += 1;
                    black_box(gjk::distance(black_box(ha), hb, &cfg))
                })
            });
            let mut warm = vec![WarmStart::default(); n];
            let mut i = 0;
            g.bench_function("ours_hill_warm", |bch| {
                bch.iter(|| {
                    let k = i % n;
                    i += 1;
                    let (ha, hb) = &hulls[k];
                    black_box(gjk::distance_warm(black_box(ha), hb, &cfg, &mut warm[k]))
                })
            });
        }
        let mut i = 0;
        g.bench_function("parry", |bch| {
            bch.iter(|| {
                let (sa, sb) = &shapes[i % n];
                i += 1;
                black_box(
                    parry3d_f64::query::distance(&id, black_box(sa.as_ref()), &id, sb.as_ref())
                        .ok(),
                )
            })
        });
        // parry's closest_points is the query that, like ours, returns witness points.
        let mut i = 0;
        g.bench_function("parry_closest_points", |bch| {
            bch.iter(|| {
                let (sa, sb) = &shapes[i % n];
                i += 1;
                black_box(
                    parry3d_f64::query::closest_points(
                        &id,
                        black_box(sa.as_ref()),
                        &id,
                        sb.as_ref(),
                        f64::MAX,
                    )
                    .ok(),
                )
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = segments, gjk_classes
}
criterion_main!(benches);
