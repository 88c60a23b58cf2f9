//! The robot cell a run simulates: the paper's two PUMA 560s, or a cell file's two URDF arms.
//!
//! One [`World`] per run holds the guard's [`Model`] of the cell (the Rust-API guard uses it;
//! an FMU carries its own copy), the distance monitor's models, and builds each arm's
//! [`Plant`]: [`Puma560Plant`] for the PUMA cell, [`ChainPlant`] on the arm's URDF chain for a
//! cell file.
//!
//! The guard keeps the arms off each other and off the cell's obstacles alike, and its
//! `distance` is the smallest of all those pairs. The monitor measures the two separately —
//! arm to arm ([`World::monitor_arms`], the cell's pair filter applied) and arm to obstacle
//! ([`World::monitor_obstacles`]) — so that a run is judged on the arms' separation and a
//! table under them cannot hide it.

use crate::plant::{ChainPlant, Plant, Puma560Plant, GRAVITY};
use crate::scenario::Scenario;
use dual_arm_guard::cell::{self, BodyRef, CellSpec};
use dual_arm_guard::guard::{GuardConfig, Kinematics, Model, Owner};
use dual_arm_guard::robot::chain::{ChainFrames, Pose};
use dual_arm_guard::robot::puma560::{frames, BasePose};
use dual_arm_guard::Vec3;

/// The model identifier of the built-in PUMA cell's FMU (`fmu/DualArmGuard.fmu`).
pub const PUMA_CELL: &str = "DualArmGuard";

/// A run's robots.
#[derive(Debug, Clone)]
pub struct World {
    /// The guard's model of the cell, with the scenario's guard settings.
    pub model: Model,
    /// The monitor's model of the arms alone (the cell without its obstacles).
    pub monitor_arms: Model,
    /// The monitor's model of the arms against the obstacles (every arm-to-arm pair filtered
    /// out); `None` for a cell without obstacles.
    pub monitor_obstacles: Option<Model>,
    /// Whether the cell came from a cell file.
    pub from_cell_file: bool,
}

/// The cell's models for the monitor: arms only, and arms against obstacles only.
fn monitor_models(spec: &CellSpec, config: GuardConfig) -> Result<(Model, Option<Model>), String> {
    let bases = [spec.arms[0].base, spec.arms[1].base];
    let mut arms = spec.clone();
    arms.obstacles.clear();
    arms.ignore_pairs
        .retain(|(a, b)| !matches!(a, BodyRef::Obstacle(_)) && !matches!(b, BodyRef::Obstacle(_)));
    let arms = Model::from_cell_with(&arms, config, bases).map_err(|e| e.to_string())?;
    if spec.obstacles.is_empty() {
        return Ok((arms, None));
    }
    let names = |a: usize| {
        let mut v: Vec<String> = Vec::new();
        for b in &spec.arms[a].bodies {
            if !v.contains(&b.link_name) {
                v.push(b.link_name.clone());
            }
        }
        v
    };
    let mut obstacles = spec.clone();
    for l1 in names(0) {
        for l2 in names(1) {
            obstacles
                .ignore_pairs
                .push((BodyRef::Arm1(l1.clone()), BodyRef::Arm2(l2)));
        }
    }
    let obstacles = Model::from_cell_with(&obstacles, config, bases).map_err(|e| e.to_string())?;
    Ok((arms, Some(obstacles)))
}

impl World {
    /// The cell of `sc` with its guard settings: the PUMA pair without a `cell`, else the cell
    /// file read and resolved (its bases, bodies, obstacles and pair filter; the scenario's
    /// `guard` values replace the file's `[guard]` table, so a run states all of them).
    pub fn for_scenario(sc: &Scenario) -> Result<Self, String> {
        let config = sc.guard_config();
        let world = match &sc.cell {
            None => {
                let model = Model::new(config).map_err(|e| e.to_string())?;
                Self {
                    monitor_arms: model.clone(),
                    model,
                    monitor_obstacles: None,
                    from_cell_file: false,
                }
            }
            Some(path) => {
                let spec = cell::load(path).map_err(|e| e.to_string())?;
                let bases = [spec.arms[0].base, spec.arms[1].base];
                let model = Model::from_cell_with(&spec, config, bases)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                let (monitor_arms, monitor_obstacles) = monitor_models(&spec, config)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                Self {
                    model,
                    monitor_arms,
                    monitor_obstacles,
                    from_cell_file: true,
                }
            }
        };
        sc.check_dof(world.dof())?;
        Ok(world)
    }

    /// The cell's name: [`PUMA_CELL`] or the cell file's `name` (its FMU's model identifier).
    pub fn name(&self) -> &str {
        if self.from_cell_file {
            self.model.name()
        } else {
            PUMA_CELL
        }
    }

