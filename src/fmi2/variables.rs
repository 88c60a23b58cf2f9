//! The FMU's variable table: the single source of the value references, of
//! `modelDescription.xml` and of the documentation page.
//!
//! The table lists *signals*; a signal of length 6 (joints) or 3 (points) stands for that many
//! scalar FMI variables named `signal[1]`, `signal[2]`, … (structured naming), with consecutive
//! value references starting at the signal's `vr`. Value references are unique across types
//! (a Real and an Integer never share one), so a VR alone names a variable.

use crate::guard::GuardConfig;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
}

impl Kind {
    /// The element name in the XML and the name used in log messages.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
        }
    }
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the master before each step.
    Input,
    /// Computed by the FMU.
    Output,
    /// Set before initialization ends, fixed afterwards.
    Parameter,
}

impl Causality {
    /// The attribute value in the XML.
    pub const fn name(self) -> &'static str {
        match self {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        }
    }
}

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
    /// Spring gain.
    K1,
    /// Damper gain.
    K2,
    /// Inertia gain.
    K3,
    /// Influence distance.
    D0,
    /// Force cap.
    ForceCap,
    /// Arm 2 base x.
    Base2X,
    /// Arm 2 base y.
    Base2Y,
    /// Arm 2 base z.
    Base2Z,
    /// Arm 2 base yaw.
    Base2Yaw,
    /// Distance mode (0 hierarchical, 1 all-pairs).
    DistanceMode,
    /// Time constant of the f'' low-pass.
    DdfTimeConstant,
    /// Bound on the damper and inertia terms relative to the effective mass.
    MassRatioLimit,
    /// Factor the damper and inertia terms were scaled by.
    DampingScale,
    /// Further factor on the inertia term.
    InertiaScale,
    /// Link pairs sharing the force.
    BlendedPairs,
}

/// How the elements of a vector signal are labelled in descriptions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Index {
    /// A scalar.
    None,
    /// Joints 1..6.
    Joint,
    /// World x, y, z.
    Axis,
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    /// Name (scalar) or array name (vector).
    pub name: &'static str,
    /// Value reference of the first element.
    pub vr: u32,
    /// Number of scalar variables (1, 3 or 6).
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

// Start values of the parameters are the library's defaults: one constant for both.
const D: GuardConfig = GuardConfig::DEFAULT;

/// The defaults the parameters start from.
pub const DEFAULT_CONFIG: GuardConfig = D;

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
    Signal {
        name: "k1",
        vr: 49,
        role: Role::K1,
        unit: Some("N.m"),
        start: Some(D.gains.k1),
        description: "Spring gain of the impedance law",
        ..PARAMETER
    },
    Signal {
        name: "k2",
        vr: 50,
        role: Role::K2,
        unit: Some("N.m.s"),
        start: Some(D.gains.k2),
        description: "Damper gain of the impedance law",
        ..PARAMETER
    },
    Signal {
        name: "k3",
        vr: 51,
        role: Role::K3,
        unit: Some("N.m.s2"),
        start: Some(D.gains.k3),
        description: "Inertia gain of the impedance law",
        ..PARAMETER
    },
    Signal {
        name: "d0",
        vr: 52,
        role: Role::D0,
        unit: Some("m"),
        start: Some(D.d0),
        min: Some(0.0),
        description: "Distance beyond which the guard does not act (> 0)",
        ..PARAMETER
    },
    Signal {
        name: "force_cap",
        vr: 53,
        role: Role::ForceCap,
        unit: Some("N"),
        start: Some(D.force_cap),
        min: Some(0.0),
        description: "Largest repulsion magnitude, applied in contact (> 0)",
        ..PARAMETER
    },
    Signal {
        name: "arm2.base.x",
        vr: 54,
        role: Role::Base2X,
        unit: Some("m"),
        start: Some(D.base2.position[0]),
        description: "Arm 2 base position x, world frame (arm 1 stands at the origin)",
        ..PARAMETER
    },
    Signal {
        name: "arm2.base.y",
        vr: 55,
        role: Role::Base2Y,
        unit: Some("m"),
        start: Some(D.base2.position[1]),
        description: "Arm 2 base position y, world frame",
        ..PARAMETER
    },
    Signal {
        name: "arm2.base.z",
        vr: 56,
        role: Role::Base2Z,
        unit: Some("m"),
        start: Some(D.base2.position[2]),
        description: "Arm 2 base position z, world frame",
        ..PARAMETER
    },
    Signal {
        name: "arm2.base.yaw",
        vr: 57,
        role: Role::Base2Yaw,
        unit: Some("rad"),
        start: Some(D.base2.yaw),
        description: "Arm 2 base rotation about world z",
        ..PARAMETER
    },
    Signal {
        name: "distance_mode",
        vr: 58,
        kind: Kind::Integer,
        role: Role::DistanceMode,
        start: Some(0.0),
        min: Some(0.0),
        max: Some(1.0),
        description: "How the minimum distance is found: 0 = hierarchical (coarse bounds, then GJK only where needed), 1 = all-pairs (GJK on every link pair)",
        ..PARAMETER
    },
    Signal {
        name: "ddf_time_constant",
        vr: 59,
        role: Role::DdfTimeConstant,
        unit: Some("s"),
        start: Some(D.ddf_time_constant),
        min: Some(0.0),
        description: "Time constant of the first-order low-pass on the differenced f'' (>= 0; 0 = no smoothing)",
        ..PARAMETER
    },
    Signal {
        name: "mass_ratio_limit",
        unit: Some("1"),
        vr: 60,
        role: Role::MassRatioLimit,
        start: Some(D.mass_ratio_limit),
        min: Some(0.0),
        description: "Largest ratio of the damper's per-step gain and the inertia term's added mass to the arms' effective mass along the normal (>= 0; 0 = no bound)",
        ..PARAMETER
    },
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

