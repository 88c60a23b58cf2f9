//! PUMA 560 rigid-body dynamics with the Robotics Toolbox's inertial parameters and conventions
//! (`rtb.models.DH.Puma560()`, see `docs/puma560.md` §3).
//!
//! The co-simulation harness integrates `M(q) q̈ = τ − C(q, q̇) q̇ − g(q) + f(q̇)` every 1 ms, so
//! every function here works on fixed-size stack values and never allocates.
//!
//! Conventions, chosen so that every number can be checked against the toolbox:
//! * link `i`'s centre of mass [`COM`] and inertia [`INERTIA`] are given in **standard-DH frame
//!   `i`** (the frame carried by link `i`, at the far end of the link), and the recursion below is
//!   the toolbox's standard-DH Newton–Euler (`rne_dh`);
//! * [`mass_matrix`] includes the reflected motor inertia `Jm·G²` on its diagonal;
//! * [`gravity_torque`] is the torque that *holds* the arm still, `+∂V/∂q`;
//! * [`friction_torque`] is the friction acting on the joint, so it *opposes* motion, and
//!   [`rne`] subtracts it: `rne = M q̈ + C q̇ + g − f`.
//!
//! Gravity is fixed in the world and points along −z. Both arms of the cell stand upright, and a
//! base yaw or offset does not change gravity's direction in the base frame, so nothing here
//! needs the base pose.

use super::puma560::{forward_kinematics, BasePose, Frames, DH, DOF};
use crate::{Mat3, Vec3};
use nalgebra::{Matrix6, Vector6};

/// Gravitational acceleration in the world (and in every upright base frame), m/s², pointing down.
///
/// The toolbox stores the same vector as `g0`; older code wrote `[0 0 9.81]` meaning the upward
/// base acceleration that stands in for gravity. [`rne`] uses it in that second sense.
pub const G0: [f64; 3] = [0.0, 0.0, -9.81];

/// Link masses `m_i` (kg). `m1 = 0` because Armstrong gives none and, sitting on the waist axis,
/// it cannot enter any joint equation.
pub const MASS: [f64; DOF] = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09];

/// Centre of mass `r_i` of link `i` in its own DH frame `i` (m).
pub const COM: [[f64; 3]; DOF] = [
    [0.0, 0.0, 0.0],
    [-0.3638, 0.006, 0.2275],
    [-0.0203, -0.0141, 0.070],
    [0.0, 0.019, 0.0],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 0.032],
];

/// Principal moments `(I_xx, I_yy, I_zz)` of link `i` about its centre of mass, axes parallel to
/// DH frame `i` (kg·m²). All products of inertia are zero in the toolbox model. Link 1 has only
/// `I_yy` because `y1` is the waist axis: it is the trunk's inertia about that axis.
pub const INERTIA: [[f64; 3]; DOF] = [
    [0.0, 0.35, 0.0],
    [0.13, 0.524, 0.539],
    [0.066, 0.086, 0.0125],
    [1.8e-3, 1.3e-3, 1.8e-3],
    [0.3e-3, 0.4e-3, 0.3e-3],
    [0.15e-3, 0.15e-3, 0.04e-3],
];

/// Motor rotor inertia `Jm` (kg·m², motor side).
pub const JM: [f64; DOF] = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6];

/// Gear ratio `G` (motor turns per joint turn). Joints 1 and 3 are negative: that flips motor
/// directions, and only `G²` and `|G|` enter the joint-side dynamics.
pub const GEAR: [f64; DOF] = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686];

/// Viscous friction `B` (N·m·s/rad, motor side).
pub const VISCOUS: [f64; DOF] = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6];

/// Coulomb friction `Tc⁺` for positive joint velocity (N·m, motor side).
pub const COULOMB_POS: [f64; DOF] = [0.395, 0.126, 0.132, 11.2e-3, 9.26e-3, 3.96e-3];

