//! The guard FMU's variable table: the single source of the value references, of both FMI
//! versions' `modelDescription.xml` and of the documentation page.
//!
//! [`SIGNALS`] is the built-in PUMA 560 cell's table. A cell's table ([`Table::for_cell`]) is
//! derived from it: the joint signals sized to the cell's arms, the PUMA's yaw-only base of arm
//! 2 replaced by full `x, y, z, roll, pitch, yaw` bases of both arms, and the start values
//! taken from the cell. The XML writer and the FMU instance both read a [`Table`], so the cell
//! FMU's `modelDescription.xml` and the binary that checks it come from the same function.
//!
//! The parameter rows are the guard's parameter table ([`crate::guard::params`]): name,
//! description, unit, start and bounds, and through [`Signal::param`] the `GuardConfig` field
//! each sets, so the instance applies parameters by that table too. Value references of the
//! PUMA table are constants by name ([`vr`]); a cell's table resolves roles through an index
//! built once when it is made.
//!
//! The table lists *signals*; a signal of length 6 (joints) or 3 (points) stands for that many
//! scalar FMI variables named `signal[1]`, `signal[2]`, … (structured naming), with consecutive
//! value references starting at the signal's `vr`. Value references are unique across types
//! (a Real and an Integer never share one), so a VR alone names a variable.

use super::description::{self, Array, Scalar, Variables};
use crate::cell::CellSpec;
use crate::guard::params::{self, Param, Scope};
use crate::guard::{GuardConfig, Model};
use crate::robot::chain::{Chain, JointKind, Pose};
use crate::Mat3;
use std::sync::{Arc, OnceLock};

pub use super::description::{Causality, Kind, Variability};

/// What a signal means to the guard: binds the table to [`crate::guard`] without the guard
/// knowing of FMI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Joint angles of arm 1 (rad).
    Q1,
    /// Joint velocities of arm 1 (rad/s).
    Dq1,
    /// Joint angles of arm 2.
    Q2,
    /// Joint velocities of arm 2.
    Dq2,
    /// Torque corrections of arm 1 (N·m).
    Dtau1,
    /// Torque corrections of arm 2.
    Dtau2,
    /// Minimum distance (m).
    Distance,
    /// Closest point on arm 1 (m).
    P1,
    /// Closest point on arm 2 (m).
    P2,
    /// Repulsion magnitude F (N).
    Force,
    /// Link of arm 1 carrying p1.
    Link1,
    /// Link of arm 2 carrying p2.
    Link2,
    /// GJK calls of the step.
    GjkCalls,
    /// Contact flag.
    Collision,
    /// Joint-limit flag.
    LimitWarning,
    /// A field of the guard's configuration: the signal's [`Signal::param`] says which.
    Parameter,
    /// Arm 2 base x (cells).
    Base2X,
    /// Arm 2 base y (cells).
    Base2Y,
    /// Arm 2 base z (cells).
    Base2Z,
    /// Arm 2 base yaw (cells).
    Base2Yaw,
    /// Factor the damper and inertia terms were scaled by.
    DampingScale,
    /// Further factor on the inertia term.
    InertiaScale,
    /// Link pairs sharing the force.
    BlendedPairs,
    /// Arm 1 base x (cells).
    Base1X,
    /// Arm 1 base y (cells).
    Base1Y,
    /// Arm 1 base z (cells).
    Base1Z,
    /// Arm 1 base roll (cells).
    Base1Roll,
    /// Arm 1 base pitch (cells).
    Base1Pitch,
    /// Arm 1 base yaw (cells).
    Base1Yaw,
    /// Arm 2 base roll (cells).
    Base2Roll,
    /// Arm 2 base pitch (cells).
    Base2Pitch,
    /// How many of the `pair[k]` slots hold a pair.
    PairCount,
    /// `pair[k].distance` (one signal per slot: these roles are not in the role index, the
    /// table's [`PairLayout`] places them).
    PairDistance,
    /// `pair[k].signed_distance`.
    PairSignedDistance,
    /// `pair[k].normal`.
    PairNormal,
    /// `pair[k].p1`.
    PairP1,
    /// `pair[k].p2`.
    PairP2,
    /// `pair[k].jd`: the distance Jacobian row.
    PairJd,
    /// `pair[k].link1`.
    PairLink1,
    /// `pair[k].link2`.
    PairLink2,
}

/// Number of [`Role`]s (the size of a table's role index).
pub const ROLE_COUNT: usize = Role::PairLink2 as usize + 1;

impl Role {
    /// The arm (0 or 1) a joint signal belongs to.
    pub const fn arm(self) -> usize {
        match self {
            Role::Q2 | Role::Dq2 | Role::Dtau2 => 1,
            _ => 0,
        }
    }

    /// Whether signals of this role repeat, one per `pair[k]` slot (so the role index cannot
    /// hold them).
    pub const fn per_pair(self) -> bool {
        matches!(
            self,
            Role::PairDistance
                | Role::PairSignedDistance
                | Role::PairNormal
                | Role::PairP1
                | Role::PairP2
                | Role::PairJd
                | Role::PairLink1
                | Role::PairLink2
        )
    }
}

/// How the elements of a vector signal are labelled in descriptions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Index {
    /// A scalar.
    None,
    /// Joints 1..n of the signal's arm.
    Joint,
    /// World x, y, z.
    Axis,
    /// The joints of arm 1, then those of arm 2 (a distance Jacobian row).
    Columns,
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    /// Name (scalar) or array name (vector).
    pub name: &'static str,
    /// Value reference of the first element.
    pub vr: u32,
    /// Number of scalar variables (1, 3, or the arm's joint count).
    pub len: u32,
    /// How the elements are labelled.
    pub index: Index,
    /// Base type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// What the guard does with it.
    pub role: Role,
    /// Unit (one of [`UNITS`]), if any.
    pub unit: Option<&'static str>,
    /// Start value of inputs and parameters (booleans and integers too, as numbers).
    pub start: Option<f64>,
    /// Smallest allowed value (documented in the XML as `min`).
    pub min: Option<f64>,
    /// Largest allowed value.
    pub max: Option<f64>,
    /// Description; vector elements get the element label appended.
    pub description: &'static str,
    /// The guard parameter a [`Role::Parameter`] signal sets.
    pub param: Option<&'static Param>,
}

