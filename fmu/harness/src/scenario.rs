//! Scenario files: every parameter of a run (poses, planned motion, controller gains, guard
//! gains, `d0`, force cap, communication step) comes from one JSON file, so that a user can run
//! their own cell without touching the code.
//!
//! ```json
//! {
//!   "defaults": { ...any run field... },
//!   "runs": [ { "name": "A_none", ...fields overriding the defaults... } ]
//! }
//! ```
//!
//! Each run is `defaults` deep-merged with the run's own object (objects merge key by key, any
//! other value replaces). Angles in the file are degrees, everything else SI. The fields:
//!
//! | field | meaning |
//! | --- | --- |
//! | `name`, `group`, `title` | identifiers: the CSV is `<name>.csv`; `group` (a string or a list) names the charts a run is drawn on |
//! | `duration`, `dt` | simulated time and integration step (s) |
//! | `arm1_deg`, `arm2_deg` | each arm's initial (and held) joint angles |
//! | `motions` | list of `{arm: 1|2, joint: 1..6, from_deg, to_deg, start, end, profile}` |
//! | `controller` | `{kp: [6], kd: [6]}`, the same for both arms (N·m/rad, N·m·s/rad) |
//! | `guard` | `{apply, k: [k1,k2,k3], d0, force_cap, ddf_time_constant, mass_ratio_limit (optional, default 0.5), comm_step}` |
//! | `friction` | whether the plant includes the drives' joint friction |
//!
//! `profile` is `"ramp"` (constant velocity from `start` to `end`, the team's choice for
//! scenario A) or `"quintic"` (zero velocity and acceleration at both ends).

use dual_arm_guard::guard::{Gains, GuardConfig};
use dual_arm_guard::robot::puma560::DOF;
use serde_json::{Map, Value};
use std::path::Path;

/// The paper's scenarios as shipped with the harness (`scenarios/paper.json`).
pub const PAPER_JSON: &str = include_str!("../scenarios/paper.json");

const DEG: f64 = std::f64::consts::PI / 180.0;

/// How a planned joint moves between its start and end times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// Constant velocity; the velocity steps at both ends.
    Ramp,
    /// Quintic polynomial with zero velocity and acceleration at both ends.
    Quintic,
}

/// One planned joint motion; before `start` the joint holds `from`, after `end` it holds `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Arm index, 0 or 1.
    pub arm: usize,
    /// Joint index, 0..6.
    pub joint: usize,
    /// Start angle (rad).
    pub from: f64,
    /// End angle (rad).
    pub to: f64,
    /// Start time (s).
    pub start: f64,
    /// End time (s).
    pub end: f64,
    /// Time profile.
    pub profile: Profile,
}

impl Motion {
    /// Planned angle, velocity and acceleration of the joint at time `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let span = self.end - self.start;
        let delta = self.to - self.from;
        if t <= self.start {
            return (self.from, 0.0, 0.0);
        }
        if t >= self.end {
            return (self.to, 0.0, 0.0);
        }
        let s = (t - self.start) / span;
        match self.profile {
            Profile::Ramp => (self.from + delta * s, delta / span, 0.0),
            Profile::Quintic => {
                let p = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
                let dp = (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / span;
                let ddp = (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / (span * span);
                (self.from + delta * p, delta * dp, delta * ddp)
            }
        }
    }
}

/// Joint-space PD gains of the tracking controller, per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerGains {
    /// Stiffness (N·m/rad).
    pub kp: [f64; DOF],
    /// Damping (N·m·s/rad).
    pub kd: [f64; DOF],
}

/// How the guard is put in the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardParams {
    /// Whether `Δτ` is added to the commanded torques (eq. 26). When false the guard still runs,
    /// as a sensor, so the unguarded run reports the same distance signal.
    pub apply: bool,
    /// `(k1, k2, k3)` of eq. 22.
    pub gains: Gains,
    /// `d0` of eq. 23 (m).
    pub d0: f64,
    /// Largest repulsion (N).
    pub force_cap: f64,
    /// Low-pass time constant of `f̈` (s).
    pub ddf_time_constant: f64,
    /// Bound on the sampled loop gain of the damper and inertia terms (`GuardConfig::mass_ratio_limit`).
    pub mass_ratio_limit: f64,
    /// Communication step: the guard is sampled every `comm_step` s and its `Δτ` held (s).
    pub comm_step: f64,
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Identifier, used for file names.
    pub name: String,
    /// Chart groups: runs of one group are drawn on shared charts.
    pub groups: Vec<String>,
    /// Human-readable description.
    pub title: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Integration step (s).
    pub dt: f64,
    /// Initial joint angles of both arms (rad); joints without a motion hold them.
    pub q0: [[f64; DOF]; 2],
    /// Planned joint motions.
    pub motions: Vec<Motion>,
    /// Tracking controller gains (both arms).
    pub controller: ControllerGains,
    /// The guard's parameters.
    pub guard: GuardParams,
    /// Whether the plant includes joint friction.
    pub friction: bool,
}

