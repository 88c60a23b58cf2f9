//! coal in the same run: GJK on the reference pairs of `tests/data/polytope_pairs.json`, ours
//! (cold, brute-force and hill-climbing support), coal 3's raw GJK, `coal::distance()` and
//! parry3d-f64, checked against the reference and then timed in interleaved rounds in this one
//! process. Results go to `custom/peer.json` beside criterion's output, read by
//! `cargo xtask bench` (xtask/src/peer.rs).
//!
//! coal comes in through `benches/peer/coal_peer.cpp`, a shared library built by
//! `cargo xtask bench` against the PyPI `libcoal` wheel and named by `DAG_COAL_PEER`; without
//! it this bench says so and does nothing (so `cargo bench` alone needs no C++ toolchain).
//! `DAG_PEER_ROUNDS` sets the number of rounds (default 101).

mod common;

use common::{custom_output_dir, load_pairs, PairSet};
use dual_arm_guard::geometry::gjk::{self, GjkConfig};
use dual_arm_guard::geometry::hull::{hull_faces, ConvexHull};
use dual_arm_guard::Vec3;
use libloading::Library;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{ConvexPolyhedron, Segment, Shape};
use serde_json::{json, Map, Value};
use std::ffi::{c_char, c_void, CStr};
use std::hint::black_box;
use std::time::Instant;

/// Agreement demanded of every implementation with the reference distance, metres.
const AGREE: f64 = 1e-9;

/// Each timed sample covers whole passes over the class's pairs, at least this long, so the
/// clock's resolution and the per-sample overhead vanish; short enough that on a shared
/// machine most samples run without being preempted, leaving the preempted ones to the tails
/// that the median over many rounds ignores.
const SAMPLE_NS: f64 = 5e5;

/// The methods, in the order of the first round (later rounds rotate it, so no method always
/// follows the same one).
const METHODS: [&str; 5] = [
    "ours_cold",
    "ours_hill",
    "coal_gjk",
    "coal_distance",
    "parry",
];

type NewFn = unsafe extern "C" fn() -> *mut c_void;
type FreeFn = unsafe extern "C" fn(*mut c_void);
type ErrorFn = unsafe extern "C" fn(*mut c_void) -> *const c_char;
type VersionFn = unsafe extern "C" fn() -> *const c_char;
type AddFn = unsafe extern "C" fn(*mut c_void, *const f64, u32, *const u32, u32) -> i32;
type QueryFn = unsafe extern "C" fn(*mut c_void, u32, u32, *mut f64) -> i32;
type TimeFn = unsafe extern "C" fn(*mut c_void, *const u32, u32, u32, *mut f64) -> f64;

/// The shim's entry points, and one coal context holding every shape of a class.
struct Coal {
    _lib: Library,
    peer: *mut c_void,
    free: FreeFn,
    error: ErrorFn,
    add: AddFn,
    gjk: QueryFn,
    distance: QueryFn,
    time_gjk: TimeFn,
    time_distance: TimeFn,
    version: String,
}

impl Coal {
    fn load(path: &str) -> Result<Self, String> {
        // SAFETY: the library is our own shim, whose symbols have the signatures above
        // (benches/peer/coal_peer.cpp); its initialisers only set up coal and the C++ runtime.
        unsafe {
            let lib = Library::new(path).map_err(|e| format!("{path}: {e}"))?;
            macro_rules! sym {
                ($name:literal, $t:ty) => {
                    *lib.get::<$t>(concat!($name, "\0").as_bytes())
                        .map_err(|e| format!("{path}: {}: {e}", $name))?
                };
            }
            let new = sym!("coal_peer_new", NewFn);
            let version = sym!("coal_peer_version", VersionFn);
            let peer = new();
            if peer.is_null() {
                return Err("coal_peer_new failed".into());
            }
            Ok(Self {
                peer,
                free: sym!("coal_peer_free", FreeFn),
                error: sym!("coal_peer_error", ErrorFn),
                add: sym!("coal_peer_add_convex", AddFn),
                gjk: sym!("coal_peer_gjk", QueryFn),
                distance: sym!("coal_peer_distance", QueryFn),
                time_gjk: sym!("coal_peer_time_gjk", TimeFn),
                time_distance: sym!("coal_peer_time_distance", TimeFn),
                version: CStr::from_ptr(version()).to_string_lossy().into_owned(),
                _lib: lib,
            })
        }
    }