/// Template of an input signal: one value per joint, start 0.
const INPUT: Signal = Signal {
    name: "",
    vr: 0,
    len: 6,
    index: Index::Joint,
    kind: Kind::Real,
    causality: Causality::Input,
    role: Role::Q1,
    unit: None,
    start: Some(0.0),
    min: None,
    max: None,
    description: "",
    param: None,
};

/// Template of an output signal: a scalar Real with no start (initial = calculated).
const OUTPUT: Signal = Signal {
    len: 1,
    index: Index::None,
    causality: Causality::Output,
    start: None,
    ..INPUT
};

/// Template of a parameter: a fixed scalar Real.
const PARAMETER: Signal = Signal {
    causality: Causality::Parameter,
    ..OUTPUT
};

/// The PUMA FMU's model identifier: the binary's name (the functions are exported without a
/// prefix, so one binary serves any identifier).
pub const MODEL_IDENTIFIER: &str = "DualArmGuard";

/// `DefaultExperiment`: scenario A's 10 s at the guard's 1 kHz sample rate.
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 10.0, 1e-3);

/// The defaults the parameters start from (each row's [`Param::default`]).
pub const DEFAULT_CONFIG: GuardConfig = GuardConfig::DEFAULT;

/// The parameter signal of `p` at `vr`: name, description, unit, start and bounds are the
/// guard's parameter table's, so the FMU cannot drift from the library.
const fn parameter(p: &'static Param, vr: u32) -> Signal {
    Signal {
        name: p.name,
        vr,
        kind: if p.integer { Kind::Integer } else { Kind::Real },
        role: Role::Parameter,
        unit: p.unit,
        start: Some(p.default),
        min: p.min,
        max: p.max,
        description: p.description,
        param: Some(p),
        ..PARAMETER
    }
}

/// The table. Order: inputs, outputs, parameters, then later additions appended so that no VR
/// moves; VRs are consecutive from 0 (a test checks).
pub const SIGNALS: [Signal; 30] = [
    Signal {
        name: "arm1.q",
        vr: 0,
        role: Role::Q1,
        unit: Some("rad"),
        description: "Joint angle of arm 1",
        ..INPUT
    },
    Signal {
        name: "arm1.dq",
        vr: 6,
        role: Role::Dq1,
        unit: Some("rad/s"),
        description: "Joint velocity of arm 1",
        ..INPUT
    },
    Signal {
        name: "arm2.q",
        vr: 12,
        role: Role::Q2,
        unit: Some("rad"),
        description: "Joint angle of arm 2",
        ..INPUT
    },
    Signal {
        name: "arm2.dq",
        vr: 18,
        role: Role::Dq2,
        unit: Some("rad/s"),
        description: "Joint velocity of arm 2",
        ..INPUT
    },
    Signal {
        name: "arm1.dtau",
        vr: 24,
        len: 6,
        index: Index::Joint,
        role: Role::Dtau1,
        unit: Some("N.m"),
        description: "Joint torque correction of arm 1 (added to its commanded torque)",
        ..OUTPUT
    },
    Signal {
        name: "arm2.dtau",
        vr: 30,
        len: 6,
        index: Index::Joint,
        role: Role::Dtau2,
        unit: Some("N.m"),
        description: "Joint torque correction of arm 2 (added to its commanded torque)",
        ..OUTPUT
    },
    Signal {
        name: "distance",
        vr: 36,
        role: Role::Distance,
        unit: Some("m"),
        description: "Minimum distance between the arms' link bodies; 0 in contact",
        ..OUTPUT
    },
    Signal {
        name: "p1",
        vr: 37,
        len: 3,
        index: Index::Axis,
        role: Role::P1,
        unit: Some("m"),
        description: "Closest point on arm 1, world frame",
        ..OUTPUT
    },
    Signal {
        name: "p2",
        vr: 40,
        len: 3,
        index: Index::Axis,
        role: Role::P2,
        unit: Some("m"),
        description: "Closest point on arm 2, world frame",
        ..OUTPUT
    },
    Signal {
        name: "force",
        vr: 43,
        role: Role::Force,
        unit: Some("N"),
        description: "Repulsion magnitude F = k1 f + s2 (k2 f' + s3 k3 f''), clamped to [0, force_cap]; s2, s3 are damping_scale and inertia_scale (1 away from contact)",
        ..OUTPUT
    },
    Signal {
        name: "link1",
        vr: 44,
        kind: Kind::Integer,
        role: Role::Link1,
        description: "Link of arm 1 carrying p1 (2, 3, 4, or 6 for wrist and gripper)",
        ..OUTPUT
    },
    Signal {
        name: "link2",
        vr: 45,
        kind: Kind::Integer,
        role: Role::Link2,
        description: "Link of arm 2 carrying p2 (2, 3, 4, or 6 for wrist and gripper)",
        ..OUTPUT
    },
    Signal {
        name: "gjk_calls",
        vr: 46,
        kind: Kind::Integer,
        role: Role::GjkCalls,
        description: "GJK distance queries made by the last step",
        ..OUTPUT
    },
    Signal {
        name: "collision",
        vr: 47,
        kind: Kind::Boolean,
        role: Role::Collision,
        description: "True when the arms touch or overlap (F is then force_cap)",
        ..OUTPUT
    },
    Signal {
        name: "limit_warning",
        vr: 48,
        kind: Kind::Boolean,
        role: Role::LimitWarning,
        description: "True when a joint angle of either arm is beyond its limit (the guard still computes)",
        ..OUTPUT
    },
    parameter(&params::K1, 49),
    parameter(&params::K2, 50),
    parameter(&params::K3, 51),
    parameter(&params::D0, 52),
    parameter(&params::FORCE_CAP, 53),
    parameter(&params::BASE2_X, 54),
    parameter(&params::BASE2_Y, 55),
    parameter(&params::BASE2_Z, 56),
    parameter(&params::BASE2_YAW, 57),
    parameter(&params::DISTANCE_MODE, 58),
    parameter(&params::DDF_TIME_CONSTANT, 59),
    parameter(&params::MASS_RATIO_LIMIT, 60),
    Signal {
        name: "damping_scale",
        unit: Some("1"),
        vr: 61,
        role: Role::DampingScale,
        description: "Factor in [0, 1] the damper and inertia terms were scaled by to keep the sampled loop stable (1 = the paper's law unchanged)",
        ..OUTPUT
    },
    Signal {
        name: "inertia_scale",
        unit: Some("1"),
        vr: 62,
        role: Role::InertiaScale,
        description: "Further factor in [0, 1] on the inertia term, keeping its added mass below mass_ratio_limit times the effective mass",
        ..OUTPUT
    },
    Signal {
        name: "blended_pairs",
        vr: 63,
        kind: Kind::Integer,
        role: Role::BlendedPairs,
        description: "Link pairs sharing the force: 1 unless another pair is within 12 mm of the closest",
        ..OUTPUT
    },
];

