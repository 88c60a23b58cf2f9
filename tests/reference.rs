//! The shipped cells against independent references: Pinocchio's frames, Jacobians, `crba` and
//! `rnea`, and coal's distances settled by a certified exact distance, all written by
//! `tests/reference/make_reference.py` into `tests/data/reference/<cell>.json` (see the README
//! there). Each cell has 200 random configurations within the joint limits (at most a fifth of
//! them in contact) and 50 near contact (minimum distance in (0, 5 cm]).
//!
//! Checked: link frames and point Jacobians to 1e-12, `M` to 1e-10, `τ` to 1e-9, and the
//! minimum distance (both distance modes) to 1e-9 m against the exact value. Coal is a
//! reference, not an oracle: where it and the crate differ by more than 1e-9 m the exact value
//! says which is right, and the test prints that.

use dual_arm_guard::cell;
use dual_arm_guard::guard::{self, distance, Data, DistanceMode, Model, Owner};
use dual_arm_guard::robot::chain::{Chain, ChainFrames};
use dual_arm_guard::robot::chain_dynamics::{inverse_dynamics, mass_matrix, DynamicsWorkspace};
use dual_arm_guard::Vec3;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const FRAME_TOL: f64 = 1e-12;
const JACOBIAN_TOL: f64 = 1e-12;
const MASS_TOL: f64 = 1e-10;
const TORQUE_TOL: f64 = 1e-9;
const DISTANCE_TOL: f64 = 1e-9;
/// The script certifies every pair within this of coal's minimum.
const CANDIDATE_BAND: f64 = 1e-5;

#[derive(Deserialize)]
struct Reference {
    cell: String,
    cell_file: String,
    gravity: [f64; 3],
    arms: Vec<ArmInfo>,
    pairs: usize,
    configurations: Vec<Configuration>,
}

#[derive(Deserialize)]
struct ArmInfo {
    joints: Vec<String>,
    links: Vec<String>,
    moved: Vec<String>,
    bodies: Vec<(String, usize, String)>,
}

#[derive(Deserialize)]
struct Configuration {
    kind: String,
    arms: Vec<ArmRecord>,
    distance: DistanceRecords,
}

#[derive(Deserialize)]
struct ArmRecord {
    q: Vec<f64>,
    #[serde(default)]
    frames: Vec<FrameRecord>,
    #[serde(default)]
    jacobians: Vec<JacobianRecord>,
    #[serde(default)]
    mass: Vec<f64>,
    rnea: Option<RneaRecord>,
}

#[derive(Deserialize)]
struct FrameRecord {
    link: String,
    rot: [f64; 9],
    trans: [f64; 3],
}

#[derive(Deserialize)]
struct JacobianRecord {
    link: String,
    point: [f64; 3],
    #[serde(rename = "J")]
    j: Vec<f64>,
}

#[derive(Deserialize)]
struct RneaRecord {
    dq: Vec<f64>,
    ddq: Vec<f64>,
    tau: Vec<f64>,
}

#[derive(Deserialize)]
struct DistanceRecords {
    all: DistanceRecord,
    arms: Option<DistanceRecord>,
}

#[derive(Deserialize)]
struct DistanceRecord {
    coal: f64,
    exact: Option<f64>,
    candidates: Vec<Candidate>,
}