/// Coulomb friction `Tc⁻` for negative joint velocity (N·m, motor side; negative, so that
/// `|G|·Tc⁻` already points against a negative velocity).
pub const COULOMB_NEG: [f64; DOF] = [-0.435, -0.071, -0.105, -16.9e-3, -14.5e-3, -10.5e-3];

/// Which external effects [`rne`] and [`forward_dynamics`] include. The rigid-body and motor
/// inertia terms are always included.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DynOptions {
    /// Include gravity [`G0`].
    pub gravity: bool,
    /// Include joint friction [`friction_torque`].
    pub friction: bool,
}

impl DynOptions {
    /// Gravity and friction, as the toolbox's own `rne` computes by default.
    pub const TOOLBOX: DynOptions = DynOptions {
        gravity: true,
        friction: true,
    };
    /// Neither gravity nor friction: `M q̈ + C q̇` only.
    pub const RIGID: DynOptions = DynOptions {
        gravity: false,
        friction: false,
    };
}

impl Default for DynOptions {
    /// Gravity on, friction off.
    ///
    /// Friction is off by default (unlike the toolbox's `rne`) because the Coulomb term jumps at
    /// `q̇ = 0`: a fixed-step integrator then chatters around rest, and the model stops being
    /// conservative, which hides integration and controller errors that an energy check would
    /// otherwise catch. Plants that want the drive losses opt in with `friction: true` (or
    /// [`DynOptions::TOOLBOX`]).
    fn default() -> Self {
        DynOptions {
            gravity: true,
            friction: false,
        }
    }
}

/// [`forward_dynamics`] could not factor the mass matrix.
///
/// With the toolbox parameters `M(q)` is positive definite at every finite `q` (its diagonal
/// alone carries at least 0.17 kg·m² of motor inertia), so this only happens for non-finite inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite;

impl std::fmt::Display for NotPositiveDefinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("mass matrix is not symmetric positive definite (non-finite joint state?)")
    }
}

impl std::error::Error for NotPositiveDefinite {}

/// Joint-side reflected motor inertia `Jm·G²` of joint `i`.
#[inline]
fn motor_inertia(i: usize) -> f64 {
    JM[i] * GEAR[i] * GEAR[i]
}

/// The per-configuration part of the recursion: for each link, the rotation of frame `i` in frame
/// `i−1` and the origin of frame `i` seen from frame `i−1`'s origin, expressed in frame `i`
/// (the toolbox's `p*`). Computed once per `q` so that [`mass_matrix`] can reuse it for its six
/// columns.
struct Chain {
    rot: [Mat3; DOF],
    pstar: [Vec3; DOF],
}

impl Chain {
    fn new(q: &[f64; DOF]) -> Self {
        let mut rot = [Mat3::identity(); DOF];
        let mut pstar = [Vec3::zeros(); DOF];
        for (i, row) in DH.iter().enumerate() {
            let (st, ct) = (q[i] + row.offset).sin_cos();
            let (sa, ca) = row.alpha.sin_cos();
            rot[i] = Mat3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
            pstar[i] = Vec3::new(row.a, row.d * sa, row.d * ca);
        }
        Chain { rot, pstar }
    }