/// The most `pair[k]` slots an FMU can have (`cargo fmu --pairs K`, `0 ≤ K ≤` this): the
/// binary recognizes a table by its GUID, so it tries each `K` up to this bound.
pub const MAX_FMU_PAIRS: usize = 16;

/// The `K` of `cargo fmu` without `--pairs`: the guard's own default.
pub const DEFAULT_FMU_PAIRS: usize = crate::guard::pairs::DEFAULT_PAIRS;

/// Names and descriptions of one `pair[k]` slot's signals (static, as every row's are).
struct PairRows {
    distance: (&'static str, &'static str),
    signed_distance: (&'static str, &'static str),
    normal: (&'static str, &'static str),
    p1: (&'static str, &'static str),
    p2: (&'static str, &'static str),
    jd: (&'static str, &'static str),
    link1: (&'static str, &'static str),
    link2: (&'static str, &'static str),
}

macro_rules! pair_rows {
    ($($k:literal)*) => {
        [$(PairRows {
            distance: (
                concat!("pair[", $k, "].distance"),
                concat!("Closest pair ", $k, " (ranked by distance, then by penetration depth, \
                    then by pair index): distance between its bodies; 0 in contact; \
                    1.7976931348623157e308 when the slot is empty (see pair_count)"),
            ),
            signed_distance: (
                concat!("pair[", $k, "].signed_distance"),
                concat!("Closest pair ", $k, ": the distance apart, minus the penetration \
                    depth in contact (the quantity pair[", $k, "].jd is the gradient of); \
                    1.7976931348623157e308 when the slot is empty"),
            ),
            normal: (
                concat!("pair[", $k, "].normal"),
                concat!("Closest pair ", $k, ": unit normal from its arm-1 side towards its \
                    arm-2 side, in contact the direction of least penetration (0 in an empty slot)"),
            ),
            p1: (
                concat!("pair[", $k, "].p1"),
                concat!("Closest pair ", $k, ": witness point on the arm-1 side (in contact \
                    the deepest point), world frame (0 in an empty slot)"),
            ),
            p2: (
                concat!("pair[", $k, "].p2"),
                concat!("Closest pair ", $k, ": witness point on the arm-2 side, world frame (0 \
                    in an empty slot)"),
            ),
            jd: (
                concat!("pair[", $k, "].jd"),
                concat!("Closest pair ", $k, ": distance Jacobian row J_d = [-n' J1(p1), \
                    n' J2(p2)], so that d(signed_distance)/dt = J_d [dq1; dq2] (0 in an empty slot)"),
            ),
            link1: (
                concat!("pair[", $k, "].link1"),
                concat!("Closest pair ", $k, ": link of its arm-1 side, numbered as link1 \
                    (0 for an obstacle or an empty slot)"),
            ),
            link2: (
                concat!("pair[", $k, "].link2"),
                concat!("Closest pair ", $k, ": link of its arm-2 side, numbered as link2 \
                    (0 for an obstacle or an empty slot)"),
            ),
        }),*]
    };
}

const PAIR_ROWS: [PairRows; MAX_FMU_PAIRS] = pair_rows!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);

/// The signal `pair_count` and `k` slots' signals of a model with `width = n1 + n2` joints,
/// value references from `vr`: in each slot `distance, signed_distance, normal[3], p1[3],
/// p2[3], jd[width]` (the layout of [`crate::guard::pairs::ClosestPairs::write_flat`]), then
/// `link1, link2`. Appended after every other signal, so that no VR moves and `K = 0` is the
/// table without pairs.
fn pair_signals(k: usize, width: u32, mut vr: u32) -> Vec<Signal> {
    if k == 0 {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(1 + 8 * k);
    let mut push = |s: Signal, out: &mut Vec<Signal>| {
        out.push(Signal { vr, ..s });
        vr += s.len;
    };
    push(
        Signal {
            name: "pair_count",
            kind: Kind::Integer,
            role: Role::PairCount,
            description: "How many of the pair[k] slots hold a pair: the body pairs within d0 of \
                          the minimum distance, at most the FMU's number of slots (cargo fmu \
                          --pairs K)",
            ..OUTPUT
        },
        &mut out,
    );
    for rows in PAIR_ROWS.iter().take(k) {
        let real =
            |(name, description): (&'static str, &'static str), role, len, index, unit| Signal {
                name,
                len,
                index,
                role,
                unit,
                description,
                ..OUTPUT
            };
        let m = Some("m");
        for s in [
            real(rows.distance, Role::PairDistance, 1, Index::None, m),
            real(
                rows.signed_distance,
                Role::PairSignedDistance,
                1,
                Index::None,
                m,
            ),
            real(rows.normal, Role::PairNormal, 3, Index::Axis, Some("1")),
            real(rows.p1, Role::PairP1, 3, Index::Axis, m),
            real(rows.p2, Role::PairP2, 3, Index::Axis, m),
            real(rows.jd, Role::PairJd, width, Index::Columns, Some("m/rad")),
        ] {
            push(s, &mut out);
        }
        for ((name, description), role) in
            [(rows.link1, Role::PairLink1), (rows.link2, Role::PairLink2)]
        {
            push(
                Signal {
                    name,
                    kind: Kind::Integer,
                    role,
                    description,
                    ..OUTPUT
                },
                &mut out,
            );
        }
    }
    out
}

/// Where a table's `pair[k]` slots are: slot `i` (0-based) starts at `first + i·stride` with
/// `distance`; its Jacobian row is at `+ 11`, its links at `+ 11 + width` and `+ 12 + width`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairLayout {
    /// Number of slots, `K`.
    pub k: usize,
    /// VR of `pair_count`.
    pub count: usize,
    /// VR of `pair[1].distance`.
    pub first: usize,
    /// VRs per slot: `13 + width`.
    pub stride: usize,
    /// `n1 + n2`, the Jacobian row's length.
    pub width: usize,
}

