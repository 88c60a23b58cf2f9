//! Shared test helpers: a deterministic PRNG, random configurations within joint limits, the
//! reference pairs and the shipped cells. Scenario A and the in-process FMU driver are the
//! library's `testkit`, shared with benches, xtask and the harness.
#![allow(dead_code)]

use dual_arm_guard::robot::puma560::{DOF, Q_MAX, Q_MIN};
use dual_arm_guard::Vec3;

/// splitmix64: tiny, deterministic, good enough to spread test cases.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Six values uniform in [−scale, scale) (joint velocities, accelerations).
    pub fn joints(&mut self, scale: f64) -> [f64; DOF] {
        std::array::from_fn(|_| self.range(-scale, scale))
    }

    /// Uniform in [lo, hi) (the same draw as [`Rng::range`]).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.range(lo, hi)
    }

    /// Uniform in the cube [−r, r)³.
    pub fn vec(&mut self, r: f64) -> Vec3 {
        Vec3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }

    /// A random unit vector (rejection sampling in the unit ball, away from the centre).
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.vec(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }

    /// A random rotation: a random axis and an angle in [0, π).
    pub fn rotation(&mut self) -> nalgebra::Rotation3<f64> {
        let axis = nalgebra::Unit::new_normalize(self.direction());
        nalgebra::Rotation3::from_axis_angle(&axis, self.uniform(0.0, std::f64::consts::PI))
    }

    /// A joint configuration uniformly within the limits.
    pub fn config(&mut self) -> [f64; DOF] {
        let mut q = [0.0; DOF];
        for i in 0..DOF {
            q[i] = self.range(Q_MIN[i], Q_MAX[i]);
        }
        q
    }
}

pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// The reference sweep of docs/puma560.md (scenario A's poses): arm 1 holds (0, 0, −180°, 0, 0, 0)
/// plus the sweep angle on joint 1; arm 2 holds (−15°, 50°, −170°, 0, 0, 0). (Not every test
/// binary uses it, and `dead_code` does not cover imports.)
#[allow(unused_imports)]
pub use dual_arm_guard::testkit::scenario_a::pose as scenario_a;

/// One reference pair of `tests/data/polytope_pairs.json`.
pub struct Pair {
    pub class: String,
    pub kind: Option<String>,
    pub a: Vec<Vec3>,
    pub b: Vec<Vec3>,
    pub distance: f64,
}

/// The 1200 reference pairs with their independently computed exact distances.
pub fn load_pairs() -> Vec<Pair> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/polytope_pairs.json"
    );
    let text = std::fs::read_to_string(path).expect("reference data present");
    let json: serde_json::Value = serde_json::from_str(&text).expect("valid json");
    let pts = |v: &serde_json::Value| -> Vec<Vec3> {
        v.as_array()
            .expect("vertex list")
            .iter()
            .map(|p| {
                let c = p.as_array().expect("xyz");
                Vec3::new(
                    c[0].as_f64().expect("x"),
                    c[1].as_f64().expect("y"),
                    c[2].as_f64().expect("z"),
                )
            })
            .collect()
    };
    json["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .map(|p| Pair {
            class: p["class"].as_str().expect("class").to_string(),
            kind: p["kind"].as_str().map(str::to_string),
            a: pts(&p["a"]),
            b: pts(&p["b"]),
            distance: p["distance"].as_f64().expect("distance"),
        })
        .collect()
}

/// The cells shipped in `cells/`, by name.
pub const CELLS: [&str; 3] = ["ur5_pair", "panda_pair", "baxter"];

/// The shipped cell `name` (e.g. "panda_pair"), loaded with its own guard settings.
pub fn cell_model(name: &str) -> dual_arm_guard::guard::Model {
    let path = format!("{}/cells/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    dual_arm_guard::guard::Model::from_cell_file(&path)
        .unwrap_or_else(|e| panic!("shipped cell {name}: {e}"))
}

/// Joint values of `model`'s arm `arm`, uniform within its limits (±π for a joint without).
pub fn cell_config(model: &dual_arm_guard::guard::Model, arm: usize, rng: &mut Rng) -> Vec<f64> {
    let chain = model.arm(arm).chain().expect("a cell's arm");
    chain
        .q_min
        .iter()
        .zip(&chain.q_max)
        .map(|(&lo, &hi)| {
            let (lo, hi) = (lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI));
            rng.range(lo, hi)
        })
        .collect()
}

/// Consecutive 1 kHz samples `[q1, dq1, q2, dq2]` of a random walk within `model`'s joint
/// limits (±π where a joint has none): ten walks of 1000 samples from random starts, every
/// joint's speed drifting within ±60°/s and reflected at the limits. The warm-start tests and
/// the coherence bench run the same walks.
pub fn random_walk(model: &dual_arm_guard::guard::Model, seed: u64) -> Vec<[Vec<f64>; 4]> {
    const DT: f64 = 1e-3;
    let mut rng = Rng(seed);
    let limits = |arm: usize| -> Vec<(f64, f64)> {
        let (lo, hi) = match model.arm(arm).chain() {
            Some(c) => (c.q_min.clone(), c.q_max.clone()),
            None => (Q_MIN.to_vec(), Q_MAX.to_vec()),
        };
        let pi = std::f64::consts::PI;
        lo.iter()
            .zip(&hi)
            .map(|(&l, &h)| (l.max(-pi), h.min(pi)))
            .collect()
    };
    let lim = [limits(0), limits(1)];
    let speed = 60.0 * DEG;
    let mut out = Vec::with_capacity(10_000);
    for _ in 0..10 {
        let mut q: [Vec<f64>; 2] =
            [0, 1].map(|a| lim[a].iter().map(|&(l, h)| rng.range(l, h)).collect());
        let mut dq: [Vec<f64>; 2] = [vec![0.0; q[0].len()], vec![0.0; q[1].len()]];
        for _ in 0..1000 {
            for a in 0..2 {
                for (j, &(l, h)) in lim[a].iter().enumerate() {
                    let v = (dq[a][j] + rng.range(-0.05, 0.05) * speed).clamp(-speed, speed);
                    let x = q[a][j] + v * DT;
                    (q[a][j], dq[a][j]) = if x < l || x > h {
                        (x.clamp(l, h), -v)
                    } else {
                        (x, v)
                    };
                }
            }
            out.push([q[0].clone(), dq[0].clone(), q[1].clone(), dq[1].clone()]);
        }
    }
    out
}