    /// The model identifier of the cell's FMU, which names its file (`<id>.fmu`): the name as
    /// a C identifier, as `fmi2::model_description::model_identifier` makes it (other
    /// characters become `_`, a leading digit gets a `_` before it).
    pub fn fmu_identifier(&self) -> String {
        let mut id: String = self
            .name()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
            id.insert(0, '_');
        }
        id
    }

    /// Joints of arm 1 and arm 2.
    pub fn dof(&self) -> [usize; 2] {
        [self.model.dof(0), self.model.dof(1)]
    }

    /// The two arms' plants for `sc`.
    pub fn plants(&self, sc: &Scenario) -> Result<[Box<dyn Plant>; 2], String> {
        let plant = |arm: usize| -> Result<Box<dyn Plant>, String> {
            match &self.model.arm(arm).kinematics {
                Kinematics::Puma560 => Ok(Box::new(Puma560Plant::new(sc.friction))),
                Kinematics::Chain { chain, base } => Ok(Box::new(
                    ChainPlant::new(chain.clone(), *base, Vec3::from(GRAVITY), &sc.viscous)
                        .map_err(|e| format!("arm {}: {e}", arm + 1))?,
                )),
            }
        };
        Ok([plant(0)?, plant(1)?])
    }

    /// The name of a body the arm-to-arm monitor reports: its link's name (`link2` … for the
    /// PUMA).
    pub fn monitor_body_name(&self, owner: Owner, body: usize) -> String {
        let m = &self.monitor_arms;
        if body < m.body_count(owner) {
            m.body_name(owner, body).to_string()
        } else {
            format!("body {body}")
        }
    }

    /// Points along arm `arm` at joint angles `q`, for drawing it: base, one point per joint
    /// (the frame origin of the first link it moves), and the tip (the link farthest down the
    /// tree). For the PUMA: base, shoulder (frame
    /// 1), elbow (frames 2, 3) and wrist centre (frame 6), as the paper's figures.
    pub fn skeleton(&self, arm: usize, q: &[f64]) -> Vec<Vec3> {
        match &self.model.arm(arm).kinematics {
            Kinematics::Puma560 => {
                let base: BasePose = *self.model.base(arm);
                match <&[f64; 6]>::try_from(q) {
                    Ok(q) => {
                        let f = frames(&base, q);
                        [0, 1, 2, 3, 6].iter().map(|&i| f.origin[i]).collect()
                    }
                    Err(_) => Vec::new(),
                }
            }
            Kinematics::Chain { chain, base } => {
                if q.len() != chain.dof() {
                    return Vec::new();
                }
                let mut f = ChainFrames::new(chain);
                chain.forward_kinematics(base, q, &mut f);
                let mut pts = vec![base.trans];
                // One point per joint: the frame of the first link it drives (mimic links
                // follow theirs and are left out).
                for input in 0..chain.dof() {
                    let first = chain
                        .links
                        .iter()
                        .position(|l| l.motion.is_some_and(|m| m.input == input));
                    if let Some(k) = first {
                        pts.push(f.pose[k].trans);
                    }
                }
                if let Some(tip) = f.pose.get(tip_link(chain)) {
                    pts.push(tip.trans);
                }
                pts
            }
        }
    }

    /// Indices into [`World::skeleton`] of the two points the top view traces: the elbow and
    /// the wrist centre (PUMA) or the tip (a cell arm).
    pub fn traced_points(&self, arm: usize) -> (usize, usize) {
        match &self.model.arm(arm).kinematics {
            Kinematics::Puma560 => (3, 4),
            Kinematics::Chain { chain, .. } => {
                // Base, one point per joint, the tip: the elbow is the middle joint's frame
                // (the UR5's elbow joint; a Panda's third, next to its elbow).
                let n = chain.dof();
                ((n / 2).max(1), n + 1)
            }
        }
    }

    /// Whether the traced end point is a wrist centre (PUMA) or a tool tip.
    pub fn end_label(&self, arm: usize) -> &'static str {
        match &self.model.arm(arm).kinematics {
            Kinematics::Puma560 => "wrist centre",
            Kinematics::Chain { .. } => "tip",
        }
    }

    /// The pose of arm `arm`'s root in the world.
    pub fn base_pose(&self, arm: usize) -> Pose {
        self.model.base_pose(arm)
    }
}

/// The link with the most ancestors (the first such): the tip of the arm's path, not a side
/// branch such as a URDF's extra `base` frame.
fn tip_link(chain: &dual_arm_guard::robot::chain::Chain) -> usize {
    let mut depth = vec![0usize; chain.links.len()];
    let mut best = 0;
    for (k, link) in chain.links.iter().enumerate() {
        if let Some(p) = link.parent.filter(|&p| p < k) {
            depth[k] = depth[p] + 1;
        }
        if depth[k] > depth[best] {
            best = k;
        }
    }
    best
}
