//! Robot cells described by files: a TOML cell file naming two arms (URDF chains) with their
//! bases, optional fixed obstacles, a pair filter and guard settings.
//!
//! Reading a cell resolves everything it refers to (URDFs, STL meshes) into a [`CellSpec`]: plain
//! data with no file references left, from which [`crate::guard::Model::from_cell`] builds the
//! guard's model. The readers face files from anywhere, so every one of them bounds what it
//! allocates by the size of its input and reports problems as a [`CellError`], never a panic.

pub mod arm;
pub mod file;
pub mod stl;
pub mod urdf;

pub use file::{load, load_str, load_str_with};

use crate::geometry::shape::Shape;
use crate::guard::DistanceMode;
use crate::robot::chain::{Chain, Pose};
use std::fmt;
use std::path::PathBuf;

/// What went wrong reading a cell: the file, where in it (line and key, when known), and why.
#[derive(Debug, Clone, PartialEq)]
pub struct CellError {
    /// The file being read (the cell file, a URDF or a mesh).
    pub file: PathBuf,
    /// 1-based line, when the parser knows it.
    pub line: Option<usize>,
    /// The key or element concerned (e.g. `arm[1].tip`, `joint 'elbow' <axis>`).
    pub key: Option<String>,
    /// The problem.
    pub message: String,
}

impl fmt::Display for CellError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": {key}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for CellError {}

/// One collision body of an arm: a convex shape fixed on a link of the arm's chain.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySpec {
    /// Index of the link in [`Chain::links`] that carries the body.
    pub link: usize,
    /// The URDF link name.
    pub link_name: String,
    /// Pose of the shape's frame in the link frame (the `<collision>`'s `<origin>`, with a
    /// mesh's `scale` already applied to its vertices).
    pub origin: Pose,
    /// The shape.
    pub shape: Shape,
}

/// One arm of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// The chain from `root` to `tip`, with every link its joints move.
    pub chain: Chain,
    /// Pose of the chain's root in the world.
    pub base: Pose,
    /// Collision bodies, in URDF order (link by link, then `<collision>` order).
    pub bodies: Vec<BodySpec>,
}

/// A fixed convex body in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleSpec {
    /// Its name (unique in the cell).
    pub name: String,
    /// Pose of the shape's frame in the world.
    pub pose: Pose,
    /// The shape.
    pub shape: Shape,
}

/// Which side of a pair a pair-filter entry names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BodyRef {
    /// Every body of the link with this name on arm 1.
    Arm1(String),
    /// Every body of the link with this name on arm 2.
    Arm2(String),
    /// The obstacle with this name.
    Obstacle(String),
}

/// Guard settings a cell may give (`[guard]`): each `None` keeps the default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardOverrides {
    /// `k1`.
    pub k1: Option<f64>,
    /// `k2`.
    pub k2: Option<f64>,
    /// `k3`.
    pub k3: Option<f64>,
    /// `d0`.
    pub d0: Option<f64>,
    /// `force_cap`.
    pub force_cap: Option<f64>,
    /// `ddf_time_constant`.
    pub ddf_time_constant: Option<f64>,
    /// `mass_ratio_limit`.
    pub mass_ratio_limit: Option<f64>,
    /// `distance_mode`.
    pub distance_mode: Option<DistanceMode>,
}

/// A cell with every file it names read and resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSpec {
    /// The cell's name (FMU model name, report titles).
    pub name: String,
    /// Arm 1 and arm 2.
    pub arms: [ArmSpec; 2],
    /// Fixed bodies checked against both arms.
    pub obstacles: Vec<ObstacleSpec>,
    /// Body pairs never checked.
    pub ignore_pairs: Vec<(BodyRef, BodyRef)>,
    /// The `[guard]` table.
    pub guard: GuardOverrides,
    /// Every file read, the cell file first (so an FMU can carry them as resources).
    pub files: Vec<PathBuf>,
}