#[derive(Deserialize)]
struct Candidate {
    side1: (String, String, usize),
    side2: (String, String, usize),
    coal: f64,
    coal_default: f64,
    exact: f64,
    certified: bool,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read_reference(cell: &str) -> Reference {
    let path = root()
        .join("tests/data/reference")
        .join(format!("{cell}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run tests/reference/make_reference.py)",
            path.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn link_index(chain: &Chain, name: &str) -> usize {
    chain
        .links
        .iter()
        .position(|l| l.name == name)
        .unwrap_or_else(|| panic!("no link '{name}' in the chain"))
}

/// `(owner, link or obstacle name, index among that name's bodies)` of body `index`, as the
/// reference names bodies.
fn body_ident(model: &Model, owner: Owner, index: usize) -> (String, String, usize) {
    let tag = match owner {
        Owner::Arm1 => "arm1",
        Owner::Arm2 => "arm2",
        Owner::Obstacle => "obstacle",
    };
    let name = model.body_name(owner, index);
    let k = (0..index)
        .filter(|&i| model.body_name(owner, i) == name)
        .count();
    (tag.to_string(), name.to_string(), k)
}

#[derive(Default)]
struct Errors {
    frames: f64,
    frames_checked: usize,
    jacobians: f64,
    jacobians_checked: usize,
    mass: f64,
    mass_checked: usize,
    torque: f64,
    distance_exact: f64,
    distance_coal: f64,
    coal_vs_exact: f64,
    coal_pairs_vs_exact: f64,
    coal_default_vs_exact: f64,
    distances_checked: usize,
    pair_exact: f64,
    pairs_checked: usize,
    default_settled: usize,
    separated: usize,
    near: usize,
    contact: usize,
    disagreements: Vec<String>,
    /// Per arm, the links whose frames and Jacobians were checked.
    frame_links: [BTreeSet<String>; 2],
    jacobian_links: [BTreeSet<String>; 2],
}

fn check_arm(
    reference: &Reference,
    model: &Model,
    arm: usize,
    rec: &ArmRecord,
    frames: &mut ChainFrames,
    err: &mut Errors,
) {
    let chain = model.arm(arm).chain().expect("a cell's arm has a chain");
    let base = model.base_pose(arm);
    let n = chain.dof();
    chain.forward_kinematics(&base, &rec.q, frames);
    for f in &rec.frames {
        let k = link_index(chain, &f.link);
        let pose = &frames.pose[k];
        for r in 0..3 {
            for c in 0..3 {
                err.frames = err.frames.max((pose.rot[(r, c)] - f.rot[3 * r + c]).abs());
            }
            err.frames = err.frames.max((pose.trans[r] - f.trans[r]).abs());
        }
        err.frames_checked += 1;
        err.frame_links[arm].insert(f.link.clone());
    }
    let mut cols = vec![Vec3::zeros(); n];
    for j in &rec.jacobians {
        let k = link_index(chain, &j.link);
        let p = frames.pose[k].apply(&Vec3::from(j.point));
        chain.point_jacobian(frames, k, &p, &mut cols);
        assert_eq!(j.j.len(), 3 * n, "{}: Jacobian size", reference.cell);
        for (c, col) in cols.iter().enumerate() {
            for r in 0..3 {
                err.jacobians = err.jacobians.max((col[r] - j.j[r * n + c]).abs());
            }
        }
        err.jacobians_checked += 1;
        err.jacobian_links[arm].insert(j.link.clone());
    }
    if !rec.mass.is_empty() {
        let mut m = vec![0.0; n * n];
        mass_matrix(chain, frames, &mut m).expect("mass matrix");
        let mut upper = rec.mass.iter();
        for r in 0..n {
            for c in r..n {
                let want = upper.next().expect("n(n+1)/2 entries");
                err.mass = err.mass.max((m[r * n + c] - want).abs());
                err.mass = err.mass.max((m[c * n + r] - want).abs());
            }
        }
        err.mass_checked += 1;
    }
    if let Some(t) = &rec.rnea {
        let mut ws = DynamicsWorkspace::new(chain);
        let mut tau = vec![0.0; n];
        let g = Vec3::from(reference.gravity);
        inverse_dynamics(chain, &base, &rec.q, &t.dq, &t.ddq, &g, &mut tau, &mut ws)
            .expect("inverse dynamics");
        for (a, b) in tau.iter().zip(&t.tau) {
            err.torque = err.torque.max((a - b).abs());
        }
    }
}

/// The crate's minimum distance against the reference's, in both modes; `what` names the
/// pair set.
fn check_distance(
    cell: &str,
    what: &str,
    c: usize,
    model: &Model,
    q: [&[f64]; 2],
    rec: &DistanceRecord,
    err: &mut Errors,
) {
    let exact = rec.exact.unwrap_or_else(|| {
        panic!("{cell} #{c} {what}: the reference has no certified exact value")
    });
    assert!(rec.candidates.iter().all(|p| p.certified));
    err.coal_vs_exact = err.coal_vs_exact.max((rec.coal - exact).abs());
    // Coal per pair, separated pairs only (in contact it gives a signed depth).
    for p in rec.candidates.iter().filter(|p| p.exact > 0.0) {
        err.coal_pairs_vs_exact = err.coal_pairs_vs_exact.max((p.coal - p.exact).abs());
        err.coal_default_vs_exact = err
            .coal_default_vs_exact
            .max((p.coal_default - p.exact).abs());
    }
    if exact == 0.0 {
        err.contact += 1;
    } else if exact <= 0.05 {
        err.near += 1;
    } else {
        err.separated += 1;
    }
    let mut data = Data::new(model);
    let mut found = [0.0; 2];
    for (m, mode) in [DistanceMode::AllPairs, DistanceMode::Hierarchical]
        .into_iter()
        .enumerate()
    {
        let sep = guard::distance_only(model, &mut data, q[0], q[1], mode).expect("distance");
        found[m] = sep.distance;
        let e = (sep.distance - exact).abs();
        assert!(
            e <= DISTANCE_TOL,
            "{cell} #{c} {what} {mode:?}: distance {} but the exact one is {exact} (coal {})",
            sep.distance,
            rec.coal
        );
        err.distance_exact = err.distance_exact.max(e);
        err.distance_coal = err.distance_coal.max((sep.distance - rec.coal).abs());
        if exact == 0.0 {
            assert!(
                sep.collision,
                "{cell} #{c} {what} {mode:?}: contact not reported"
            );
        }
        // The closest pair is one of those the reference finds at the minimum (ties allowed).
        let pair = (
            body_ident(model, sep.owner1, sep.body1),
            body_ident(model, sep.owner2, sep.body2),
        );
        if exact > 0.0 {
            assert!(
                rec.candidates.iter().any(|p| {
                    p.exact <= exact + DISTANCE_TOL && (p.side1.clone(), p.side2.clone()) == pair
                }),
                "{cell} #{c} {what} {mode:?}: closest pair {pair:?} is not among the reference's"
            );
        }
        // Every pair the reference certified (those within 1e-5 m of coal's minimum) against
        // the crate's own distance for that pair. In contact the hierarchical search skips the
        // pairs after the first touching one whatever the reach (`fine_stage`), so there only
        // the all-pairs search reports the certified touching pair.
        if exact == 0.0 && mode == DistanceMode::Hierarchical {
            continue;
        }
        let reach = 2.0 * CANDIDATE_BAND;
        let sep = distance::distance_within(model, &mut data, q[0], q[1], mode, reach);
        let ours: Vec<_> = distance::pairs_within(model, &data, sep.distance, reach)
            .map(|(p, d, _, _)| {
                let s1 = body_ident(model, p.side1.0, usize::from(p.side1.1));
                let s2 = body_ident(model, p.side2.0, usize::from(p.side2.1));
                (s1, s2, d)
            })
            .collect();
        for p in &rec.candidates {
            let d = ours
                .iter()
                .find(|(s1, s2, _)| *s1 == p.side1 && *s2 == p.side2)
                .map(|o| o.2)
                .unwrap_or_else(|| {
                    panic!(
                        "{cell} #{c} {what} {mode:?}: pair {:?}–{:?} not within reach",
                        p.side1, p.side2
                    )
                });
            assert!(
                (d - p.exact).abs() <= DISTANCE_TOL,
                "{cell} #{c} {what} {mode:?}: pair {:?}–{:?} at {d}, exact {}",
                p.side1,
                p.side2,
                p.exact
            );
            err.pair_exact = err.pair_exact.max((d - p.exact).abs());
            err.pairs_checked += 1;
            if m > 0 || p.exact == 0.0 {
                continue;
            }
            if (p.coal_default - p.exact).abs() > DISTANCE_TOL {
                err.default_settled += 1;
            }
            if (p.coal - d).abs() > DISTANCE_TOL {
                err.disagreements.push(format!(
                    "{cell} #{c} {what} {mode:?} pair {:?}–{:?}: crate {d:.12e}, coal {:.12e}, \
                     exact {:.12e} — the crate is right (coal off by {:.2e})",
                    p.side1,
                    p.side2,
                    p.coal,
                    p.exact,
                    p.coal - p.exact
                ));
            }
        }
    }
    err.distances_checked += 1;
    if (found[0] - rec.coal).abs() > DISTANCE_TOL {
        let right = if (found[0] - exact).abs() <= DISTANCE_TOL {
            "the crate"
        } else {
            "neither"
        };
        err.disagreements.push(format!(
            "{cell} #{c} {what}: crate {:.12e}, coal {:.12e}, exact {:.12e} — {right} is right \
             (coal off by {:.2e})",
            found[0],
            rec.coal,
            exact,
            rec.coal - exact
        ));
    }
}

fn check_cell(cell: &str) {
    let reference = read_reference(cell);
    assert_eq!(reference.cell, cell);
    let path = root().join(&reference.cell_file);
    let model = Model::from_cell_file(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.pair_count(), reference.pairs, "{cell}: body pairs");
    // The arms alone: the same cell without its obstacles.
    let mut spec = cell::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let has_obstacles = !spec.obstacles.is_empty();
    spec.obstacles.clear();
    let arms_model = Model::from_cell(&spec).expect("cell without obstacles");

    let mut frames = Vec::new();
    for (a, info) in reference.arms.iter().enumerate() {
        let chain = model.arm(a).chain().expect("a cell's arm has a chain");
        assert_eq!(
            chain.joint_names,
            info.joints,
            "{cell} arm {}: inputs",
            a + 1
        );
        let mut ours: Vec<&str> = chain.links.iter().map(|l| l.name.as_str()).collect();
        let mut theirs: Vec<&str> = info.links.iter().map(String::as_str).collect();
        ours.sort_unstable();
        theirs.sort_unstable();
        assert_eq!(ours, theirs, "{cell} arm {}: chain links", a + 1);
        let owner = [Owner::Arm1, Owner::Arm2][a];
        let mut ours: Vec<(String, usize)> = (0..model.body_count(owner))
            .map(|i| {
                let (_, l, k) = body_ident(&model, owner, i);
                (l, k)
            })
            .collect();
        let mut theirs: Vec<(String, usize)> = info
            .bodies
            .iter()
            .map(|(l, k, _)| (l.clone(), *k))
            .collect();
        ours.sort();
        theirs.sort();
        assert_eq!(ours, theirs, "{cell} arm {}: bodies", a + 1);
        frames.push(ChainFrames::new(chain));
    }

    let random = reference
        .configurations
        .iter()
        .filter(|c| c.kind == "random")
        .count();
    assert!(random >= 200, "{cell}: {random} random configurations");
    let mut err = Errors::default();
    for (c, conf) in reference.configurations.iter().enumerate() {
        for (a, rec) in conf.arms.iter().enumerate() {
            check_arm(&reference, &model, a, rec, &mut frames[a], &mut err);
        }
        let q = [conf.arms[0].q.as_slice(), conf.arms[1].q.as_slice()];
        check_distance(
            cell,
            "all pairs",
            c,
            &model,
            q,
            &conf.distance.all,
            &mut err,
        );
        match (&conf.distance.arms, has_obstacles) {
            (Some(rec), true) => {
                check_distance(cell, "arm pairs", c, &arms_model, q, rec, &mut err)
            }
            (None, false) => {}
            _ => panic!("{cell} #{c}: arm-pair record present iff the cell has obstacles"),
        }
    }

    println!(
        "{cell}: {} configurations; minima checked: {} at more than 5 cm, {} within 5 cm, {} in \
         contact\n  \
         frames    max error {:.2e} ({} poses)\n  \
         Jacobians max error {:.2e} ({} points)\n  \
         M         max error {:.2e} ({} matrices), τ max error {:.2e}\n  \
         distance  max |crate − exact| {:.2e}, |crate − coal| {:.2e}, |coal − exact| {:.2e} \
         ({} minima, both modes)\n  \
         pairs     max |crate − exact| {:.2e} ({} certified pairs near the minimum, both modes)\n  \
         coal per pair (separated, within 1e-5 m of the minimum): max |coal − exact| {:.2e} \
         with GJK tolerance 1e-12, {:.2e} with coal's default (off by more than 1e-9 m on {} \
         pairs, where the exact value agrees with the crate)",
        reference.configurations.len(),
        err.separated,
        err.near,
        err.contact,
        err.frames,
        err.frames_checked,
        err.jacobians,
        err.jacobians_checked,
        err.mass,
        err.mass_checked,
        err.torque,
        err.distance_exact,
        err.distance_coal,
        err.coal_vs_exact,
        err.distances_checked,
        err.pair_exact,
        err.pairs_checked,
        err.coal_pairs_vs_exact,
        err.coal_default_vs_exact,
        err.default_settled,
    );
    for d in &err.disagreements {
        println!("  {d}");
    }

    // Every link's frame, and a point on every moving link, checked somewhere.
    for (a, info) in reference.arms.iter().enumerate() {
        let links: BTreeSet<String> = info.links.iter().cloned().collect();
        let moved: BTreeSet<String> = info.moved.iter().cloned().collect();
        assert_eq!(err.frame_links[a], links, "{cell} arm {}: frames", a + 1);
        assert_eq!(
            err.jacobian_links[a],
            moved,
            "{cell} arm {}: Jacobians",
            a + 1
        );
    }
    assert!(err.frames_checked >= 600 && err.jacobians_checked >= 400 && err.mass_checked >= 400);
    assert!(
        err.separated + err.near >= 200 && err.near >= 40,
        "{cell}: too few separated or near-contact minima"
    );
    assert!(
        err.frames <= FRAME_TOL,
        "{cell}: frames off by {:e}",
        err.frames
    );
    assert!(
        err.jacobians <= JACOBIAN_TOL,
        "{cell}: Jacobians off by {:e}",
        err.jacobians
    );
    assert!(err.mass <= MASS_TOL, "{cell}: M off by {:e}", err.mass);
    assert!(
        err.torque <= TORQUE_TOL,
        "{cell}: τ off by {:e}",
        err.torque
    );
}

#[test]
fn ur5_pair_matches_pinocchio_and_coal() {
    check_cell("ur5_pair");
}

#[test]
fn panda_pair_matches_pinocchio_and_coal() {
    check_cell("panda_pair");
}

#[test]
fn baxter_matches_pinocchio_and_coal() {
    check_cell("baxter");
}

#[test]
fn reference_files_are_for_the_shipped_cells() {
    for cell in ["ur5_pair", "panda_pair", "baxter"] {
        let r = read_reference(cell);
        assert!(Path::new(&root().join(&r.cell_file)).is_file());
        assert!(r.configurations.len() >= 250);
    }
}
