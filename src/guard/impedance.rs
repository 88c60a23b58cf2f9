//! The virtual impedance law (eq. 22-24): `z = 1/d − 1/d0`, `f = max(z, 0)`,
//! `F = k1 f + k2 ḟ + k3 f̈`.
//!
//! * `ḟ` is exact, not differenced: with the closest points' velocities from the Jacobians,
//!   `ḋ = n12 · (v2 − v1)` (the envelope theorem: the witness points' sliding does not change the
//!   distance to first order), so `ż = −ḋ / d²` and `ḟ = ż` while `z > 0`, else 0.
//! * `f̈` needs the distance's acceleration `d̈`, which the guard does not see (no joint
//!   accelerations come in). `d̈` is the backward difference of `ḋ` across samples, the chain
//!   rule gives the raw `f̈ = (2ḋ²/d − d̈) / d²` while `z > 0` (else 0), and a first-order
//!   low-pass with time constant `τ` smooths it:
//!   `f̈_k = f̈_{k−1} + α (raw_k − f̈_{k−1})`, `α = dt / (τ + dt)`. Differencing `ḋ` rather
//!   than `ḟ` matters: `ḟ` jumps from 0 to `−ḋ/d0²` where `f = max(z, 0)` has its kink at
//!   `d = d0`, and its difference would be an impulse of `k3`-weighted force exactly when the
//!   arms come into range; `ḋ` is continuous there. The first sample after a reset (or a
//!   contact) has no predecessor and gives `f̈ = 0`. `τ = 0` disables the smoothing.
//! * `F` is clamped to `[0, force_cap]`: the guard only ever pushes the arms apart (a negative
//!   damper or inertia term never pulls them together) and stays finite as `d → 0`. Inside a
//!   collision `F = force_cap`, the largest repulsion the configuration allows, and so it is
//!   wherever the spring term alone reaches it (`k1 f ≥ force_cap`), so F is continuous at
//!   contact onset.

use super::model::GuardConfig;

/// What the law keeps between samples: plain data, so it can be saved and restored.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImpedanceState {
    /// `ḋ` of the previous sample (m/s).
    pub prev_d_rate: f64,
    /// The filtered `f̈` of the previous sample (1/(m·s²)).
    pub ddf: f64,
    /// Whether a previous sample exists (false after a reset).
    pub primed: bool,
}

impl ImpedanceState {
    /// Size of [`ImpedanceState::to_bytes`].
    pub const BYTES: usize = 17;

    /// A portable little-endian encoding (for FMU state serialisation).
    pub fn to_bytes(&self) -> [u8; Self::BYTES] {
        let mut b = [0u8; Self::BYTES];
        b[0..8].copy_from_slice(&self.prev_d_rate.to_le_bytes());
        b[8..16].copy_from_slice(&self.ddf.to_le_bytes());
        b[16] = self.primed as u8;
        b
    }

    /// Decodes [`ImpedanceState::to_bytes`]; `None` for a wrong length or non-finite values.
    pub fn from_bytes(b: &[u8]) -> Option<Self> {
        if b.len() != Self::BYTES || b[16] > 1 {
            return None;
        }
        let prev_d_rate = f64::from_le_bytes(b[0..8].try_into().ok()?);
        let ddf = f64::from_le_bytes(b[8..16].try_into().ok()?);
        if !(prev_d_rate.is_finite() && ddf.is_finite()) {
            return None;
        }
        Some(Self {
            prev_d_rate,
            ddf,
            primed: b[16] == 1,
        })
    }
}

/// The law's terms for one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Repulsion {
    /// `z = 1/d − 1/d0` (1/m), with `d` floored at [`D_FLOOR`].
    pub z: f64,
    /// `f(z) = max(z, 0)`.
    pub f: f64,
    /// `ḟ` (1/(m·s)).
    pub df: f64,
    /// Filtered `f̈` (1/(m·s²)).
    pub ddf: f64,
    /// The distance's acceleration `d̈` as differenced this sample (m/s²).
    pub d_accel: f64,
    /// Repulsion magnitude `F` after clamping to `[0, force_cap]` (N).
    pub force: f64,
}

/// Smallest distance the law divides by (m); below it, and in contact, `z` is evaluated here.
pub const D_FLOOR: f64 = 1e-6;

/// Evaluates the law for distance `d`, its rate `d_rate` and the contact flag, and returns the
/// terms together with the state for the next sample (the caller commits it).
pub fn evaluate(
    cfg: &GuardConfig,
    state: &ImpedanceState,
    d: f64,
    d_rate: f64,
    contact: bool,
    dt: f64,
) -> (Repulsion, ImpedanceState) {
    let de = d.max(D_FLOOR);
    let z = 1.0 / de - 1.0 / cfg.d0;
    let f = z.max(0.0);
    // In contact the distance is pinned at 0, so its rate says nothing; the force saturates.
    let active = z > 0.0 && !contact;
    let df = if active { -d_rate / (de * de) } else { 0.0 };
    // The raw d̈ is a one-sample difference; the low-pass acts on the f̈ it yields, so the
    // noisy difference and the 1/d³ growth near contact are smoothed together.
    let raw_dd = if state.primed && !contact {
        (d_rate - state.prev_d_rate) / dt
    } else {
        0.0
    };
    let raw_ddf = if active {
        (2.0 * d_rate * d_rate / de - raw_dd) / (de * de)
    } else {
        0.0
    };
    let alpha = dt / (cfg.ddf_time_constant + dt);
    let ddf = if state.primed {
        state.ddf + alpha * (raw_ddf - state.ddf)
    } else {
        0.0
    };
    let g = &cfg.gains;
    let raw_force = g.k1 * f + g.k2 * df + g.k3 * ddf;
    // Within the spring's own saturation distance (k1 f ≥ force_cap: about 12 mm with the
    // defaults) the law is pinned at the cap as in contact. Otherwise the negative inertia
    // term, which grows like ḋ²/d³, overwhelms the spring and damper in the last few tenths
    // of a millimetre and the clamp drops F to 0 just before contact (500 → 0 → 500 N along
    // the scenario-A sweep; tests/contact.rs).
    let force = if contact || g.k1 * f >= cfg.force_cap {
        cfg.force_cap
    } else {
        raw_force.clamp(0.0, cfg.force_cap)
    };
    // After a contact the next sample has no meaningful predecessor rate.
    let next = ImpedanceState {
        prev_d_rate: if contact { 0.0 } else { d_rate },
        ddf,
        primed: !contact,
    };
    (
        Repulsion {
            z,
            f,
            df,
            ddf,
            d_accel: raw_dd,
            force,
        },
        next,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_acts_beyond_d0() {
        let cfg = GuardConfig::default();
        let (r, _) = evaluate(
            &cfg,
            &ImpedanceState::default(),
            cfg.d0 * 1.5,
            -1.0,
            false,
            1e-3,
        );
        assert_eq!((r.f, r.df, r.force), (0.0, 0.0, 0.0));
    }

    #[test]
    fn state_round_trips_through_bytes() {
        let s = ImpedanceState {
            prev_d_rate: -1.25,
            ddf: 3.5e-7,
            primed: true,
        };
        assert_eq!(ImpedanceState::from_bytes(&s.to_bytes()), Some(s));
        assert_eq!(ImpedanceState::from_bytes(&[0u8; 3]), None);
    }
}