    /// Standard-DH Newton–Euler (Luh–Walker–Paul, as the toolbox's `rne_dh`): rigid-body torque
    /// plus reflected motor inertia, no friction. `gravity` selects whether the base accelerates
    /// upwards at 9.81 m/s², which is how gravity enters without touching every link.
    fn rne(&self, dq: &[f64; DOF], ddq: &[f64; DOF], gravity: bool) -> [f64; DOF] {
        let z0 = Vec3::z();
        let mut w = Vec3::zeros();
        let mut wd = Vec3::zeros();
        let mut vd = if gravity {
            -Vec3::from(G0)
        } else {
            Vec3::zeros()
        };

        // Outward pass: each link's net force and moment about its centre of mass, in its frame.
        let mut force = [Vec3::zeros(); DOF];
        let mut moment = [Vec3::zeros(); DOF];
        for i in 0..DOF {
            let rt = self.rot[i].transpose();
            let p = self.pstar[i];
            let wd_new = rt * (wd + z0 * ddq[i] + w.cross(&(z0 * dq[i])));
            let w_new = rt * (w + z0 * dq[i]);
            vd = wd_new.cross(&p) + w_new.cross(&w_new.cross(&p)) + rt * vd;
            w = w_new;
            wd = wd_new;

            let r = Vec3::from(COM[i]);
            let vc = wd.cross(&r) + w.cross(&w.cross(&r)) + vd;
            let inertia = Mat3::from_diagonal(&Vec3::from(INERTIA[i]));
            force[i] = MASS[i] * vc;
            moment[i] = inertia * wd + w.cross(&(inertia * w));
        }

        // Inward pass: force and moment that link i−1 exerts on link i at o_{i−1}, in frame i.
        let mut f = Vec3::zeros();
        let mut n = Vec3::zeros();
        let mut tau = [0.0; DOF];
        for i in (0..DOF).rev() {
            let p = self.pstar[i];
            let r = Vec3::from(COM[i]);
            if i + 1 < DOF {
                let next = self.rot[i + 1];
                n = next * (n + (next.transpose() * p).cross(&f));
                f = next * f;
            }
            n += (p + r).cross(&force[i]) + moment[i];
            f += force[i];
            // Joint i turns about z_{i−1}, which in frame i is the last row of rot[i].
            let axis = self.rot[i].transpose() * z0;
            tau[i] = n.dot(&axis) + motor_inertia(i) * ddq[i];
        }
        tau
    }
}

/// Inverse dynamics: the joint torques that produce `ddq` at state `(q, dq)`,
/// `M(q) q̈ + C(q, q̇) q̇ [+ g(q)] [− f(q̇)]`, with the toolbox `rne`'s conventions (rigid links,
/// reflected motor inertia `Jm·G²·q̈` always; gravity and friction as `opts` says).
pub fn rne(q: &[f64; DOF], dq: &[f64; DOF], ddq: &[f64; DOF], opts: &DynOptions) -> [f64; DOF] {
    let mut tau = Chain::new(q).rne(dq, ddq, opts.gravity);
    if opts.friction {
        let f = friction_torque(dq);
        for (t, fi) in tau.iter_mut().zip(f) {
            *t -= fi;
        }
    }
    tau
}

/// Joint-space inertia matrix `M(q)`: rigid links plus `diag(Jm·G²)`, as the toolbox's `inertia`.
///
/// Column `j` is the torque for a unit acceleration of joint `j` with the arm at rest and no
/// gravity. The result is symmetrised so that rounding cannot make it fail a Cholesky test.
pub fn mass_matrix(q: &[f64; DOF]) -> Matrix6<f64> {
    let chain = Chain::new(q);
    let zero = [0.0; DOF];
    let mut m = Matrix6::zeros();
    for j in 0..DOF {
        let mut e = [0.0; DOF];
        e[j] = 1.0;
        let col = chain.rne(&zero, &e, false);
        m.set_column(j, &Vector6::from(col));
    }
    (m + m.transpose()) * 0.5
}

/// `M(q)` from the arm's frames (any base pose: a rigid base moves every link alike), as the
/// sum over links of `J_vᵀ m J_v + J_ωᵀ R I Rᵀ J_ω` at their centres of mass plus the motor
/// inertia: a few hundred flops, against [`mass_matrix`]'s six Newton–Euler passes (the
/// reference it is tested against). The guard uses it every sample, on frames it already has.
pub fn mass_matrix_from_frames(frames: &Frames) -> Matrix6<f64> {
    let a = lower_mass_matrix(frames);
    Matrix6::from_fn(|r, c| if r >= c { a[c][r] } else { a[r][c] })
}

