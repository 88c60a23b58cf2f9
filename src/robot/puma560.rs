//! PUMA 560 kinematics in standard Denavit–Hartenberg form, exactly as the Robotics Toolbox for
//! Python's `models.DH.Puma560()` states it (Corke & Armstrong-Hélouvry 1994 parameters,
//! shoulder offset 150.05 mm, d1 = 0.67183 m so the base frame sits on the floor).
//!
//! Frame `i` is carried by link `i`; joint `i` turns about `z_{i-1}`:
//! `T_i = T_{i-1} · Rz(q_i + offset_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`.
//! Matching the toolbox convention lets users check every number against `rtb` (docs/puma560.md).

use crate::{Mat3, Vec3};
use nalgebra::{Matrix3x6, Rotation3};
use std::f64::consts::FRAC_PI_2;

/// Number of joints.
pub const DOF: usize = 6;

/// One row of a standard DH table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length `a_i` (m).
    pub a: f64,
    /// Link twist `α_i` (rad).
    pub alpha: f64,
    /// Link offset `d_i` (m).
    pub d: f64,
    /// Joint angle offset added to `q_i` (rad).
    pub offset: f64,
}

/// The PUMA 560 DH table (toolbox model, Paul's sign convention for the twists).
pub const DH: [DhRow; DOF] = [
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.67183,
        offset: 0.0,
    },
    DhRow {
        a: 0.4318,
        alpha: 0.0,
        d: 0.0,
        offset: 0.0,
    },
    DhRow {
        a: 0.0203,
        alpha: -FRAC_PI_2,
        d: 0.15005,
        offset: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.4318,
        offset: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
        offset: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        offset: 0.0,
    },
];

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Lower joint limits (rad), Wang & Chen 1991 as the toolbox cites them.
pub const Q_MIN: [f64; DOF] = [
    -160.0 * DEG,
    -45.0 * DEG,
    -225.0 * DEG,
    -110.0 * DEG,
    -100.0 * DEG,
    -266.0 * DEG,
];
/// Upper joint limits (rad).
pub const Q_MAX: [f64; DOF] = [
    160.0 * DEG,
    225.0 * DEG,
    45.0 * DEG,
    170.0 * DEG,
    100.0 * DEG,
    266.0 * DEG,
];

/// Distance of the flange (and the gripper sphere's centre) from the wrist centre along `z6` (m).
pub const FLANGE_OFFSET: f64 = 0.05625;

/// Named poses of the toolbox (rad).
pub mod poses {
    use super::{DEG, DOF};
    /// Zero angle: upper arm horizontal along +x, forearm straight up.
    pub const QZ: [f64; DOF] = [0.0; DOF];
    /// Ready: upper arm and forearm straight up.
    pub const QR: [f64; DOF] = [0.0, 90.0 * DEG, -90.0 * DEG, 0.0, 0.0, 0.0];
    /// Stretched: both along +x.
    pub const QS: [f64; DOF] = [0.0, 0.0, -90.0 * DEG, 0.0, 0.0, 0.0];
    /// Nominal table-top picking pose.
    pub const QN: [f64; DOF] = [0.0, 45.0 * DEG, -180.0 * DEG, 0.0, 45.0 * DEG, 0.0];
}

/// Placement of an arm's base frame in the world: upright, turned by `yaw` about the world z axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    /// Position of the base frame origin (m).
    pub position: [f64; 3],
    /// Rotation about the world z axis (rad).
    pub yaw: f64,
}

impl BasePose {
    /// A base at `(x, y, z)` turned by `yaw` about world z.
    pub const fn new(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        Self {
            position: [x, y, z],
            yaw,
        }
    }

    /// Arm 1 of the paper's cell: the world frame.
    pub const ARM1: BasePose = BasePose::new(0.0, 0.0, 0.0, 0.0);
    /// Arm 2 of the paper's cell: 0.60 m along world y, same orientation.
    pub const ARM2: BasePose = BasePose::new(0.0, 0.60, 0.0, 0.0);

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite()) && self.yaw.is_finite()
    }

    /// Rotation of the base frame in the world.
    pub fn rotation(&self) -> Mat3 {
        *Rotation3::from_axis_angle(&Vec3::z_axis(), self.yaw).matrix()
    }

    /// Origin of the base frame in the world.
    pub fn origin(&self) -> Vec3 {
        Vec3::from(self.position)
    }
}

