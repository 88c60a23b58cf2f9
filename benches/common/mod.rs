//! Shared bench inputs: the reference polytope pairs, fixed configuration sets, refined link
//! bodies, and where custom (non-criterion) results are written.
#![allow(dead_code)]

use dual_arm_guard::geometry::primitives::Coarse;
use dual_arm_guard::guard::Body;
use dual_arm_guard::robot::links::{CoarseSpec, PUMA560_LINKS};
use dual_arm_guard::robot::puma560::DOF;
use dual_arm_guard::testkit::scenario_a;
use dual_arm_guard::Vec3;
use std::path::PathBuf;
use std::time::Duration;

/// Criterion settings for the whole suite: the full `cargo xtask bench` run must stay within
/// ~10 minutes on a 2-core machine shared with builds, so each bench gets a short warm-up and
/// 2.5 s of samples. 60 samples keep the median stable under that noise.
pub fn criterion() -> criterion::Criterion {
    criterion::Criterion::default()
        .warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_millis(2500))
        .sample_size(60)
        .configure_from_args()
}

// The tests' helpers (the splitmix64 generator, the shipped cells), so benches and tests draw
// the same configurations from one definition.
#[path = "../../tests/common/mod.rs"]
mod tests_common;
// Each bench binary uses its own subset of them.
#[allow(unused_imports)]
pub use tests_common::{cell_config, cell_model, random_walk, Rng, CELLS, DEG};

pub type Config = ([f64; DOF], [f64; DOF]);

/// 1000 configuration pairs uniformly within the joint limits (fixed seed).
pub fn random_configs() -> Vec<Config> {
    let mut rng = Rng(0xB3_4C_11);
    (0..1000).map(|_| (rng.config(), rng.config())).collect()
}

/// Scenario A's poses ([`dual_arm_guard::testkit::scenario_a`]): arm 1's joint 1 from 0 to
/// 150°; 1501 samples 0.1° apart (the 10 s sweep at 150 Hz).
pub fn scenario_a_configs() -> Vec<Config> {
    (0..=1500)
        .map(|k| scenario_a::pose(k as f64 * 0.1 * DEG))
        .collect()
}

/// One class of the reference data set, as flat vertex lists.
pub struct PairSet {
    pub class: &'static str,
    pub pairs: Vec<(Vec<Vec3>, Vec<Vec3>, f64)>,
}

/// Bench class names, in report order. "touching/intersecting" is split by the data's `kind`.
pub const CLASSES: [&str; 7] = [
    "box8",
    "hull16",
    "hull64",
    "hull256",
    "segment",
    "touching",
    "intersecting",
];

/// The 1200 reference pairs of `tests/data/polytope_pairs.json`, grouped by class.
pub fn load_pairs() -> Vec<PairSet> {
    let mut sets: Vec<PairSet> = CLASSES
        .iter()
        .map(|&class| PairSet {
            class,
            pairs: Vec::new(),
        })
        .collect();
    for p in tests_common::load_pairs() {
        let name = match (p.class.as_str(), p.kind.as_deref()) {
            ("touching/intersecting", Some(kind)) => kind,
            (class, _) => class,
        };
        let set = sets
            .iter_mut()
            .find(|s| s.class == name)
            .unwrap_or_else(|| panic!("unknown class {name}"));
        set.pairs.push((p.a, p.b, p.distance));
    }
    assert!(sets.iter().all(|s| !s.pairs.is_empty()));
    sets
}

/// The PUMA link bodies with every box replaced by a "rounded box" of about `target` vertices:
/// the box's cross-section (perpendicular to its principal axis) becomes a rectangle with
/// rounded corners (radius 30 % of the short half-side, `target / 8` samples per corner arc),
/// swept along the axis between the box's end faces. Every vertex lies inside the original
/// box, hence inside the coarse model; [`assert_inside_coarse`] checks it anyway, since the
/// hierarchical search is exact only if it holds.
pub fn refined_bodies(target: usize) -> Vec<Body> {
    assert!(target >= 16 && target % 8 == 0);
    let per_corner = target / 8;
    let bodies: Vec<Body> = PUMA560_LINKS
        .iter()
        .map(|link| {
            // Sweep axis and the two cross-section axes (long, short) in the link frame.
            let (ax, u, v) = match link.coarse {
                CoarseSpec::Cylinder {
                    long_axis,
                    short_axis,
                    ..
                } => (3 - long_axis - short_axis, long_axis, short_axis),
                CoarseSpec::Sphere { .. } => (2, 0, 1),
            };
            let (lo, hi) = (link.box_lo, link.box_hi);
            let centre = |k: usize| 0.5 * (lo[k] + hi[k]);
            let (hu, hv) = (0.5 * (hi[u] - lo[u]), 0.5 * (hi[v] - lo[v]));
            let r = 0.3 * hu.min(hv);
            let mut section = Vec::with_capacity(4 * per_corner);
            for (q, (su, sv)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                .into_iter()
                .enumerate()
            {
                for s in 0..per_corner {
                    // Arc from the corner's first edge to its second, end points included.
                    let t = (q as f64 + s as f64 / (per_corner - 1) as f64)
                        * std::f64::consts::FRAC_PI_2;
                    let (pu, pv) = (su * (hu - r) + r * t.cos(), sv * (hv - r) + r * t.sin());
                    section.push((centre(u) + pu, centre(v) + pv));
                }
            }
            let mut vertices = Vec::with_capacity(2 * section.len());
            for end in [lo[ax], hi[ax]] {
                for &(pu, pv) in &section {
                    let mut p = Vec3::zeros();
                    p[ax] = end;
                    p[u] = pu;
                    p[v] = pv;
                    vertices.push(p);
                }
            }
            Body {
                link: link.link,
                frame: link.frame,
                vertices,
                coarse: link.coarse_model(),
                primitive: None,
            }
        })
        .collect();
    for b in &bodies {
        assert_inside_coarse(b);
    }
    bodies
}

/// Panics unless every vertex of `b` lies inside (or on) its coarse model.
pub fn assert_inside_coarse(b: &Body) {
    for v in &b.vertices {
        match b.coarse {
            Coarse::Cylinder(c) => {
                let x = (v - c.p0).dot(&c.e1) / c.l;
                let y = (v - c.p0).dot(&c.e2) / c.s;
                assert!(x * x + y * y <= 1.0 + 1e-12, "link {}: {v:?}", b.link);
                let axis = c.p1 - c.p0;
                let t = (v - c.p0).dot(&axis) / axis.norm_squared();
                assert!((-1e-12..=1.0 + 1e-12).contains(&t), "link {}", b.link);
            }
            Coarse::Sphere(s) => assert!((v - s.center).norm() <= s.radius, "link {}", b.link),
        }
    }
}

/// Where benches write results criterion does not keep (per-call percentiles): beside
/// criterion's own output, `$CRITERION_HOME` (set by `cargo xtask bench`) or the target dir.
pub fn custom_output_dir() -> PathBuf {
    let home = std::env::var_os("CRITERION_HOME")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("CARGO_TARGET_DIR").map(|t| PathBuf::from(t).join("criterion"))
        })
        .unwrap_or_else(|| {
            // target/release/deps/<bench> → target/criterion
            let exe = std::env::current_exe().expect("bench executable path");
            exe.ancestors()
                .nth(3)
                .expect("bench runs from a cargo target dir")
                .join("criterion")
        });
    let dir = home.join("custom");
    std::fs::create_dir_all(&dir).expect("create custom results dir");
    dir
}
