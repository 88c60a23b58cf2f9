//! Segment–segment closest points against independent brute-force references.

use dual_arm_guard::geometry::segment::{closest_points, SegmentClosest};
use dual_arm_guard::Vec3;

mod common;
use common::Rng;

/// Distance from `x` to segment `[q0, q1]` by direct projection; the reference's inner step.
fn point_segment(x: &Vec3, q0: &Vec3, q1: &Vec3) -> f64 {
    let d = q1 - q0;
    let dd = d.dot(&d);
    let t = if dd > 0.0 {
        ((x - q0).dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q0 + d * t - x).norm()
}

/// Independent reference: `g(s) = min_t |P(s) − Q(t)|` is convex in `s`, so a dense scan
/// followed by ternary search around the best sample converges to the global minimum.
fn reference(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> f64 {
    let g = |s: f64| point_segment(&(p0 + (p1 - p0) * s), q0, q1);
    const N: usize = 1000;
    let mut best = f64::INFINITY;
    let mut best_i = 0;
    for i in 0..=N {
        let v = g(i as f64 / N as f64);
        if v < best {
            best = v;
            best_i = i;
        }
    }
    let mut lo = (best_i.saturating_sub(1)) as f64 / N as f64;
    let mut hi = ((best_i + 1).min(N)) as f64 / N as f64;
    for _ in 0..200 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if g(m1) <= g(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    best.min(g(0.5 * (lo + hi)))
}

/// Plain 2-D grid over `(s, t)`; returns the grid minimum and its sampling error bound
/// (Lipschitz constant of the distance times half the grid diagonal).
fn grid_min(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3, n: usize) -> (f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let c1 = p0 + d1 * (i as f64 / n as f64);
        for j in 0..=n {
            let c2 = q0 + d2 * (j as f64 / n as f64);
            best = best.min((c1 - c2).norm());
        }
    }
    let h = 1.0 / n as f64;
    (best, 0.5 * h * (d1.norm() + d2.norm()))
}

fn check_consistent(r: &SegmentClosest, p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) {
    assert!(
        (0.0..=1.0).contains(&r.s) && (0.0..=1.0).contains(&r.t),
        "{r:?}"
    );
    assert!((p0 + (p1 - p0) * r.s - r.c1).norm() < 1e-15);
    assert!((q0 + (q1 - q0) * r.t - r.c2).norm() < 1e-15);
    assert!(((r.c1 - r.c2).norm_squared() - r.distance_sq).abs() < 1e-15);
}

fn check_case(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3, label: &str) -> f64 {
    let r = closest_points(p0, p1, q0, q1);
    check_consistent(&r, p0, p1, q0, q1);
    let d = r.distance_sq.sqrt();
    let reference = reference(p0, p1, q0, q1);
    assert!(
        d <= reference + 1e-12 && d >= reference - 1e-12,
        "{label}: d={d:e} ref={reference:e} p0={p0:?} p1={p1:?} q0={q0:?} q1={q1:?}"
    );
    // Symmetry: swapping the segments must give the same distance.
    let swapped = closest_points(q0, q1, p0, p1).distance_sq.sqrt();
    assert!(
        (swapped - d).abs() < 1e-12,
        "{label}: swap {swapped:e} vs {d:e}"
    );
    (d - reference).abs()
}

/// Segment from a random anchor along a direction; lengths 0.05–1 m as in the guard's links.
fn random_segment(rng: &mut Rng) -> (Vec3, Vec3) {
    let p0 = rng.vec(1.0);
    let p1 = p0 + rng.direction() * rng.uniform(0.05, 1.0);
    (p0, p1)
}

/// Rotate `v` by `angle` about an axis perpendicular to it.
fn tilt(v: &Vec3, angle: f64, rng: &mut Rng) -> Vec3 {
    let axis = v.cross(&rng.direction()).normalize();
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle) * v
}

#[test]
fn random_cases_match_reference() {
    let mut rng = Rng(0x5EED_0001);
    let mut max_err = [0.0f64; 7];
    let labels = [
        "general",
        "parallel",
        "near-parallel",
        "collinear",
        "crossing",
        "point-segment",
        "point-point",
    ];
    for i in 0..7000 {
        let kind = i % 7;
        let (p0, p1, q0, q1) = match kind {
            0 => {
                let (p0, p1) = random_segment(&mut rng);
                let (q0, q1) = random_segment(&mut rng);
                (p0, p1, q0, q1)
            }
            1 => {
                // Exactly parallel: power-of-two scale keeps the direction bit-exact.
                let (p0, p1) = random_segment(&mut rng);
                let k = [0.5, -0.5, 1.0, -1.0, 2.0, -0.25][(rng.next_u64() % 6) as usize];
                let q0 = p0 + rng.vec(0.5);
                let q1 = q0 + (p1 - p0) * k;
                (p0, p1, q0, q1)
            }
            2 => {
                let (p0, p1) = random_segment(&mut rng);
                let d = tilt(&(p1 - p0), 1e-9, &mut rng) * rng.uniform(0.3, 2.0);
                let q0 = p0 + rng.vec(0.3);
                (p0, p1, q0, q0 + d)
            }
            3 => {
                // Collinear, overlapping or not, same or opposite direction.
                let (p0, p1) = random_segment(&mut rng);
                let d = p1 - p0;
                let a = rng.uniform(-0.5, 1.5);
                let b = rng.uniform(-0.5, 1.5);
                (p0, p1, p0 + d * a, p0 + d * b)
            }
            4 => {
                let x = rng.vec(1.0);
                let u = rng.direction() * rng.uniform(0.05, 0.5);
                let v = rng.direction() * rng.uniform(0.05, 0.5);
                let (a, b) = (rng.uniform(0.1, 0.9), rng.uniform(0.1, 0.9));
                (x - u * a, x + u * (1.0 - a), x - v * b, x + v * (1.0 - b))
            }
            5 => {
                let p0 = rng.vec(1.0);
                let (q0, q1) = random_segment(&mut rng);
                if rng.next_u64() % 2 == 0 {
                    (p0, p0, q0, q1)
                } else {
                    (q0, q1, p0, p0)
                }
            }
            _ => {
                let p0 = rng.vec(1.0);
                let q0 = rng.vec(1.0);
                (p0, p0, q0, q0)
            }
        };
        let err = check_case(&p0, &p1, &q0, &q1, labels[kind]);
        max_err[kind] = max_err[kind].max(err);
    }
    for (label, err) in labels.iter().zip(max_err) {
        println!("segment {label:>14}: max |d - ref| = {err:.3e}");
    }
}

#[test]
fn crossing_and_collinear_overlap_are_zero() {
    let r = closest_points(
        &Vec3::new(-1.0, 0.0, 0.0),
        &Vec3::new(1.0, 0.0, 0.0),
        &Vec3::new(0.0, -1.0, 0.0),
        &Vec3::new(0.0, 1.0, 0.0),
    );
    assert_eq!(r.distance_sq, 0.0);
    assert_eq!((r.s, r.t), (0.5, 0.5));

    let r = closest_points(
        &Vec3::new(0.0, 0.0, 0.0),
        &Vec3::new(1.0, 0.0, 0.0),
        &Vec3::new(0.5, 0.0, 0.0),
        &Vec3::new(2.0, 0.0, 0.0),
    );
    assert_eq!(r.distance_sq, 0.0);
}

#[test]
fn degenerate_inputs() {
    let p = Vec3::new(0.1, 0.2, 0.3);
    let q = Vec3::new(-0.4, 0.5, 0.9);
    let r = closest_points(&p, &p, &q, &q);
    assert_eq!((r.s, r.t), (0.0, 0.0));
    assert!((r.distance_sq - (p - q).norm_squared()).abs() < 1e-16);

    // Point inside the segment's span, and beyond either end.
    let q0 = Vec3::new(0.0, 0.0, 0.0);
    let q1 = Vec3::new(2.0, 0.0, 0.0);
    let r = closest_points(
        &Vec3::new(1.5, 1.0, 0.0),
        &Vec3::new(1.5, 1.0, 0.0),
        &q0,
        &q1,
    );
    assert!((r.t - 0.75).abs() < 1e-15 && (r.distance_sq - 1.0).abs() < 1e-15);
    let r = closest_points(
        &q0,
        &q1,
        &Vec3::new(-1.0, 0.0, 0.0),
        &Vec3::new(-1.0, 0.0, 0.0),
    );
    assert_eq!(r.s, 0.0);
    assert!((r.distance_sq - 1.0).abs() < 1e-15);
    let r = closest_points(
        &q0,
        &q1,
        &Vec3::new(3.0, 0.0, 1.0),
        &Vec3::new(3.0, 0.0, 1.0),
    );
    assert_eq!(r.s, 1.0);
    assert!((r.distance_sq - 2.0).abs() < 1e-15);
}

#[test]
fn nan_input_does_not_panic() {
    let n = Vec3::new(f64::NAN, 0.0, 0.0);
    let z = Vec3::zeros();
    let o = Vec3::new(1.0, 1.0, 1.0);
    let _ = closest_points(&n, &o, &z, &o);
    let _ = closest_points(&z, &o, &n, &n);
    let inf = Vec3::new(f64::INFINITY, 0.0, 0.0);
    let _ = closest_points(&inf, &o, &z, &o);
}

/// True-minimum check: no sample of a fine `(s, t)` grid beats the reported distance, and the
/// reported distance is within the grid's sampling error of the grid minimum.
#[test]
fn reported_distance_is_a_true_minimum_on_fine_grid() {
    let mut rng = Rng(0x5EED_0002);
    let n = if cfg!(debug_assertions) { 300 } else { 2000 };
    for i in 0..48 {
        let (p0, p1) = random_segment(&mut rng);
        let (q0, q1) = match i % 4 {
            0 => random_segment(&mut rng),
            1 => {
                let q0 = p0 + rng.vec(0.3);
                (q0, q0 + (p1 - p0) * -0.5)
            }
            2 => {
                let q0 = p0 + rng.vec(0.3);
                (q0, q0 + tilt(&(p1 - p0), 1e-9, &mut rng))
            }
            _ => {
                let m = p0 + (p1 - p0) * 0.4;
                (m - rng.direction() * 0.3, m + rng.direction() * 0.3)
            }
        };
        let r = closest_points(&p0, &p1, &q0, &q1);
        let d = r.distance_sq.sqrt();
        let (g, bound) = grid_min(&p0, &p1, &q0, &q1, n);
        assert!(d <= g + 1e-12, "case {i}: d={d:e} grid={g:e}");
        assert!(
            d >= g - bound - 1e-12,
            "case {i}: d={d:e} grid={g:e} bound={bound:e}"
        );
    }
}

#[test]
fn timing() {
    let mut rng = Rng(0x5EED_0003);
    let segs: Vec<[Vec3; 4]> = (0..1024)
        .map(|_| {
            let (p0, p1) = random_segment(&mut rng);
            let (q0, q1) = random_segment(&mut rng);
            [p0, p1, q0, q1]
        })
        .collect();
    let reps = if cfg!(debug_assertions) { 10 } else { 2000 };
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..reps {
        for s in &segs {
            acc += closest_points(
                std::hint::black_box(&s[0]),
                &s[1],
                &s[2],
                std::hint::black_box(&s[3]),
            )
            .distance_sq;
        }
    }
    let ns = start.elapsed().as_nanos() as f64 / (reps * segs.len()) as f64;
    println!("segment closest_points: {ns:.1} ns/call (checksum {acc:.3})");
}