/// The lower triangle of `M(q)` column by column (`a[col][row]`, `row ≥ col`; the rest is 0),
/// which is all a Cholesky factorisation reads.
///
/// Every entry is formed by the same floating-point operations, in the same order, as the
/// nalgebra expression this replaced (`r · diag(I) · rᵀ`, then per link
/// `m_jk += m (J_v)_j·(J_v)_k + z_j·(I z_k)`), so `M` is the same to the bit; what goes is the
/// work on zeros: the 18 products by the off-diagonal zeros of `diag(I)`, the columns of
/// joints beyond the link (computed as zeros, never read) and the mirrored half.
#[inline]
fn lower_mass_matrix(frames: &Frames) -> [[f64; DOF]; DOF] {
    let mut a = [[0.0; DOF]; DOF];
    let z: [Vec3; DOF] = std::array::from_fn(|j| frames.z(j));
    let mut lin = [Vec3::zeros(); DOF];
    let mut ang = [Vec3::zeros(); DOF];
    for link in 0..DOF {
        // Link `link` is carried by frame `link + 1` and moved by joints 0..=link.
        let (r, o) = (&frames.rot[link + 1], &frames.origin[link + 1]);
        let c = r * Vec3::from(COM[link]) + o;
        let d = INERTIA[link];
        // Column k of r·diag(I) is I_k times column k of r: the two zero terms nalgebra added
        // to each product can only change the sign of a zero, never a nonzero value.
        let rd = Mat3::from_columns(&[r.column(0) * d[0], r.column(1) * d[1], r.column(2) * d[2]]);
        let inertia = rd * r.transpose();
        for j in 0..=link {
            lin[j] = z[j].cross(&(c - frames.origin[j]));
            ang[j] = inertia * z[j];
        }
        for j in 0..=link {
            for k in j..=link {
                a[j][k] += MASS[link] * lin[j].dot(&lin[k]) + z[j].dot(&ang[k]);
            }
        }
    }
    for (j, col) in a.iter_mut().enumerate() {
        col[j] += motor_inertia(j);
    }
    a
}

/// `wᵀ M⁻¹ w` for a joint-space vector `w` and the arm at `frames`. With `w = Jᵀ n`, `J` a
/// point's Jacobian and `n` a unit direction, it is the inverse of the arm's effective mass at
/// that point along `n` (the operational-space inertia, Khatib 1987): how fast a unit force
/// there accelerates the point along `n`.
///
/// The Cholesky factorisation and the two triangular solves run in place on the stack, in the
/// order of operations of nalgebra's `Cholesky::new` and `solve` (which the tests check to the
/// bit), without building the full matrix or copying it.
pub fn inverse_effective_mass(frames: &Frames, w: &Vector6<f64>) -> f64 {
    let mut a = lower_mass_matrix(frames);
    // M is positive definite (the reflected motor inertias alone make it so); if rounding ever
    // says otherwise, report the point as infinitely mobile, the conservative answer.
    if !cholesky_in_place(&mut a) {
        return f64::INFINITY;
    }
    let mut x: [f64; DOF] = (*w).into();
    // L y = w.
    for i in 0..DOF {
        let coeff = x[i] / a[i][i];
        x[i] = coeff;
        for k in i + 1..DOF {
            x[k] += -coeff * a[i][k];
        }
    }
    // Lᵀ x = y.
    for i in (0..DOF).rev() {
        let mut dot = 0.0;
        for k in i + 1..DOF {
            dot += a[i][k] * x[k];
        }
        x[i] = (x[i] - dot) / a[i][i];
    }
    let mut wx = 0.0;
    for k in 0..DOF {
        wx += w[k] * x[k];
    }
    wx.max(0.0)
}