/// World-frame poses of frames 0 (the base) to 6 of one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    /// Origin `o_i` of frame `i`, world frame.
    pub origin: [Vec3; DOF + 1],
    /// Orientation `R_i` of frame `i` (columns are the frame's x, y, z axes), world frame.
    pub rot: [Mat3; DOF + 1],
}

impl Default for Frames {
    fn default() -> Self {
        Self {
            origin: [Vec3::zeros(); DOF + 1],
            rot: [Mat3::identity(); DOF + 1],
        }
    }
}

impl Frames {
    /// The z axis of frame `i` (the axis of joint `i + 1`).
    #[inline]
    pub fn z(&self, i: usize) -> Vec3 {
        self.rot[i].column(2).into_owned()
    }

    /// A point given in frame `i` expressed in the world: `R_i v + o_i`.
    #[inline]
    pub fn to_world(&self, i: usize, v: &Vec3) -> Vec3 {
        self.rot[i] * v + self.origin[i]
    }
}

/// `sin_cos` of each row's twist `α_i`, which is constant: half of forward kinematics' `sin_cos`
/// calls went to recomputing these. The values are what `f64::sin_cos` returns for
/// `±FRAC_PI_2` and `0` (a unit test checks they match bit for bit).
const ALPHA_SIN_COS: [(f64, f64); DOF] = [
    (1.0, 6.123233995736766e-17),
    (0.0, 1.0),
    (-1.0, 6.123233995736766e-17),
    (1.0, 6.123233995736766e-17),
    (-1.0, 6.123233995736766e-17),
    (0.0, 1.0),
];

/// Forward kinematics of every frame, in the world, for an arm standing at `base`.
///
/// The six joints are unrolled (one instance of [`dh_step`] per row) so that each row's
/// constants reach the optimiser: the products by a twist's `±1` or `1` and by `d = 0` that
/// IEEE arithmetic allows folding go, everything else is the same expression, so the frames are
/// the same to the bit as with the row loop (a unit test keeps that loop as the reference).
pub fn forward_kinematics(base: &BasePose, q: &[f64; DOF], out: &mut Frames) {
    let mut r = base.rotation();
    let mut o = base.origin();
    out.rot[0] = r;
    out.origin[0] = o;
    dh_step::<0>(q, &mut r, &mut o, out);
    dh_step::<1>(q, &mut r, &mut o, out);
    dh_step::<2>(q, &mut r, &mut o, out);
    dh_step::<3>(q, &mut r, &mut o, out);
    dh_step::<4>(q, &mut r, &mut o, out);
    dh_step::<5>(q, &mut r, &mut o, out);
}

/// Frame `I + 1` from frame `I` (`r`, `o`, updated in place): `Rz(θ) Tz(d) Tx(a) Rx(α)` of
/// row `I` as one homogeneous transform.
#[inline(always)]
fn dh_step<const I: usize>(q: &[f64; DOF], r: &mut Mat3, o: &mut Vec3, out: &mut Frames) {
    let row = DH[I];
    let (st, ct) = (q[I] + row.offset).sin_cos();
    let (sa, ca) = ALPHA_SIN_COS[I];
    let local = Mat3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
    let t = Vec3::new(row.a * ct, row.a * st, row.d);
    *o += *r * t;
    *r *= local;
    out.rot[I + 1] = *r;
    out.origin[I + 1] = *o;
}

/// Convenience wrapper returning fresh [`Frames`].
pub fn frames(base: &BasePose, q: &[f64; DOF]) -> Frames {
    let mut f = Frames::default();
    forward_kinematics(base, q, &mut f);
    f
}

