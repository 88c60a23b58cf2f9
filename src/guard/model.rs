//! The immutable description of a guarded cell: two arms' placements, every link body's
//! polytope and coarse model, the impedance gains and the distance mode.

use super::Error;
use crate::geometry::gjk::GjkConfig;
use crate::geometry::primitives::Coarse;
use crate::robot::links::{LinkGeometry, PUMA560_LINKS};
use crate::robot::puma560::{BasePose, DOF};
use crate::Vec3;

/// Largest base-position and body-vertex coordinate magnitude (m). Far beyond any work cell,
/// and far below where squared distances and GJK's simplex volumes overflow: with a base at
/// 1e300 m every coarse bound and GJK distance was infinite, no link pair was ever selected
/// and the distance query indexed out of bounds.
pub const MAX_COORDINATE: f64 = 1e3;

/// How the minimum distance between the arms is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DistanceMode {
    /// Coarse lower bounds for every pair, GJK in order of bound while a bound is below the best
    /// exact distance found. Gives the all-pairs answer with the fewest GJK calls.
    #[default]
    Hierarchical,
    /// GJK on every link pair (the paper's baseline, and the reference).
    AllPairs,
}

/// The impedance gains of `F = k1 f + k2 ḟ + k3 f̈` (eq. 22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Spring gain on `f(z)` (N·m).
    pub k1: f64,
    /// Damper gain on `ḟ(z)` (N·m·s).
    pub k2: f64,
    /// Inertia gain on `f̈(z)` (N·m·s²).
    pub k3: f64,
}

impl Gains {
    /// The paper's tuned gains, (6, 100, −15) (Fig. 14).
    pub const PAPER: Gains = Gains {
        k1: 6.0,
        k2: 100.0,
        k3: -15.0,
    };
}

/// Everything a user configures. `Default` is the paper's cell with the paper's tuned gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardConfig {
    /// Impedance gains.
    pub gains: Gains,
    /// Distance beyond which the guard does not act, `d0` of eq. 23 (m).
    ///
    /// Default 0.40 m. `f = max(z, 0)` has a kink at `d0`, so the exact `ḟ` jumps there from 0
    /// to `|ḋ|/d0²` and the damper term `k2 ḟ` switches on as a step of `k2 |ḋ| / d0²`. At the
    /// paper's sweep speed (the upper arm's elbow closes at ≈ 0.1 m/s) that step is 250 N at
    /// `d0 = 0.2 m` — half the cap, a kick that throws the arm back and makes it rebound ten
    /// times in scenario A — and 62 N at 0.4 m, where the approach is braked smoothly. 0.4 m
    /// is also well beyond the widest link half-section (0.16 m) plus the largest coarse-model
    /// error (66 mm). (Those runs predate [`GuardConfig::mass_ratio_limit`]; with it, 0.2 m no
    /// longer rebounds in A, but B does not come to rest within 20 s, while 0.4 m settles both.)
    pub d0: f64,
    /// Largest repulsion magnitude (N). Keeps the force finite as `d → 0` and inside a
    /// collision, where the guard applies exactly this value.
    pub force_cap: f64,
    /// Time constant of the first-order low-pass on the differenced `f̈` (s).
    ///
    /// Default 0.2 s. Near contact `f̈ ≈ −d̈/d²`, so `k3 f̈` is an acceleration feedback: an
    /// added mass of `k3/d²` along the normal. With the paper's `k3 = −15` that mass is
    /// negative and, at 0.1 m, −1500 kg — far beyond the arm's own effective mass at the contact
    /// point (a few kg) — which makes the closed loop unstable unless the term is confined to
    /// low frequencies (with 10 ms the arms are thrown into contact within a quarter second in
    /// the paper's scenarios). 0.2 s keeps the inertia term's slow shaping and removes that.
    /// Since [`GuardConfig::mass_ratio_limit`] bounds that added mass directly, 10 ms is stable
    /// too (scenarios A and B reach the same minimum distances, to 0.1 mm, as with 0.2 s); the
    /// filter still smooths the one-sample difference.
    pub ddf_time_constant: f64,
    /// Largest ratio `β` (dimensionless, ≥ 0; 0 turns the bounds off) of the damper and inertia
    /// terms' demands to the arms' effective mass along the normal `m_n`: the damper's
    /// per-sample gain `c·dt` and the inertia term's added mass `|k3|/d²` are each held at or
    /// below `β m_n` by scaling those terms down near contact (see `guard::impedance`).
    ///
    /// Default 0.5. Both grow like `1/d²`: with the paper's gains, at 1 ms, scenario A chattered
    /// between 0 and 500 N from sample to sample and crept into contact. `β = 1` would cancel
    /// the normal approach speed in one sample; 0.5 leaves margin for model error.
    pub mass_ratio_limit: f64,
    /// Base of arm 1 in the world.
    pub base1: BasePose,
    /// Base of arm 2 in the world.
    pub base2: BasePose,
    /// How the minimum distance is found.
    pub mode: DistanceMode,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl GuardConfig {
    /// The defaults, as a constant so the C ABI and the FMU's start values use the same one.
    pub const DEFAULT: GuardConfig = GuardConfig {
        gains: Gains::PAPER,
        d0: 0.40,
        force_cap: 500.0,
        ddf_time_constant: 0.2,
        mass_ratio_limit: 0.5,
        base1: BasePose::ARM1,
        base2: BasePose::ARM2,
        mode: DistanceMode::Hierarchical,
    };

    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), Error> {
        let g = &self.gains;
        if !(g.k1.is_finite() && g.k2.is_finite() && g.k3.is_finite()) {
            return Err(Error::InvalidConfig("gains k1, k2, k3 must be finite"));
        }
        if !(self.d0.is_finite() && self.d0 > 0.0) {
            return Err(Error::InvalidConfig("d0 must be finite and > 0"));
        }
        if !(self.force_cap.is_finite() && self.force_cap > 0.0) {
            return Err(Error::InvalidConfig("force_cap must be finite and > 0"));
        }
        if !(self.ddf_time_constant.is_finite() && self.ddf_time_constant >= 0.0) {
            return Err(Error::InvalidConfig(
                "ddf_time_constant must be finite and >= 0",
            ));
        }
        if !(self.mass_ratio_limit.is_finite() && self.mass_ratio_limit >= 0.0) {
            return Err(Error::InvalidConfig(
                "mass_ratio_limit must be finite and >= 0",
            ));
        }
        if !self.base1.is_finite() || !self.base2.is_finite() {
            return Err(Error::InvalidConfig("base poses must be finite"));
        }
        let near = |b: &BasePose| b.position.iter().all(|c| c.abs() <= MAX_COORDINATE);
        if !near(&self.base1) || !near(&self.base2) {
            return Err(Error::InvalidConfig(
                "base positions must be within ±1000 m of the origin",
            ));
        }
        Ok(())
    }
}