    fn last_error(&self) -> String {
        // SAFETY: `peer` is live; the shim returns a NUL-terminated string it owns.
        unsafe { CStr::from_ptr((self.error)(self.peer)) }
            .to_string_lossy()
            .into_owned()
    }

    /// A coal convex for a vertex list: the hull's triangles from our own hull (coal's qhull
    /// path is not needed), none for a segment. Returns the shape's index.
    fn add(&self, v: &[Vec3]) -> Result<u32, String> {
        let faces: Vec<u32> = if v.len() < 4 {
            Vec::new()
        } else {
            hull_faces(v)
                .ok_or("hull_faces refused a reference polytope")?
                .into_iter()
                .flatten()
                .collect()
        };
        let xyz: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        // SAFETY: the pointers and lengths describe live slices of the sizes given.
        let k = unsafe {
            (self.add)(
                self.peer,
                xyz.as_ptr(),
                v.len() as u32,
                faces.as_ptr(),
                (faces.len() / 3) as u32,
            )
        };
        u32::try_from(k).map_err(|_| format!("coal_peer_add_convex: {}", self.last_error()))
    }

    fn query(&self, f: QueryFn, a: u32, b: u32) -> Result<f64, String> {
        let mut d = f64::NAN;
        // SAFETY: `peer` is live and `d` a valid out pointer.
        match unsafe { f(self.peer, a, b, &mut d) } {
            0 => Ok(d),
            _ => Err(self.last_error()),
        }
    }

    fn time(&self, f: TimeFn, pairs: &[u32], passes: u32) -> Result<f64, String> {
        let mut sink = 0.0;
        // SAFETY: `pairs` is a live slice of 2 × (its length / 2) indices.
        let ns = unsafe {
            f(
                self.peer,
                pairs.as_ptr(),
                (pairs.len() / 2) as u32,
                passes,
                &mut sink,
            )
        };
        black_box(sink);
        if ns < 0.0 {
            Err(self.last_error())
        } else {
            Ok(ns)
        }
    }
}

impl Drop for Coal {
    fn drop(&mut self) {
        // SAFETY: `peer` came from coal_peer_new and is freed once.
        unsafe { (self.free)(self.peer) }
    }
}

fn parry_shape(v: &[Vec3]) -> Result<Box<dyn Shape>, String> {
    let p: Vec<Vector> = v.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
    if p.len() == 2 {
        Ok(Box::new(Segment::new(p[0], p[1])))
    } else {
        ConvexPolyhedron::from_convex_hull(&p)
            .map(|s| Box::new(s) as Box<dyn Shape>)
            .ok_or_else(|| "parry refused a reference polytope".into())
    }
}

/// The distance a GJK result stands for: 0 where the hulls were found to touch or overlap.
fn ours(p: &gjk::Proximity) -> f64 {
    if p.intersecting {
        0.0
    } else {
        p.distance
    }
}

/// Everything one class needs, built outside the timed loops.
struct Class<'a> {
    set: &'a PairSet,
    hulls: Option<Vec<(ConvexHull, ConvexHull)>>,
    parry: Vec<(Box<dyn Shape>, Box<dyn Shape>)>,
    /// Shape indices in the coal context, two per pair.
    coal_pairs: Vec<u32>,
}