impl PairLayout {
    /// Offset of the Jacobian row in a slot (the flat layout's head).
    pub const JD: usize = crate::guard::pairs::FLAT_HEAD;

    /// The layout of `signals`' pair slots, if it has any (checked against [`pair_signals`]'s
    /// order, so a table built otherwise is refused rather than misread).
    fn of(signals: &[Signal]) -> Result<Option<PairLayout>, String> {
        let Some(count) = signals.iter().find(|s| s.role == Role::PairCount) else {
            return Ok(None);
        };
        let slots: Vec<&Signal> = signals
            .iter()
            .filter(|s| s.role == Role::PairDistance)
            .collect();
        let width = signals
            .iter()
            .find(|s| s.role == Role::PairJd)
            .map_or(0, |s| s.len as usize);
        let layout = PairLayout {
            k: slots.len(),
            count: count.vr as usize,
            first: slots.first().map_or(0, |s| s.vr as usize),
            stride: 13 + width,
            width,
        };
        let roles = [
            (Role::PairDistance, 0),
            (Role::PairSignedDistance, 1),
            (Role::PairNormal, 2),
            (Role::PairP1, 5),
            (Role::PairP2, 8),
            (Role::PairJd, Self::JD),
            (Role::PairLink1, Self::JD + width),
            (Role::PairLink2, Self::JD + width + 1),
        ];
        for (role, offset) in roles {
            let vrs: Vec<usize> = signals
                .iter()
                .filter(|s| s.role == role)
                .map(|s| s.vr as usize)
                .collect();
            let expected: Vec<usize> = (0..layout.k)
                .map(|i| layout.first + i * layout.stride + offset)
                .collect();
            if vrs != expected {
                return Err(format!("the pair slots' {role:?} signals are out of place"));
            }
        }
        Ok(Some(layout))
    }
}

/// Every signal, in VR order.
pub fn signals() -> impl Iterator<Item = &'static Signal> {
    SIGNALS.iter()
}

/// Number of scalar variables of [`SIGNALS`] (and one past its largest VR): the PUMA table
/// without pair slots; `pair_count` and the slots follow.
pub const VARIABLE_COUNT: usize = {
    let last = &SIGNALS[SIGNALS.len() - 1];
    (last.vr + last.len) as usize
};

pub use super::description::UNITS;

/// One scalar FMI variable, expanded from its signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its signal.
    pub signal: Signal,
    /// Element index (0-based) within the signal.
    pub element: usize,
    /// Value reference.
    pub vr: u32,
    /// Full name, e.g. `arm1.q[3]`.
    pub name: String,
    /// Full description.
    pub description: String,
    /// Unit: the signal's, except for a cell's prismatic joints (m, m/s, N).
    pub unit: Option<&'static str>,
    /// Index of its signal in the table.
    pub signal_index: usize,
}

/// All scalar variables of the PUMA table in VR order.
pub fn variables() -> Vec<Variable> {
    Table::puma().variables().to_vec()
}

/// The first value reference of the PUMA table's signal `name`, at compile time (a missing name
/// fails the build where a constant uses it).
pub const fn signal_vr(name: &str) -> u32 {
    let mut i = 0;
    while i < SIGNALS.len() {
        if str_eq(SIGNALS[i].name, name) {
            return SIGNALS[i].vr;
        }
        i += 1;
    }
    panic!("no such signal in the PUMA table")
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Value references of the PUMA table's signals, by name from [`SIGNALS`] (a vector signal's
/// first element; the others follow it). For tests, benches and tools that address the
/// built-in FMU; a cell's FMU resolves names through its [`Table`] ([`Table::vr`]).
pub mod vr {
    use super::signal_vr;
    /// `arm1.q[1]`; `arm1.dq`, `arm2.q`, `arm2.dq` follow, 6 each.
    pub const ARM1_Q: u32 = signal_vr("arm1.q");
    /// `arm1.dq[1]`.
    pub const ARM1_DQ: u32 = signal_vr("arm1.dq");
    /// `arm2.q[1]`.
    pub const ARM2_Q: u32 = signal_vr("arm2.q");
    /// `arm2.dq[1]`.
    pub const ARM2_DQ: u32 = signal_vr("arm2.dq");
    /// `arm1.dtau[1]`; `arm2.dtau`, `distance`, `p1`, `p2`, `force` follow.
    pub const ARM1_DTAU: u32 = signal_vr("arm1.dtau");
    /// `arm2.dtau[1]`.
    pub const ARM2_DTAU: u32 = signal_vr("arm2.dtau");
    /// `distance`.
    pub const DISTANCE: u32 = signal_vr("distance");
    /// `p1[1]`.
    pub const P1: u32 = signal_vr("p1");
    /// `p2[1]`.
    pub const P2: u32 = signal_vr("p2");
    /// `force`.
    pub const FORCE: u32 = signal_vr("force");
    /// `link1`.
    pub const LINK1: u32 = signal_vr("link1");
    /// `link2`.
    pub const LINK2: u32 = signal_vr("link2");
    /// `gjk_calls`.
    pub const GJK_CALLS: u32 = signal_vr("gjk_calls");
    /// `collision`.
    pub const COLLISION: u32 = signal_vr("collision");
    /// `limit_warning`.
    pub const LIMIT_WARNING: u32 = signal_vr("limit_warning");
    /// `damping_scale`.
    pub const DAMPING_SCALE: u32 = signal_vr("damping_scale");
    /// `inertia_scale`.
    pub const INERTIA_SCALE: u32 = signal_vr("inertia_scale");
    /// `blended_pairs`.
    pub const BLENDED_PAIRS: u32 = signal_vr("blended_pairs");
    /// The inputs q1, dq1, q2, dq2 as one block.
    pub const INPUTS: std::ops::Range<u32> = ARM1_Q..ARM2_DQ + 6;
    /// The outputs dtau1, dtau2, distance, p1, p2, force as one block (what a master reads
    /// each step).
    pub const STEP_OUTPUTS: std::ops::Range<u32> = ARM1_DTAU..FORCE + 1;
    /// `pair_count`, in a PUMA FMU with pair slots (`K ≥ 1`, the default 4).
    pub const PAIR_COUNT: u32 = super::VARIABLE_COUNT as u32;
    /// `pair[1].distance`: slot `k` (1-based) starts at `PAIR_FIRST + (k − 1) PAIR_STRIDE`
    /// (see [`super::PairLayout`]).
    pub const PAIR_FIRST: u32 = PAIR_COUNT + 1;
    /// VRs per pair slot of the PUMA (6 + 6 joints).
    pub const PAIR_STRIDE: u32 = 13 + 12;
}

/// The GUID of the PUMA FMU `cargo fmu` builds (with [`DEFAULT_FMU_PAIRS`] pair slots): a
/// hash of everything in the table (names, descriptions, VRs, types, causalities, units,
/// starts, bounds), so it changes whenever the table does and an FMU binary refuses a
/// `modelDescription.xml` from another table.
pub fn guid() -> &'static str {
    puma_table(DEFAULT_FMU_PAIRS).guid()
}