/// One collision body of an arm: a convex polytope fixed in a DH frame, and its coarse model.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The link number reported to users (2, 3, 4, 6 for the PUMA model).
    pub link: u8,
    /// The DH frame (1..=6) the body is fixed in; joints 1..=frame move it.
    pub frame: usize,
    /// Polytope vertices in the link frame.
    pub vertices: Vec<Vec3>,
    /// Coarse model in the link frame; the polytope must lie inside it.
    pub coarse: Coarse,
}

impl Body {
    /// The body of a PUMA 560 link as `puma560.md` defines it.
    pub fn from_link(link: &LinkGeometry) -> Self {
        Self {
            link: link.link,
            frame: link.frame,
            vertices: link.box_vertices(),
            coarse: link.coarse_model(),
        }
    }
}

/// The immutable description the step borrows: configuration, bodies (the same for both arms,
/// two identical PUMA 560s) and GJK settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    config: GuardConfig,
    bodies: Vec<Body>,
    gjk: GjkConfig,
}

/// Degrees of freedom of each arm.
pub const ARM_DOF: usize = DOF;

impl Model {
    /// The PUMA 560 cell of the paper (links 2, 3, 4 and the wrist + gripper) with `config`.
    pub fn new(config: GuardConfig) -> Result<Self, Error> {
        Self::with_bodies(config, PUMA560_LINKS.iter().map(Body::from_link).collect())
    }

    /// A cell whose arms carry `bodies` instead (for refined polytopes, or other link sets).
    pub fn with_bodies(config: GuardConfig, bodies: Vec<Body>) -> Result<Self, Error> {
        config.validate()?;
        if bodies.is_empty() {
            return Err(Error::InvalidConfig("at least one body per arm is needed"));
        }
        for b in &bodies {
            if b.vertices.is_empty() || !(1..=DOF).contains(&b.frame) {
                return Err(Error::InvalidConfig(
                    "every body needs vertices and a frame in 1..=6",
                ));
            }
            if b.vertices.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
                return Err(Error::InvalidConfig("body vertices must be finite"));
            }
            if b.vertices
                .iter()
                .any(|v| v.iter().any(|c| c.abs() > MAX_COORDINATE))
            {
                return Err(Error::InvalidConfig(
                    "body vertices must be within ±1000 m of their frame",
                ));
            }
        }
        if bodies.len() > u16::MAX as usize {
            return Err(Error::InvalidConfig("too many bodies"));
        }
        Ok(Self {
            config,
            bodies,
            gjk: GjkConfig::default(),
        })
    }

    /// The configuration this model was built from.
    pub fn config(&self) -> &GuardConfig {
        &self.config
    }

    /// The collision bodies of each arm.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// GJK settings.
    pub fn gjk_config(&self) -> &GjkConfig {
        &self.gjk
    }

    /// The base of arm `arm` (0 or 1).
    pub fn base(&self, arm: usize) -> &BasePose {
        if arm == 0 {
            &self.config.base1
        } else {
            &self.config.base2
        }
    }

    /// Number of link pairs between the two arms.
    pub fn pair_count(&self) -> usize {
        self.bodies.len() * self.bodies.len()
    }
}
