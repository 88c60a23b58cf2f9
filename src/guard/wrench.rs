//! The force's terms gathered per body as wrenches, so that each arm's Jacobian is applied
//! once per body a term pushes rather than once per term.
//!
//! A term pushes a body with force `f` at point `p`. Its joint torques are `Jᵀ(p) f` and its
//! share of `ḋ` is `f · J(p) q̇`; for a revolute joint with unit axis `z` through `o` the
//! column is `z × (p − o)`, and `(z × (p − o)) · f = z · (M − o × F)` with `F = f` and
//! `M = p × f`. Both are linear in `(F, M)`, so the terms on one body add up to one wrench
//! first: a blended step has tens of terms (features, contact pieces) on two or three bodies.

use super::model::{Kinematics, Model};
use crate::robot::chain::{ChainFrames, JointKind};
use crate::robot::puma560::{Frames, DOF};
use crate::Vec3;

/// A force `f` and its moment about the world origin `m = Σ p × f`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Wrench {
    f: Vec3,
    m: Vec3,
}

impl Wrench {
    #[inline]
    fn add(&mut self, f: &Vec3, p: &Vec3) {
        self.f += f;
        self.m += p.cross(f);
    }

    /// `z · (m − o × f)`: the generalised force on a revolute joint with axis `z` through `o`.
    #[inline]
    fn about(&self, z: &Vec3, o: &Vec3) -> f64 {
        z.dot(&(self.m - o.cross(&self.f)))
    }
}

/// Per body of one arm: the wrench of every term (what `ḋ` sees) and of the terms that push
/// that side (what the torques see; a contact piece pushes one side only).
#[derive(Debug, Clone, Default)]
pub(crate) struct Loads {
    rate: Vec<Wrench>,
    torque: Vec<Wrench>,
    touched: Vec<bool>,
}

impl Loads {
    /// Room for `bodies` bodies.
    pub(crate) fn new(bodies: usize) -> Self {
        Self {
            rate: vec![Wrench::default(); bodies],
            torque: vec![Wrench::default(); bodies],
            touched: vec![false; bodies],
        }
    }

    pub(crate) fn clear(&mut self) {
        for (t, (r, q)) in self
            .touched
            .iter_mut()
            .zip(self.rate.iter_mut().zip(self.torque.iter_mut()))
        {
            if *t {
                *r = Wrench::default();
                *q = Wrench::default();
                *t = false;
            }
        }
    }

    /// Adds force `f` at `p` on body `body`; `pushes` says whether the term pushes this side.
    #[inline]
    pub(crate) fn add(&mut self, body: usize, f: &Vec3, p: &Vec3, pushes: bool) {
        let (Some(r), Some(q), Some(t)) = (
            self.rate.get_mut(body),
            self.torque.get_mut(body),
            self.touched.get_mut(body),
        ) else {
            return;
        };
        r.add(f, p);
        if pushes {
            q.add(f, p);
        }
        *t = true;
    }

    /// Arm `arm`'s joint torques per unit of force, added to `torque`, and its share of `ḋ`
    /// for joint velocities `dq`.
    pub(crate) fn apply(
        &self,
        model: &Model,
        arm: usize,
        puma: &Frames,
        chain: &ChainFrames,
        dq: &[f64],
        torque: &mut [f64],
    ) -> f64 {
        let mut rate = 0.0;
        let bodies = &model.arm(arm).bodies;
        for (k, body) in bodies.iter().enumerate() {
            if !self.touched.get(k).copied().unwrap_or(false) {
                continue;
            }
            let (r, q) = (&self.rate[k], &self.torque[k]);
            match &model.arm(arm).kinematics {
                Kinematics::Puma560 => {
                    for col in 0..body.frame.min(DOF) {
                        let (z, o) = (puma.z(col), &puma.origin[col]);
                        if let Some(t) = torque.get_mut(col) {
                            *t += q.about(&z, o);
                        }
                        rate += dq.get(col).copied().unwrap_or(0.0) * r.about(&z, o);
                    }
                }
                Kinematics::Chain { chain: c, .. } => {
                    let mut link = Some(body.frame);
                    while let Some(i) = link {
                        let Some(l) = c.links.get(i) else {
                            break;
                        };
                        if let (Some(m), Some(z), Some(pose)) =
                            (&l.motion, chain.axis.get(i), chain.pose.get(i))
                        {
                            let (gq, gr) = match m.kind {
                                JointKind::Revolute => {
                                    (q.about(z, &pose.trans), r.about(z, &pose.trans))
                                }
                                JointKind::Prismatic => (z.dot(&q.f), z.dot(&r.f)),
                            };
                            if let Some(t) = torque.get_mut(m.input) {
                                *t += gq * m.multiplier;
                            }
                            rate += dq.get(m.input).copied().unwrap_or(0.0) * gr * m.multiplier;
                        }
                        link = l.parent;
                    }
                }
            }
        }
        rate
    }
}