/// The GUID of any PUMA-shaped table (so a test can show that changing a row changes it).
/// [`SIGNALS`] alone, without pair slots, hashes to the GUID the FMU had before it had them.
pub fn guid_of(table: &[Signal]) -> String {
    let mut canon = String::from("DualArmGuard;fmi2;");
    canon_signals(&mut canon, table);
    guid_of_text(&canon)
}

fn canon_signals(canon: &mut String, table: &[Signal]) {
    for s in table {
        let num = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:016x}", x.to_bits()));
        *canon += &format!(
            "{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{};",
            s.name,
            s.description,
            s.vr,
            s.len,
            match s.index {
                Index::None => "scalar",
                Index::Joint => "joint",
                Index::Axis => "axis",
                Index::Columns => "columns",
            },
            s.kind.name(),
            s.causality.name(),
            variability(s).name(),
            s.unit.unwrap_or("-"),
            num(s.start),
            num(s.min),
            num(s.max),
        );
    }
}

/// A UUID-shaped GUID hashing `canon`.
fn guid_of_text(canon: &str) -> String {
    description::token_of(canon)
}

/// The base parameters of a cell's FMU, replacing the PUMA table's yaw-only `arm2.base.*`
/// (start values from the cell).
const CELL_BASES: [Signal; 12] = {
    const M: Signal = Signal {
        unit: Some("m"),
        start: Some(0.0),
        ..PARAMETER
    };
    const R: Signal = Signal {
        unit: Some("rad"),
        ..M
    };
    [
        Signal {
            name: "arm1.base.x",
            role: Role::Base1X,
            description: "Arm 1 base position x, world frame",
            ..M
        },
        Signal {
            name: "arm1.base.y",
            role: Role::Base1Y,
            description: "Arm 1 base position y, world frame",
            ..M
        },
        Signal {
            name: "arm1.base.z",
            role: Role::Base1Z,
            description: "Arm 1 base position z, world frame",
            ..M
        },
        Signal {
            name: "arm1.base.roll",
            role: Role::Base1Roll,
            description: "Arm 1 base roll: R = Rz(yaw) Ry(pitch) Rx(roll), as a URDF origin's rpy",
            ..R
        },
        Signal {
            name: "arm1.base.pitch",
            role: Role::Base1Pitch,
            description: "Arm 1 base pitch (see arm1.base.roll)",
            ..R
        },
        Signal {
            name: "arm1.base.yaw",
            role: Role::Base1Yaw,
            description: "Arm 1 base yaw (see arm1.base.roll)",
            ..R
        },
        Signal {
            name: "arm2.base.x",
            role: Role::Base2X,
            description: "Arm 2 base position x, world frame",
            ..M
        },
        Signal {
            name: "arm2.base.y",
            role: Role::Base2Y,
            description: "Arm 2 base position y, world frame",
            ..M
        },
        Signal {
            name: "arm2.base.z",
            role: Role::Base2Z,
            description: "Arm 2 base position z, world frame",
            ..M
        },
        Signal {
            name: "arm2.base.roll",
            role: Role::Base2Roll,
            description: "Arm 2 base roll: R = Rz(yaw) Ry(pitch) Rx(roll), as a URDF origin's rpy",
            ..R
        },
        Signal {
            name: "arm2.base.pitch",
            role: Role::Base2Pitch,
            description: "Arm 2 base pitch (see arm2.base.roll)",
            ..R
        },
        Signal {
            name: "arm2.base.yaw",
            role: Role::Base2Yaw,
            description: "Arm 2 base yaw (see arm2.base.roll)",
            ..R
        },
    ]
};

/// The base roles of arm `arm` in `x, y, z, roll, pitch, yaw` order.
pub const CELL_BASE_ROLES: [[Role; 6]; 2] = [
    [
        Role::Base1X,
        Role::Base1Y,
        Role::Base1Z,
        Role::Base1Roll,
        Role::Base1Pitch,
        Role::Base1Yaw,
    ],
    [
        Role::Base2X,
        Role::Base2Y,
        Role::Base2Z,
        Role::Base2Roll,
        Role::Base2Pitch,
        Role::Base2Yaw,
    ],
];

/// Descriptions of the link outputs for a cell (the PUMA's name its fixed link numbers).
const CELL_LINK_DESCRIPTIONS: [&str; 2] = [
    "Link of arm 1 carrying p1: its 1-based position among arm 1's links with collision bodies, in chain order (0 when p1 is on an obstacle)",
    "Link of arm 2 carrying p2: its 1-based position among arm 2's links with collision bodies, in chain order (0 when p2 is on an obstacle)",
];

/// What a cell's table says about one joint: its URDF name and whether it is prismatic.
#[derive(Debug, Clone, PartialEq)]
struct JointInfo {
    name: String,
    prismatic: bool,
}

/// `x, y, z, roll, pitch, yaw` of a pose, with `R = Rz(yaw) Ry(pitch) Rx(roll)` (URDF's
/// convention, the inverse of [`Pose::from_xyz_rpy`]); at pitch = ±90° roll is taken as 0.
pub fn xyz_rpy(p: &Pose) -> [f64; 6] {
    let r: &Mat3 = &p.rot;
    let pitch = (-r[(2, 0)]).atan2(r[(2, 1)].hypot(r[(2, 2)]));
    let (roll, yaw) = if r[(2, 1)].hypot(r[(2, 2)]) < 1e-12 {
        (0.0, (-r[(0, 1)]).atan2(r[(1, 1)]))
    } else {
        (r[(2, 1)].atan2(r[(2, 2)]), r[(1, 0)].atan2(r[(0, 0)]))
    };
    [p.trans.x, p.trans.y, p.trans.z, roll, pitch, yaw]
}

