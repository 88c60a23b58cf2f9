//! A model's variables as the FMI layers see them, whatever table the model keeps itself: one
//! [`Array`] per FMI 3.0 variable (an array of `len` elements, or a scalar with `len` 1), each
//! element also a scalar FMI 2.0 variable ([`Scalar`]) with value reference `vr + element`.
//!
//! The XML writers of both versions and the FMI 3.0 array layer (which turns an array's value
//! reference and `nValues` into scalar value references) read this, so a model's two model
//! descriptions and its binary cannot disagree.

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real` / `fmi3Float64`.
    Real,
    /// `fmi2Integer` / `fmi3Int32`.
    Integer,
    /// `fmi2Boolean` / `fmi3Boolean`.
    Boolean,
}

impl Kind {
    /// The FMI 2.0 element name in the XML and the name used in FMI 2.0 log messages.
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
    /// Set before initialization ends (and between steps when tunable).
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

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// A parameter fixed after initialization.
    Fixed,
    /// A parameter the master may change between steps (it takes effect at the next step).
    Tunable,
    /// Changes only at steps (integers, flags).
    Discrete,
    /// A real signal.
    Continuous,
}

impl Variability {
    /// The attribute value in the XML.
    pub const fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// One FMI 3.0 variable: an array of `len` scalars with consecutive value references from `vr`
/// (a scalar when `len` is 1 and `dimensioned` is false).
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Name (`arm1.q`).
    pub name: String,
    /// Value reference of the first element (the FMI 3.0 variable's value reference).
    pub vr: u32,
    /// Number of elements.
    pub len: u32,
    /// Whether FMI 3.0 declares it with a `<Dimension>` (joint vectors and points are arrays
    /// even when a cell's arm has one joint).
    pub dimensioned: bool,
    /// Type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// The FMI 3.0 variable's description.
    pub description: String,
    /// Unit of every element, if they share one (`None` also when they differ: see
    /// [`Scalar::unit`]).
    pub unit: Option<&'static str>,
    /// Display unit of every element (`deg` for angles), if any.
    pub display_unit: Option<&'static str>,
    /// Start value of inputs and parameters (one for every element).
    pub start: Option<f64>,
    /// Smallest allowed value.
    pub min: Option<f64>,
    /// Largest allowed value.
    pub max: Option<f64>,
}

/// One FMI 2.0 scalar variable: an element of an [`Array`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scalar {
    /// Name (`arm1.q[3]`, or the array's name for a scalar).
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Index of its array in [`Variables::arrays`].
    pub array: usize,
    /// Description.
    pub description: String,
    /// Unit (elements of one array may differ: a cell's prismatic joint is in m).
    pub unit: Option<&'static str>,
    /// Display unit.
    pub display_unit: Option<&'static str>,
}

/// A model's variables: the arrays in value-reference order and their scalars, with the index
/// from value reference to variable built once (no access searches).
#[derive(Debug, Clone, PartialEq)]
pub struct Variables {
    arrays: Vec<Array>,
    scalars: Vec<Scalar>,
    /// `array_at[vr]`: the array whose first element is `vr`, or `NONE`.
    array_at: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Variables {
    /// The variables of `arrays` and their elements `scalars` (both in value-reference order,
    /// consecutive from 0: checked, `Err` naming the first that is not).
    pub fn new(arrays: Vec<Array>, scalars: Vec<Scalar>) -> Result<Self, String> {
        let mut array_at = vec![NONE; scalars.len()];
        let mut next = 0u32;
        for (i, a) in arrays.iter().enumerate() {
            if a.vr != next {
                return Err(format!(
                    "{}: value reference {} but {next} expected",
                    a.name, a.vr
                ));
            }
            for e in 0..a.len {
                let s = scalars
                    .get((a.vr + e) as usize)
                    .ok_or_else(|| format!("{}: element {} missing", a.name, e + 1))?;
                if s.vr != a.vr + e || s.array != i {
                    return Err(format!("{}: element {} is not {}", s.name, e + 1, a.name));
                }
            }
            if let Some(slot) = array_at.get_mut(a.vr as usize) {
                *slot = i as u32;
            }
            next = a.vr + a.len;
        }
        if next as usize != scalars.len() {
            return Err(format!(
                "{} scalars but the arrays cover {next}",
                scalars.len()
            ));
        }
        Ok(Self {
            arrays,
            scalars,
            array_at,
        })
    }

    /// The FMI 3.0 variables, in value-reference order.
    pub fn arrays(&self) -> &[Array] {
        &self.arrays
    }

    /// The FMI 2.0 scalar variables, in value-reference order (scalar `i` has VR `i`).
    pub fn scalars(&self) -> &[Scalar] {
        &self.scalars
    }

    /// The FMI 3.0 variable with value reference `vr` (only an array's first element's VR
    /// names one).
    pub fn array(&self, vr: u32) -> Option<&Array> {
        let i = *self.array_at.get(vr as usize)?;
        self.arrays.get(i as usize)
    }

    /// The array of the scalar `vr` and the element's index in it.
    pub fn scalar(&self, vr: u32) -> Option<(&Scalar, &Array)> {
        let s = self.scalars.get(vr as usize)?;
        Some((s, self.arrays.get(s.array)?))
    }
}

/// Units a model may use, with their exponents of the SI base units kg, m, s and of rad, for
/// `UnitDefinitions` (which lists those the model uses, in this order). `m/s` is only used by
/// cells with prismatic joints (whose angles, rates and torques are m, m/s and N), `m/rad` by
/// the closest-pair slots' Jacobian rows, `N.m/rad` and `N.m.s/rad` by the plant's gains.
pub const UNITS: [(&str, [i32; 4]); 13] = [
    ("rad", [0, 0, 0, 1]),
    ("s", [0, 0, 1, 0]),
    ("rad/s", [0, 0, -1, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m.s", [1, 2, -1, 0]),
    ("N.m.s2", [1, 2, 0, 0]),
    ("m", [0, 1, 0, 0]),
    ("N", [1, 1, -2, 0]),
    ("1", [0, 0, 0, 0]),
    ("m/rad", [0, 1, 0, -1]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("m/s", [0, 1, -1, 0]),
];

/// Display units (unit, display unit, factor from the unit to the display unit): angles and
/// angular rates in degrees.
pub const DISPLAY_UNITS: [(&str, &str, f64); 2] = [
    ("rad", "deg", 180.0 / std::f64::consts::PI),
    ("rad/s", "deg/s", 180.0 / std::f64::consts::PI),
];

/// The display unit of `unit`, if it has one.
pub fn display_unit(unit: Option<&str>) -> Option<&'static str> {
    let unit = unit?;
    DISPLAY_UNITS
        .iter()
        .find(|(u, _, _)| *u == unit)
        .map(|(_, d, _)| *d)
}

/// What a model description says besides its variables, for the XML writers of both versions.
#[derive(Debug, Clone)]
pub struct ModelInfo<'a> {
    /// `modelName`.
    pub model_name: &'a str,
    /// `modelIdentifier` (a C identifier: the binary's name).
    pub model_identifier: String,
    /// `description`.
    pub description: &'a str,
    /// The FMI 2.0 GUID or the FMI 3.0 instantiation token (the writer of that version's).
    pub token: &'a str,
    /// What the XML's comment says it was generated from.
    pub generated_from: String,
    /// The variables.
    pub variables: &'a Variables,
    /// `DefaultExperiment`: start, stop, step.
    pub default_experiment: (f64, f64, f64),
    /// `generationDateAndTime`, if any (ISO 8601, UTC).
    pub generation_date: Option<&'a str>,
}

/// `s` with XML's special characters escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A UUID-shaped GUID / instantiation token hashing `canon` (two FNV-1a 64-bit hashes with
/// different offsets give its 128 bits).
pub fn token_of(canon: &str) -> String {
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

/// The canonical text of `vars` for a GUID: every array's and scalar's every attribute, so any
/// change of the table changes it.
pub fn canon(vars: &Variables) -> String {
    let num = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:016x}", x.to_bits()));
    let mut c = String::new();
    for a in vars.arrays() {
        c += &format!(
            "{}|{}|{}|{}|{:?}|{}|{}|{}|{}|{}|{}|{}|{};",
            a.name,
            a.vr,
            a.len,
            a.dimensioned,
            a.kind,
            a.causality.name(),
            a.variability.name(),
            a.description,
            a.unit.unwrap_or("-"),
            a.display_unit.unwrap_or("-"),
            num(a.start),
            num(a.min),
            num(a.max),
        );
    }
    for s in vars.scalars() {
        c += &format!(
            "{}|{}|{}|{};",
            s.name,
            s.description,
            s.unit.unwrap_or("-"),
            s.display_unit.unwrap_or("-")
        );
    }
    c
}