impl Scenario {
    /// The planned angles, velocities and accelerations of both arms at `t`.
    pub fn plan(&self, t: f64) -> [[[f64; DOF]; 2]; 3] {
        let mut q = self.q0;
        let mut dq = [[0.0; DOF]; 2];
        let mut ddq = [[0.0; DOF]; 2];
        for m in &self.motions {
            let (a, v, acc) = m.eval(t);
            q[m.arm][m.joint] = a;
            dq[m.arm][m.joint] = v;
            ddq[m.arm][m.joint] = acc;
        }
        [q, dq, ddq]
    }

    /// Number of integration steps.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }

    /// Integration steps per guard communication step.
    pub fn steps_per_sample(&self) -> usize {
        ((self.guard.comm_step / self.dt).round() as usize).max(1)
    }

    /// The guard configuration for this run: the library's defaults (the paper's cell, bases
    /// 0.60 m apart along y) with the file's gains, `d0`, cap and filter constant.
    pub fn guard_config(&self) -> GuardConfig {
        GuardConfig {
            gains: self.guard.gains,
            d0: self.guard.d0,
            force_cap: self.guard.force_cap,
            ddf_time_constant: self.guard.ddf_time_constant,
            mass_ratio_limit: self.guard.mass_ratio_limit,
            ..GuardConfig::default()
        }
    }

    /// The moving joints as `(arm, joint)`; the first is the one the charts follow.
    pub fn moving(&self) -> Option<(usize, usize)> {
        self.motions.first().map(|m| (m.arm, m.joint))
    }
}

/// Reads a scenario file.
pub fn load(path: &Path) -> Result<Vec<Scenario>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The scenarios shipped with the harness.
pub fn paper() -> Vec<Scenario> {
    parse(PAPER_JSON).expect("scenarios/paper.json is valid")
}

/// Parses a scenario file's text.
pub fn parse(text: &str) -> Result<Vec<Scenario>, String> {
    let root: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let defaults = root
        .get("defaults")
        .cloned()
        .unwrap_or(Value::Object(Map::new()));
    let runs = root
        .get("runs")
        .and_then(Value::as_array)
        .ok_or("the file needs a \"runs\" array")?;
    let mut out = Vec::with_capacity(runs.len());
    for (i, run) in runs.iter().enumerate() {
        let mut merged = defaults.clone();
        merge(&mut merged, run);
        let sc = from_value(&merged).map_err(|e| format!("run {}: {e}", i + 1))?;
        if out.iter().any(|o: &Scenario| o.name == sc.name) {
            return Err(format!("run {}: duplicate name '{}'", i + 1, sc.name));
        }
        out.push(sc);
    }
    Ok(out)
}

fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                merge(b.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
        (b, o) => *b = o.clone(),
    }
}

fn num(v: &Value, key: &str) -> Result<f64, String> {
    v.get(key)
        .and_then(Value::as_f64)
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{key}' must be a finite number"))
}

fn text(v: &Value, key: &str) -> Result<String, String> {
    v.get(key)
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| format!("'{key}' must be a string"))
}

fn array<const N: usize>(v: &Value, key: &str) -> Result<[f64; N], String> {
    let a = v
        .get(key)
        .and_then(Value::as_array)
        .filter(|a| a.len() == N)
        .ok_or_else(|| format!("'{key}' must be an array of {N} numbers"))?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{key}' must hold finite numbers"))?;
    }
    Ok(out)
}

fn index(v: &Value, key: &str, max: usize) -> Result<usize, String> {
    v.get(key)
        .and_then(Value::as_u64)
        .map(|x| x as usize)
        .filter(|x| (1..=max).contains(x))
        .map(|x| x - 1)
        .ok_or_else(|| format!("'{key}' must be an integer in 1..={max}"))
}