/// A variable table: the PUMA's ([`Table::puma`]) or a cell's ([`Table::for_cell`]), with its
/// scalar variables, GUID and the indices the FMU resolves value references and roles through
/// (built once, so no access searches).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    model_name: String,
    description: String,
    cell: bool,
    signals: Vec<Signal>,
    variables: Vec<Variable>,
    signal_of_vr: Vec<u16>,
    roles: [Option<(u32, u32)>; ROLE_COUNT],
    dof: [usize; 2],
    pairs: Option<PairLayout>,
    guid: String,
    /// The variables as both FMI layers see them (FMI 3.0 arrays, FMI 2.0 scalars).
    fmi: Variables,
    /// The FMI 3.0 instantiation token: a hash of [`Table::fmi`] and the model's name and
    /// description (it differs from the GUID, so neither version accepts the other's XML or
    /// serialized states).
    token: String,
}

impl Table {
    /// The built-in PUMA 560 cell's table as `cargo fmu` builds it: [`SIGNALS`] and
    /// [`DEFAULT_FMU_PAIRS`] pair slots, built once per process.
    pub fn puma() -> Arc<Table> {
        puma_table(DEFAULT_FMU_PAIRS).clone()
    }

    /// The PUMA table with `k` pair slots (`cargo fmu --pairs k`; 0 is [`SIGNALS`] alone),
    /// built once per process; `Err` beyond [`MAX_FMU_PAIRS`].
    pub fn puma_with_pairs(k: usize) -> Result<Arc<Table>, String> {
        check_pairs(k)?;
        Ok(puma_table(k).clone())
    }

    /// The table of the cell `spec` as `cargo fmu --cell` builds it, with
    /// [`DEFAULT_FMU_PAIRS`] pair slots: see [`CellTables::table`].
    pub fn for_cell(spec: &CellSpec) -> Result<Table, String> {
        CellTables::new(spec)?.table(DEFAULT_FMU_PAIRS)
    }

    /// The table of the cell `spec` with `k` pair slots (`cargo fmu --cell --pairs k`).
    pub fn for_cell_with_pairs(spec: &CellSpec, k: usize) -> Result<Table, String> {
        CellTables::new(spec)?.table(k)
    }
}

/// What a cell's tables share whatever their number of pair slots (building the cell's
/// model, the costly part, once).
#[derive(Debug, Clone)]
pub struct CellTables {
    model_name: String,
    description: String,
    signals: Vec<Signal>,
    joints: [Vec<JointInfo>; 2],
    links: [Vec<String>; 2],
    width: u32,
}

impl CellTables {
    /// The cell `spec`'s table parts: [`SIGNALS`] with the joint signals sized to its arms,
    /// both arms' full base poses as parameters instead of the PUMA's arm-2 yaw base, and
    /// start values from the cell (its `[guard]` settings and base poses). Fails when the
    /// guard refuses the cell.
    pub fn new(spec: &CellSpec) -> Result<CellTables, String> {
        let model = Model::from_cell(spec).map_err(|e| format!("cell '{}': {e}", spec.name))?;
        let config = Model::cell_config(spec);
        let dof = [model.dof(0), model.dof(1)];
        let mut starts = [[0.0; 6]; 2];
        for (a, s) in starts.iter_mut().enumerate() {
            *s = xyz_rpy(&spec.arms[a].base);
        }
        let mut signals = Vec::with_capacity(SIGNALS.len() + CELL_BASES.len());
        let mut vr = 0u32;
        let mut push = |s: Signal, signals: &mut Vec<Signal>| {
            signals.push(Signal { vr, ..s });
            vr += s.len;
        };
        for s in SIGNALS {
            let mut s = s;
            // The PUMA's base parameters place its arm 2; a cell's bases replace them, at the
            // place of the first.
            if let Some(p) = s.param.filter(|p| matches!(p.scope, Scope::Base(_))) {
                if *p == params::BASE2_X {
                    for (b, &start) in CELL_BASES.iter().zip(starts.iter().flatten()) {
                        push(
                            Signal {
                                start: Some(start),
                                ..*b
                            },
                            &mut signals,
                        );
                    }
                }
                continue;
            }
            match s.role {
                Role::Link1 | Role::Link2 => {
                    s.description = CELL_LINK_DESCRIPTIONS[(s.role == Role::Link2) as usize];
                }
                _ => {}
            }
            if s.index == Index::Joint {
                s.len = u32::try_from(dof[s.role.arm()]).map_err(|_| "too many joints")?;
            }
            if let Some(p) = s.param {
                s.start = Some((p.get)(&config));
            }
            push(s, &mut signals);
        }
        let joints: [Vec<JointInfo>; 2] = std::array::from_fn(|a| {
            model
                .arm(a)
                .chain()
                .map_or_else(Vec::new, |c| joint_infos(c, &model.arm(a).joint_names))
        });
        // Reported link numbers and the names of the links they stand for, from the model
        // (which numbers them).
        let links: [Vec<String>; 2] = std::array::from_fn(|a| {
            let arm = model.arm(a);
            let mut named: Vec<(u8, &str)> = arm
                .bodies
                .iter()
                .zip(&arm.body_names)
                .map(|(b, n)| (b.link, n.as_str()))
                .collect();
            named.sort_unstable();
            named.dedup_by_key(|x| x.0);
            named.into_iter().map(|(_, n)| n.to_string()).collect()
        });
        let description = format!(
            "Mutual collision guard for the robot cell '{}' (arm 1: {} joints, arm 2: {} \
             joints{}): joint torque corrections from a virtual impedance on the minimum distance",
            spec.name,
            dof[0],
            dof[1],
            match spec.obstacles.len() {
                0 => String::new(),
                1 => ", 1 fixed obstacle".to_string(),
                n => format!(", {n} fixed obstacles"),
            }
        );
        Ok(CellTables {
            model_name: spec.name.clone(),
            description,
            signals,
            joints,
            links,
            width: (dof[0] + dof[1]) as u32,
        })
    }