/// Every signal, in VR order.
pub fn signals() -> impl Iterator<Item = &'static Signal> {
    SIGNALS.iter()
}

/// Number of scalar variables (and one past the largest VR).
pub const VARIABLE_COUNT: usize = {
    let last = &SIGNALS[SIGNALS.len() - 1];
    (last.vr + last.len) as usize
};

/// Units used by the table, with their exponents of the SI base units kg, m, s and of rad,
/// for `UnitDefinitions`.
pub const UNITS: [(&str, [i32; 4]); 9] = [
    ("rad", [0, 0, 0, 1]),
    ("s", [0, 0, 1, 0]),
    ("rad/s", [0, 0, -1, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m.s", [1, 2, -1, 0]),
    ("N.m.s2", [1, 2, 0, 0]),
    ("m", [0, 1, 0, 0]),
    ("N", [1, 1, -2, 0]),
    ("1", [0, 0, 0, 0]),
];

/// One scalar FMI variable, expanded from its signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its signal.
    pub signal: &'static Signal,
    /// Element index (0-based) within the signal.
    pub element: usize,
    /// Value reference.
    pub vr: u32,
    /// Full name, e.g. `arm1.q[3]`.
    pub name: String,
    /// Full description.
    pub description: String,
}

/// All scalar variables in VR order.
pub fn variables() -> Vec<Variable> {
    let mut out = Vec::with_capacity(VARIABLE_COUNT);
    for s in signals() {
        for e in 0..s.len as usize {
            let (name, description) = match s.index {
                Index::None => (s.name.to_string(), s.description.to_string()),
                Index::Joint => (
                    format!("{}[{}]", s.name, e + 1),
                    format!("{}, joint {}", s.description, e + 1),
                ),
                Index::Axis => (
                    format!("{}[{}]", s.name, e + 1),
                    format!("{}, {}", s.description, ["x", "y", "z"][e]),
                ),
            };
            out.push(Variable {
                signal: s,
                element: e,
                vr: s.vr + e as u32,
                name,
                description,
            });
        }
    }
    out
}

/// The signal and element a VR belongs to, or `None` for an unknown VR.
pub fn lookup(vr: u32) -> Option<(&'static Signal, usize)> {
    let s = &SIGNALS[*SIGNAL_OF_VR.get(vr as usize)? as usize];
    Some((s, (vr - s.vr) as usize))
}

/// Index into [`SIGNALS`] of the signal holding each VR: `fmi2SetReal` and `fmi2GetReal`
/// resolve every VR of every sample, so the lookup is one load instead of a scan.
const _: () = assert!(
    SIGNALS.len() <= u8::MAX as usize,
    "SIGNAL_OF_VR stores indices as u8"
);
const SIGNAL_OF_VR: [u8; VARIABLE_COUNT] = {
    let mut table = [0u8; VARIABLE_COUNT];
    let mut i = 0;
    while i < SIGNALS.len() {
        let mut vr = SIGNALS[i].vr;
        while vr < SIGNALS[i].vr + SIGNALS[i].len {
            table[vr as usize] = i as u8;
            vr += 1;
        }
        i += 1;
    }
    table
};

/// The FMI name of the variable with VR `vr` (for log messages).
pub fn name_of(vr: u32) -> String {
    match lookup(vr) {
        Some((s, _)) if s.len == 1 => s.name.to_string(),
        Some((s, e)) => format!("{}[{}]", s.name, e + 1),
        None => format!("<unknown vr {vr}>"),
    }
}

/// The GUID: a hash of everything in the table (names, descriptions, VRs, types,
/// causalities, units, starts, bounds), so it changes whenever the table does and an FMU
/// binary refuses a `modelDescription.xml` from another table.
pub fn guid() -> &'static str {
    static GUID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    GUID.get_or_init(|| guid_of(&SIGNALS))
}

/// The GUID of any table (so a test can show that changing a row changes it).
pub fn guid_of(table: &[Signal]) -> String {
    let mut canon = String::from("DualArmGuard;fmi2;");
    for s in table {
        let num = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:016x}", x.to_bits()));
        canon += &format!(
            "{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{};",
            s.name,
            s.description,
            s.vr,
            s.len,
            match s.index {
                Index::None => "scalar",
                Index::Joint => "joint",
                Index::Axis => "axis",
            },
            s.kind.name(),
            s.causality.name(),
            s.unit.unwrap_or("-"),
            num(s.start),
            num(s.min),
            num(s.max),
        );
    }
    // Two FNV-1a 64-bit hashes with different offsets give the 128 bits of a UUID-shaped GUID.
    let fnv = |offset: u64| {
        canon.bytes().fold(offset, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