fn time_method(c: &Class, method: &str, passes: u32, coal: &Coal) -> Result<Option<f64>, String> {
    let cfg = GjkConfig::default();
    let id = Pose::identity();
    let queries = f64::from(passes) * c.set.pairs.len() as f64;
    let mut acc = 0.0;
    let t0 = Instant::now();
    match method {
        "ours_cold" => {
            for _ in 0..passes {
                for (a, b, _) in &c.set.pairs {
                    acc += gjk::distance(black_box(&a[..]), &b[..], &cfg).distance;
                }
            }
        }
        "ours_hill" => {
            let Some(hulls) = &c.hulls else {
                return Ok(None);
            };
            for _ in 0..passes {
                for (a, b) in hulls {
                    acc += gjk::distance(black_box(a), b, &cfg).distance;
                }
            }
        }
        "parry" => {
            for _ in 0..passes {
                for (a, b) in &c.parry {
                    acc +=
                        parry3d_f64::query::distance(&id, black_box(a.as_ref()), &id, b.as_ref())
                            .map_or(f64::NAN, |d| d.distance);
                }
            }
        }
        "coal_gjk" => return coal.time(coal.time_gjk, &c.coal_pairs, passes).map(Some),
        "coal_distance" => {
            return coal
                .time(coal.time_distance, &c.coal_pairs, passes)
                .map(Some)
        }
        other => return Err(format!("unknown method {other}")),
    }
    let ns = t0.elapsed().as_nanos() as f64 / queries;
    black_box(acc);
    Ok(Some(ns))
}

/// Worst |error| against the reference and the number of pairs beyond [`AGREE`], per method.
fn check(c: &Class, coal: &Coal) -> Result<Map<String, Value>, String> {
    let cfg = GjkConfig::default();
    let id = Pose::identity();
    let mut out = Map::new();
    for method in METHODS {
        let mut worst = 0.0f64;
        let mut bad = 0usize;
        let mut first_bad = Value::Null;
        for (k, (a, b, reference)) in c.set.pairs.iter().enumerate() {
            let (ia, ib) = (c.coal_pairs[2 * k], c.coal_pairs[2 * k + 1]);
            let d = match method {
                "ours_cold" => ours(&gjk::distance(&a[..], &b[..], &cfg)),
                "ours_hill" => match &c.hulls {
                    Some(h) => ours(&gjk::distance(&h[k].0, &h[k].1, &cfg)),
                    None => break,
                },
                "coal_gjk" => coal.query(coal.gjk, ia, ib)?,
                // Signed: negative (a penetration depth) where the hulls overlap, whose
                // reference distance is 0.
                "coal_distance" => coal.query(coal.distance, ia, ib)?.max(0.0),
                "parry" => {
                    let (sa, sb) = &c.parry[k];
                    parry3d_f64::query::distance(&id, sa.as_ref(), &id, sb.as_ref())
                        .map_or(f64::NAN, |d| d.distance)
                }
                _ => unreachable!(),
            };
            // A NaN result is a mismatch, and the worst error possible.
            let err = if d.is_nan() {
                f64::INFINITY
            } else {
                (d - reference).abs()
            };
            if err > AGREE {
                if bad == 0 {
                    first_bad = json!({"pair": k, "got": d, "reference": reference});
                }
                bad += 1;
            }
            worst = worst.max(err);
        }
        if method == "ours_hill" && c.hulls.is_none() {
            continue;
        }
        if bad > 0 {
            eprintln!(
                "peer: MISMATCH {}/{method}: {bad} of {} pairs differ from the reference by more \
                 than {AGREE:e} m (worst {worst:.3e} m; first: {first_bad})",
                c.set.class,
                c.set.pairs.len()
            );
        }
        out.insert(
            method.into(),
            json!({"max_abs_error_m": worst, "mismatches": bad, "first_mismatch": first_bad}),
        );
    }
    Ok(out)
}

fn stats(mut v: Vec<f64>) -> Value {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
        v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
    };
    json!({
        "median_ns": q(0.5),
        "p25_ns": q(0.25),
        "p75_ns": q(0.75),
        "min_ns": v[0],
        "max_ns": v[v.len() - 1],
    })
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