    /// The cell's table with `k` pair slots appended ([`pair_signals`]); `Err` beyond
    /// [`MAX_FMU_PAIRS`].
    pub fn table(&self, k: usize) -> Result<Table, String> {
        check_pairs(k)?;
        let mut signals = self.signals.clone();
        let end = signals.last().map_or(0, |s| s.vr + s.len);
        signals.extend(pair_signals(k, self.width, end));
        let mut t = Table::new(
            self.model_name.clone(),
            self.description.clone(),
            true,
            signals,
            &self.joints,
            &self.links,
            String::new(),
        )?;
        let mut canon = format!("{};fmi2;cell;{};", t.model_name, t.description);
        canon_signals(&mut canon, &t.signals);
        for v in &t.variables {
            canon += &format!("{}|{}|{};", v.name, v.description, v.unit.unwrap_or("-"));
        }
        t.guid = guid_of_text(&canon);
        Ok(t)
    }
}

/// `Err` unless `0 ≤ k ≤` [`MAX_FMU_PAIRS`].
fn check_pairs(k: usize) -> Result<(), String> {
    if k > MAX_FMU_PAIRS {
        return Err(format!(
            "{k} pair slots asked for; an FMU has at most {MAX_FMU_PAIRS}"
        ));
    }
    Ok(())
}

/// The PUMA table with `k ≤ MAX_FMU_PAIRS` pair slots, built once per process.
fn puma_table(k: usize) -> &'static Arc<Table> {
    static PUMA: [OnceLock<Arc<Table>>; MAX_FMU_PAIRS + 1] =
        [const { OnceLock::new() }; MAX_FMU_PAIRS + 1];
    PUMA[k.min(MAX_FMU_PAIRS)].get_or_init(|| {
        let mut signals = SIGNALS.to_vec();
        signals.extend(pair_signals(
            k,
            2 * crate::robot::puma560::DOF as u32,
            VARIABLE_COUNT as u32,
        ));
        let guid = guid_of(&signals);
        let t = Table::new(
            MODEL_IDENTIFIER.to_string(),
            "Mutual collision guard for two PUMA 560 arms: joint torque corrections from a \
             virtual impedance on the arms' minimum distance"
                .to_string(),
            false,
            signals,
            &[Vec::new(), Vec::new()],
            &[Vec::new(), Vec::new()],
            guid,
        )
        .unwrap_or_else(|e| panic!("the PUMA table: {e}"));
        Arc::new(t)
    })
}

impl Table {
    #[allow(clippy::too_many_arguments)]
    fn new(
        model_name: String,
        description: String,
        cell: bool,
        signals: Vec<Signal>,
        joints: &[Vec<JointInfo>; 2],
        links: &[Vec<String>; 2],
        guid: String,
    ) -> Result<Table, String> {
        let mut variables = Vec::new();
        let mut signal_of_vr = Vec::new();
        let mut roles = [None; ROLE_COUNT];
        let mut dof = [0; 2];
        let pairs = PairLayout::of(&signals)?;
        for (i, s) in signals.iter().enumerate() {
            // Parameters are found through their `param`, pair slots through the layout.
            if s.role != Role::Parameter && !s.role.per_pair() {
                roles[s.role as usize] = Some((s.vr, s.len));
            }
            if s.role == Role::Q1 || s.role == Role::Q2 {
                dof[s.role.arm()] = s.len as usize;
            }
            for e in 0..s.len as usize {
                // A Jacobian row's columns are arm 1's joints, then arm 2's.
                let (arm, j) = match s.index {
                    Index::Columns if e >= dof[0] => (1, e - dof[0]),
                    Index::Columns => (0, e),
                    _ => (s.role.arm(), e),
                };
                let joint = joints[arm].get(j);
                let (name, description) = match s.index {
                    Index::None => (s.name.to_string(), s.description.to_string()),
                    Index::Joint => (
                        format!("{}[{}]", s.name, e + 1),
                        match joint {
                            Some(j) => format!("{}, joint {} ({})", s.description, e + 1, j.name),
                            None => format!("{}, joint {}", s.description, e + 1),
                        },
                    ),
                    Index::Axis => (
                        format!("{}[{}]", s.name, e + 1),
                        format!("{}, {}", s.description, ["x", "y", "z"][e.min(2)]),
                    ),
                    Index::Columns => (
                        format!("{}[{}]", s.name, e + 1),
                        match joint {
                            Some(jt) => format!(
                                "{}, column of arm {} joint {} ({})",
                                s.description,
                                arm + 1,
                                j + 1,
                                jt.name
                            ),
                            None => {
                                format!(
                                    "{}, column of arm {} joint {}",
                                    s.description,
                                    arm + 1,
                                    j + 1
                                )
                            }
                        },
                    ),
                };
                let description = match s.role {
                    Role::Link1 | Role::Link2 | Role::PairLink1 | Role::PairLink2 if cell => {
                        let side2 = matches!(s.role, Role::Link2 | Role::PairLink2);
                        let names = &links[side2 as usize];
                        let list: Vec<String> = names
                            .iter()
                            .enumerate()
                            .map(|(k, n)| format!("{} = {n}", k + 1))
                            .collect();
                        format!("{description}: {}", list.join(", "))
                    }
                    _ => description,
                };
                let unit = match (joint, s.role) {
                    (Some(j), Role::Q1 | Role::Q2) if j.prismatic => Some("m"),
                    (Some(j), Role::Dq1 | Role::Dq2) if j.prismatic => Some("m/s"),
                    (Some(j), Role::Dtau1 | Role::Dtau2) if j.prismatic => Some("N"),
                    // Metres of distance per metre of a prismatic joint.
                    (Some(j), Role::PairJd) if j.prismatic => Some("1"),
                    _ => s.unit,
                };
                variables.push(Variable {
                    signal: *s,
                    element: e,
                    vr: s.vr + e as u32,
                    name,
                    description,
                    unit,
                    signal_index: i,
                });
                signal_of_vr.push(i as u16);
            }
        }
        let fmi = fmi_variables(&signals, &variables, joints, dof);
        let token = description::token_of(&format!(
            "{model_name};fmi3;{}{description};{}",
            if cell { "cell;" } else { "" },
            description::canon(&fmi)
        ));
        Ok(Table {
            model_name,
            description,
            cell,
            signals,
            variables,
            signal_of_vr,
            roles,
            dof,
            pairs,
            guid,
            fmi,
            token,
        })
    }

    /// Where the `pair[k]` slots are, if the table has any.
    pub fn pairs(&self) -> Option<&PairLayout> {
        self.pairs.as_ref()
    }