/// Linear-velocity Jacobian (world frame) of a point `p` (world frame) fixed on link `link`
/// (1..=6), eq. 20-21: column `j` is `z_{j-1} × (p − o_{j-1})` for `j ≤ link`, zero beyond.
///
/// Because every column and every force is expressed in the same (world) frame, `Jᵀ f` equals
/// the paper's base-frame product: rotating both by the base orientation leaves it unchanged.
pub fn point_jacobian(frames: &Frames, link: usize, p: &Vec3) -> Matrix3x6<f64> {
    let mut j = Matrix3x6::zeros();
    for col in 0..link.min(DOF) {
        let c = frames.z(col).cross(&(p - frames.origin[col]));
        j.set_column(col, &c);
    }
    j
}

/// Whether every joint angle lies within [`Q_MIN`], [`Q_MAX`]; returns a bit mask of the joints
/// beyond their limits (bit `i` for joint `i + 1`).
pub fn limit_violations(q: &[f64; DOF]) -> u8 {
    let mut mask = 0u8;
    for i in 0..DOF {
        if q[i] < Q_MIN[i] || q[i] > Q_MAX[i] {
            mask |= 1 << i;
        }
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_table_is_sin_cos_of_the_twists() {
        for (row, &(sa, ca)) in DH.iter().zip(&ALPHA_SIN_COS) {
            let (s, c) = row.alpha.sin_cos();
            assert_eq!((s.to_bits(), c.to_bits()), (sa.to_bits(), ca.to_bits()));
        }
    }

    /// The row loop [`forward_kinematics`] unrolled.
    fn reference_forward_kinematics(base: &BasePose, q: &[f64; DOF], out: &mut Frames) {
        let mut r = base.rotation();
        let mut o = base.origin();
        out.rot[0] = r;
        out.origin[0] = o;
        for (i, row) in DH.iter().enumerate() {
            let (st, ct) = (q[i] + row.offset).sin_cos();
            let (sa, ca) = row.alpha.sin_cos();
            let local = Mat3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
            let t = Vec3::new(row.a * ct, row.a * st, row.d);
            o += r * t;
            r *= local;
            out.rot[i + 1] = r;
            out.origin[i + 1] = o;
        }
    }

    #[test]
    fn unrolled_kinematics_match_the_row_loop_to_the_bit() {
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let bases = [
            BasePose::ARM1,
            BasePose::ARM2,
            BasePose::new(-0.4, 0.2, 0.05, -1.2),
        ];
        let mut poses = vec![
            poses::QZ,
            poses::QR,
            poses::QS,
            poses::QN,
            [-0.0; DOF],
            [std::f64::consts::PI; DOF],
        ];
        for _ in 0..5000 {
            let q: [f64; DOF] = std::array::from_fn(|i| Q_MIN[i] + (Q_MAX[i] - Q_MIN[i]) * next());
            poses.push(q);
        }
        let (mut fast, mut slow) = (Frames::default(), Frames::default());
        for (n, q) in poses.iter().enumerate() {
            let base = &bases[n % bases.len()];
            forward_kinematics(base, q, &mut fast);
            reference_forward_kinematics(base, q, &mut slow);
            for i in 0..=DOF {
                let a = fast.rot[i].iter().chain(fast.origin[i].iter());
                let b = slow.rot[i].iter().chain(slow.origin[i].iter());
                for (x, y) in a.zip(b) {
                    assert_eq!(x.to_bits(), y.to_bits(), "frame {i} at {q:?}");
                }
            }
        }
    }

    #[test]
    fn qz_origins_match_the_fact_sheet() {
        let f = frames(&BasePose::ARM1, &poses::QZ);
        let expect = [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.67183],
            [0.4318, 0.0, 0.67183],
            [0.4521, -0.15005, 0.67183],
            [0.4521, -0.15005, 1.10363],
            [0.4521, -0.15005, 1.10363],
            [0.4521, -0.15005, 1.10363],
        ];
        for (i, e) in expect.iter().enumerate() {
            assert!(
                (f.origin[i] - Vec3::from(*e)).norm() < 1e-12,
                "frame {i}: {:?}",
                f.origin[i]
            );
        }
    }
}