fn run(path: &str, rounds: usize) -> Result<(), String> {
    let coal = Coal::load(path)?;
    let sets = load_pairs();
    let load_before = loadavg();
    let mut classes = Map::new();
    let mut total_mismatches = 0u64;
    for set in &sets {
        let hulls = set
            .pairs
            .iter()
            .map(|(a, b, _)| Some((ConvexHull::new(a.clone())?, ConvexHull::new(b.clone())?)))
            .collect();
        let mut parry = Vec::with_capacity(set.pairs.len());
        let mut coal_pairs = Vec::with_capacity(2 * set.pairs.len());
        for (a, b, _) in &set.pairs {
            parry.push((parry_shape(a)?, parry_shape(b)?));
            coal_pairs.push(coal.add(a)?);
            coal_pairs.push(coal.add(b)?);
        }
        let class = Class {
            set,
            hulls,
            parry,
            coal_pairs,
        };
        let checks = check(&class, &coal)?;
        let bad: u64 = checks
            .values()
            .map(|c| c["mismatches"].as_u64().unwrap_or(0))
            .sum();
        total_mismatches += bad;
        eprintln!(
            "peer: {}: {} pairs checked against the reference (1e-9 m): {}",
            set.class,
            set.pairs.len(),
            checks
                .iter()
                .map(|(m, c)| format!(
                    "{m} worst {:.1e} m",
                    c["max_abs_error_m"].as_f64().unwrap_or(f64::NAN)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );

        // Same passes per sample for every method, sized on our cold query.
        let one = time_method(&class, "ours_cold", 1, &coal)?.unwrap_or(1.0);
        let passes = (SAMPLE_NS / (one * set.pairs.len() as f64)).ceil().max(1.0) as u32;
        let mut samples: Vec<Vec<f64>> = vec![Vec::with_capacity(rounds); METHODS.len()];
        for r in 0..rounds {
            for k in 0..METHODS.len() {
                let m = (r + k) % METHODS.len();
                // An untimed pass first: every method's sample then starts with its own data in
                // the caches (as in criterion's loops), not with the previous method's — which
                // would favour whichever method follows another on the same shapes (coal's
                // two queries share theirs).
                time_method(&class, METHODS[m], 1, &coal)?;
                if let Some(ns) = time_method(&class, METHODS[m], passes, &coal)? {
                    samples[m].push(ns);
                }
            }
        }
        let mut timings = Map::new();
        for (m, s) in METHODS.iter().zip(samples) {
            if !s.is_empty() {
                timings.insert((*m).into(), stats(s));
            }
        }
        let med = |m: &str| timings.get(m).and_then(|t| t["median_ns"].as_f64());
        eprintln!(
            "peer: {}: medians over {rounds} rounds ({passes} passes each): {}",
            set.class,
            METHODS
                .iter()
                .filter_map(|m| med(m).map(|v| format!("{m} {v:.0} ns")))
                .collect::<Vec<_>>()
                .join(", ")
        );
        classes.insert(
            set.class.into(),
            json!({
                "pairs": set.pairs.len(),
                "passes_per_sample": passes,
                "check": checks,
                "timings": timings,
            }),
        );
    }
    let out = json!({
        "coal_version": coal.version,
        "rounds": rounds,
        "agree_m": AGREE,
        "mismatches": total_mismatches,
        "load_before": load_before,
        "load_after": loadavg(),
        "classes": classes,
    });
    let file = custom_output_dir().join("peer.json");
    let text = serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?;
    std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))?;
    eprintln!("peer: wrote {}", file.display());
    if total_mismatches > 0 {
        eprintln!("peer: MISMATCH: {total_mismatches} (method, pair) results differ from the reference; see above and peer.json");
    }
    Ok(())
}

fn main() {
    let Some(path) = std::env::var_os("DAG_COAL_PEER") else {
        eprintln!(
            "peer: DAG_COAL_PEER is not set: the coal peer is built and run by `cargo xtask bench`; skipped"
        );
        return;
    };
    let rounds = match std::env::var("DAG_PEER_ROUNDS") {
        Ok(s) => match s.parse::<usize>() {
            Ok(n) if n > 0 => n,
            _ => {
                eprintln!("peer: DAG_PEER_ROUNDS must be a positive integer, got '{s}'");
                std::process::exit(2);
            }
        },
        Err(_) => 101,
    };
    if let Err(e) = run(&path.to_string_lossy(), rounds) {
        eprintln!("peer: {e}");
        std::process::exit(1);
    }
}