    /// The number of `pair[k]` slots, `K` (0 without).
    pub fn pair_slots(&self) -> usize {
        self.pairs.map_or(0, |p| p.k)
    }

    /// The variables as the FMI layers see them.
    pub fn fmi(&self) -> &Variables {
        &self.fmi
    }

    /// The FMI 3.0 instantiation token (the FMI 2.0 GUID is [`Table::guid`]).
    pub fn token(&self) -> &str {
        &self.token
    }

    /// The model name (the PUMA's `DualArmGuard`, or the cell's name).
    pub fn model_name(&self) -> &str {
        &self.model_name
    }

    /// The model's one-line description (the XML's `description`).
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Whether this is a cell's table (else the PUMA's).
    pub fn is_cell(&self) -> bool {
        self.cell
    }

    /// The GUID: a hash of the whole table.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The signals, in VR order.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// The scalar variables, in VR order (variable `i` has VR `i`).
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Number of scalar variables (and one past the largest VR).
    pub fn variable_count(&self) -> usize {
        self.variables.len()
    }

    /// Joints of arm `arm` (0 or 1).
    pub fn dof(&self, arm: usize) -> usize {
        self.dof[arm.min(1)]
    }

    /// The signal and element a VR belongs to, or `None` for an unknown VR.
    pub fn lookup(&self, vr: u32) -> Option<(&Signal, usize)> {
        let s = self
            .signals
            .get(*self.signal_of_vr.get(vr as usize)? as usize)?;
        Some((s, (vr - s.vr) as usize))
    }

    /// The value reference of the scalar variable `name` (`arm1.q[3]`, `k1`, …), if any. A
    /// search: for setting up, not for every sample.
    pub fn vr(&self, name: &str) -> Option<u32> {
        self.variables.iter().find(|v| v.name == name).map(|v| v.vr)
    }

    /// The FMI name of the variable with VR `vr` (for log messages).
    pub fn name_of(&self, vr: u32) -> String {
        match self.variables.get(vr as usize) {
            Some(v) => v.name.clone(),
            None => format!("<unknown vr {vr}>"),
        }
    }

    /// The VR range of the signal with `role`, if the table has one.
    pub fn range(&self, role: Role) -> Option<std::ops::Range<usize>> {
        self.roles[role as usize].map(|(vr, len)| vr as usize..(vr + len) as usize)
    }
}

/// The guard parameters a master may retune between steps: the impedance law's (read by each
/// step, nothing derived from them). The others shape the model (base poses, distance mode) or
/// the filter (`ddf_time_constant`, `mass_ratio_limit`) and stay fixed.
pub const TUNABLE: [&Param; 5] = [
    &params::K1,
    &params::K2,
    &params::K3,
    &params::D0,
    &params::FORCE_CAP,
];

/// Whether `p` is one of [`TUNABLE`].
pub fn is_tunable(p: &Param) -> bool {
    TUNABLE.iter().any(|t| **t == *p)
}

/// The variability of `s`'s variables.
pub fn variability(s: &Signal) -> Variability {
    match (s.causality, s.kind) {
        (Causality::Parameter, _) if s.param.is_some_and(is_tunable) => Variability::Tunable,
        (Causality::Parameter, _) => Variability::Fixed,
        (_, Kind::Real) => Variability::Continuous,
        _ => Variability::Discrete,
    }
}

/// The FMI layers' view of a table: one array per signal (a scalar for a scalar signal), its
/// elements the table's scalar variables.
fn fmi_variables(
    signals: &[Signal],
    variables: &[Variable],
    joints: &[Vec<JointInfo>; 2],
    dof: [usize; 2],
) -> Variables {
    let arrays = signals
        .iter()
        .map(|s| {
            let elements = variables
                .get(s.vr as usize..(s.vr + s.len) as usize)
                .unwrap_or(&[]);
            let unit = match elements.first() {
                Some(first) if elements.iter().all(|v| v.unit == first.unit) => first.unit,
                Some(_) => None,
                None => s.unit,
            };
            let description = match s.index {
                // A scalar's description is its variable's (a cell's link outputs list the links).
                Index::None => elements
                    .first()
                    .map_or_else(|| s.description.to_string(), |v| v.description.clone()),
                Index::Joint => {
                    let names = &joints[s.role.arm()];
                    if names.is_empty() {
                        format!("{}, joints 1 to {}", s.description, s.len)
                    } else {
                        let list: Vec<String> = names
                            .iter()
                            .enumerate()
                            .map(|(k, j)| {
                                let kind = if j.prismatic { ", prismatic" } else { "" };
                                format!("{} = {}{kind}", k + 1, j.name)
                            })
                            .collect();
                        format!("{}, joints {}", s.description, list.join(", "))
                    }
                }
                Index::Axis => format!("{} (x, y, z)", s.description),
                Index::Columns => format!(
                    "{}; columns 1 to {}: arm 1's joints, {} to {}: arm 2's",
                    s.description,
                    dof[0],
                    dof[0] + 1,
                    s.len
                ),
            };
            Array {
                name: s.name.to_string(),
                vr: s.vr,
                len: s.len,
                dimensioned: s.index != Index::None,
                kind: s.kind,
                causality: s.causality,
                variability: variability(s),
                description,
                unit,
                display_unit: description::display_unit(unit),
                start: s.start,
                min: s.min,
                max: s.max,
            }
        })
        .collect();
    let scalars = variables
        .iter()
        .map(|v| Scalar {
            name: v.name.clone(),
            vr: v.vr,
            array: v.signal_index,
            description: v.description.clone(),
            unit: v.unit,
            display_unit: description::display_unit(v.unit),
        })
        .collect();
    // The table's value references are consecutive by construction (a test checks).
    Variables::new(arrays, scalars).unwrap_or_else(|e| panic!("the variable table: {e}"))
}

/// Name and kind of each input joint of `chain`.
fn joint_infos(chain: &Chain, names: &[String]) -> Vec<JointInfo> {
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            // The input's own joint (not a mimic following it) decides its kind.
            let motion = chain
                .links
                .iter()
                .filter_map(|l| l.motion)
                .filter(|m| m.input == i)
                .min_by_key(|m| (m.multiplier != 1.0 || m.offset != 0.0) as u8);
            JointInfo {
                name: name.clone(),
                prismatic: motion.is_some_and(|m| m.kind == JointKind::Prismatic),
            }
        })
        .collect()
}