/// Cholesky factor `L` (`M = L Lᵀ`) over the lower triangle of `a` (`a[col][row]`), as
/// nalgebra's `Cholesky::new` computes it (left-looking, column by column); false where a pivot
/// is zero, negative or NaN.
#[inline]
fn cholesky_in_place(a: &mut [[f64; DOF]; DOF]) -> bool {
    for j in 0..DOF {
        for k in 0..j {
            let factor = -a[k][j];
            let col_k = a[k];
            for (y, x) in a[j][j..].iter_mut().zip(&col_k[j..]) {
                *y += factor * x;
            }
        }
        let diag = a[j][j];
        // nalgebra's two tests: a zero pivot, and one `try_sqrt` refuses (negative or NaN).
        if diag == 0.0 || diag.is_nan() || diag < 0.0 {
            return false;
        }
        let denom = diag.sqrt();
        a[j][j] = denom;
        for y in &mut a[j][j + 1..] {
            *y /= denom;
        }
    }
    true
}

/// Coriolis and centripetal torque `C(q, q̇) q̇`, without gravity or friction (toolbox `coriolis`
/// times `q̇`).
pub fn coriolis_vector(q: &[f64; DOF], dq: &[f64; DOF]) -> [f64; DOF] {
    Chain::new(q).rne(dq, &[0.0; DOF], false)
}

/// Gravity torque `g(q)`: the torque needed to hold the arm still, `+∂V/∂q` (toolbox `gravload`).
pub fn gravity_torque(q: &[f64; DOF]) -> [f64; DOF] {
    Chain::new(q).rne(&[0.0; DOF], &[0.0; DOF], true)
}

/// Joint-side friction `f(q̇)`, the torque friction exerts on each joint, so it opposes motion:
/// `f_i = −(B_i·G_i²·q̇_i + |G_i|·Tc_i)`, with `Tc_i = Tc⁺` for `q̇_i > 0`, `Tc⁻` for `q̇_i < 0`
/// and no Coulomb term at exact rest (the toolbox models no stiction).
pub fn friction_torque(dq: &[f64; DOF]) -> [f64; DOF] {
    let mut f = [0.0; DOF];
    for i in 0..DOF {
        let coulomb = if dq[i] > 0.0 {
            COULOMB_POS[i]
        } else if dq[i] < 0.0 {
            COULOMB_NEG[i]
        } else {
            0.0
        };
        f[i] = -(VISCOUS[i] * GEAR[i] * GEAR[i] * dq[i] + GEAR[i].abs() * coulomb);
    }
    f
}

/// Gravitational potential energy `V(q) = −Σ m_i g0 · c_i` (J), with the centres of mass `c_i`
/// measured from the arm's base frame origin (the floor under the waist axis). The datum is
/// irrelevant to the dynamics; only `∂V/∂q` matters.
pub fn potential_energy(q: &[f64; DOF]) -> f64 {
    let mut frames = Frames::default();
    forward_kinematics(&BasePose::ARM1, q, &mut frames);
    let g0 = Vec3::from(G0);
    (0..DOF)
        .map(|i| -MASS[i] * g0.dot(&frames.to_world(i + 1, &Vec3::from(COM[i]))))
        .sum()
}

/// Kinetic energy `½ q̇ᵀ M(q) q̇` (J), including the spinning rotors (`Jm·G²`), so that it is
/// the energy [`forward_dynamics`] conserves.
pub fn kinetic_energy(q: &[f64; DOF], dq: &[f64; DOF]) -> f64 {
    let v = Vector6::from(*dq);
    0.5 * v.dot(&(mass_matrix(q) * v))
}