fn from_value(v: &Value) -> Result<Scenario, String> {
    let name = text(v, "name")?;
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    {
        return Err(format!(
            "name '{name}' must be non-empty ASCII letters, digits, _ - ."
        ));
    }
    let duration = num(v, "duration")?;
    let dt = num(v, "dt")?;
    if !(dt > 0.0 && duration >= dt) {
        return Err("need dt > 0 and duration >= dt".into());
    }
    let deg = |key| array::<DOF>(v, key).map(|a| a.map(|x| x * DEG));
    let q0 = [deg("arm1_deg")?, deg("arm2_deg")?];

    let mut motions = Vec::new();
    for m in v
        .get("motions")
        .and_then(Value::as_array)
        .ok_or("'motions' must be an array")?
    {
        let profile = match text(m, "profile")?.as_str() {
            "ramp" => Profile::Ramp,
            "quintic" => Profile::Quintic,
            other => return Err(format!("unknown profile '{other}' (ramp or quintic)")),
        };
        let (start, end) = (num(m, "start")?, num(m, "end")?);
        if end <= start {
            return Err("a motion needs end > start".into());
        }
        motions.push(Motion {
            arm: index(m, "arm", 2)?,
            joint: index(m, "joint", DOF)?,
            from: num(m, "from_deg")? * DEG,
            to: num(m, "to_deg")? * DEG,
            start,
            end,
            profile,
        });
    }

    let c = v.get("controller").ok_or("missing 'controller'")?;
    let controller = ControllerGains {
        kp: array(c, "kp")?,
        kd: array(c, "kd")?,
    };
    let g = v.get("guard").ok_or("missing 'guard'")?;
    let k: [f64; 3] = array(g, "k")?;
    let guard = GuardParams {
        apply: g
            .get("apply")
            .and_then(Value::as_bool)
            .ok_or("'guard.apply' must be true or false")?,
        gains: Gains {
            k1: k[0],
            k2: k[1],
            k3: k[2],
        },
        d0: num(g, "d0")?,
        force_cap: num(g, "force_cap")?,
        ddf_time_constant: num(g, "ddf_time_constant")?,
        mass_ratio_limit: match g.get("mass_ratio_limit") {
            None => GuardConfig::DEFAULT.mass_ratio_limit,
            Some(_) => num(g, "mass_ratio_limit")?,
        },
        comm_step: num(g, "comm_step")?,
    };
    if guard.comm_step < dt {
        return Err("guard.comm_step must be at least dt".into());
    }
    let ratio = guard.comm_step / dt;
    if (ratio - ratio.round()).abs() > 1e-9 {
        return Err("guard.comm_step must be a whole number of integration steps".into());
    }
    let sc = Scenario {
        groups: match v.get("group") {
            None => vec![name.clone()],
            Some(Value::String(g)) => vec![g.clone()],
            Some(Value::Array(a)) => a
                .iter()
                .map(|g| {
                    g.as_str()
                        .map(str::to_string)
                        .ok_or("'group' entries must be strings")
                })
                .collect::<Result<_, _>>()?,
            Some(_) => return Err("'group' must be a string or an array of strings".into()),
        },
        title: v
            .get("title")
            .and_then(Value::as_str)
            .unwrap_or(&name)
            .to_string(),
        name,
        duration,
        dt,
        q0,
        motions,
        controller,
        guard,
        friction: v.get("friction").and_then(Value::as_bool).unwrap_or(false),
    };
    sc.guard_config().validate().map_err(|e| e.to_string())?;
    Ok(sc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_and_quintic_meet_their_end_points() {
        for profile in [Profile::Ramp, Profile::Quintic] {
            let m = Motion {
                arm: 0,
                joint: 0,
                from: 0.0,
                to: 1.5,
                start: 1.0,
                end: 11.0,
                profile,
            };
            assert_eq!(m.eval(0.0), (0.0, 0.0, 0.0));
            assert_eq!(m.eval(12.0), (1.5, 0.0, 0.0));
            assert!((m.eval(6.0).0 - 0.75).abs() < 1e-12);
        }
    }

    #[test]
    fn runs_override_defaults_key_by_key() {
        let scs = paper();
        assert!(scs.len() >= 4);
        let (a, b) = (&scs[0], &scs[1]);
        assert_eq!(a.controller, b.controller);
        assert_ne!(a.name, b.name);
    }
}