/// Forward dynamics: the joint accelerations `q̈ = M⁻¹ (τ − C q̇ [− g] [+ f])` under applied joint
/// torque `tau`, with gravity and friction as `opts` says.
///
/// `M` is solved by Cholesky (it is symmetric positive definite). Instead of panicking, a failed
/// factorisation — possible only for non-finite inputs — returns [`NotPositiveDefinite`].
pub fn forward_dynamics(
    q: &[f64; DOF],
    dq: &[f64; DOF],
    tau: &[f64; DOF],
    opts: &DynOptions,
) -> Result<[f64; DOF], NotPositiveDefinite> {
    let bias = rne(q, dq, &[0.0; DOF], opts);
    let rhs = Vector6::from(*tau) - Vector6::from(bias);
    let chol = mass_matrix(q).cholesky().ok_or(NotPositiveDefinite)?;
    let ddq = chol.solve(&rhs);
    if ddq.iter().all(|v| v.is_finite()) {
        Ok(ddq.into())
    } else {
        Err(NotPositiveDefinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::puma560::{Q_MAX, Q_MIN};

    /// The nalgebra formulation [`lower_mass_matrix`] and [`inverse_effective_mass`] replaced,
    /// kept as the reference they must match to the bit.
    fn reference_mass_matrix(frames: &Frames) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let z: [Vec3; DOF] = std::array::from_fn(|j| frames.z(j));
        for link in 0..DOF {
            let (r, o) = (&frames.rot[link + 1], &frames.origin[link + 1]);
            let c = r * Vec3::from(COM[link]) + o;
            let inertia = r * Mat3::from_diagonal(&Vec3::from(INERTIA[link])) * r.transpose();
            let lin: [Vec3; DOF] = std::array::from_fn(|j| {
                if j <= link {
                    z[j].cross(&(c - frames.origin[j]))
                } else {
                    Vec3::zeros()
                }
            });
            let ang: [Vec3; DOF] = std::array::from_fn(|j| {
                if j <= link {
                    inertia * z[j]
                } else {
                    Vec3::zeros()
                }
            });
            for j in 0..=link {
                for k in j..=link {
                    m[(j, k)] += MASS[link] * lin[j].dot(&lin[k]) + z[j].dot(&ang[k]);
                }
            }
        }
        for j in 0..DOF {
            m[(j, j)] += motor_inertia(j);
            for k in 0..j {
                m[(j, k)] = m[(k, j)];
            }
        }
        m
    }

    fn reference_inverse_effective_mass(frames: &Frames, w: &Vector6<f64>) -> f64 {
        match reference_mass_matrix(frames).cholesky() {
            Some(c) => w.dot(&c.solve(w)).max(0.0),
            None => f64::INFINITY,
        }
    }

    /// A deterministic uniform sequence in [0, 1) (64-bit LCG, top 53 bits).
    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn stack_cholesky_matches_nalgebra_to_the_bit() {
        let mut s = 12u64;
        let bases = [
            BasePose::ARM1,
            BasePose::ARM2,
            BasePose::new(0.3, -0.2, 0.1, 2.5),
        ];
        let mut poses: Vec<[f64; DOF]> = vec![[0.0; DOF], [std::f64::consts::FRAC_PI_2; DOF]];
        for _ in 0..2000 {
            poses.push(std::array::from_fn(|i| {
                Q_MIN[i] + (Q_MAX[i] - Q_MIN[i]) * uniform(&mut s)
            }));
        }
        for (n, q) in poses.iter().enumerate() {
            let frames = crate::robot::puma560::frames(&bases[n % bases.len()], q);
            let m = mass_matrix_from_frames(&frames);
            let r = reference_mass_matrix(&frames);
            for (a, b) in m.iter().zip(r.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "M at {q:?}: {m} vs {r}");
            }
            let w = Vector6::from_fn(|_, _| 4.0 * uniform(&mut s) - 2.0);
            for w in [w, Vector6::zeros(), Vector6::x()] {
                let fast = inverse_effective_mass(&frames, &w);
                let slow = reference_inverse_effective_mass(&frames, &w);
                assert_eq!(
                    fast.to_bits(),
                    slow.to_bits(),
                    "{q:?} {w}: {fast} vs {slow}"
                );
            }
        }
    }

    #[test]
    fn a_non_finite_mass_matrix_reports_infinite_mobility() {
        let mut frames = crate::robot::puma560::frames(&BasePose::ARM1, &[0.3; DOF]);
        frames.origin[6].x = f64::NAN;
        let w = Vector6::repeat(1.0);
        assert_eq!(inverse_effective_mass(&frames, &w), f64::INFINITY);
        assert_eq!(reference_inverse_effective_mass(&frames, &w), f64::INFINITY);
    }
}
