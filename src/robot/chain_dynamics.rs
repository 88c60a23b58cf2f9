//! Rigid-body dynamics of a general [`Chain`]: the joint-space inertia matrix `M(q)`, the
//! effective-mass query `wᵀ M⁻¹ w` the guard's limiter needs, recursive Newton–Euler inverse
//! dynamics `τ = M q̈ + C q̇ + g` and forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)`.
//!
//! Conventions (the same as Pinocchio's for a URDF model, so its `crba`/`rnea` can serve as a
//! reference):
//! * everything is computed in the world frame, on the link frames [`Chain::forward_kinematics`]
//!   produces; a revolute link turns about its own frame origin, a prismatic one slides along its
//!   axis;
//! * `gravity` is the world's gravitational acceleration (e.g. `(0, 0, −9.81)`), and the torque
//!   returned includes the torque that holds the arm against it (`+∂V/∂q`);
//! * a link's motion value is `multiplier · q[input] + offset`, so a mimic link contributes
//!   `multiplier ·` its Jacobian column to its input, and `multiplier · (axis · wrench)` to that
//!   input's torque;
//! * a link without an [`Inertial`](super::chain::Inertial) contributes nothing; no motor inertia
//!   and no friction are modelled (a URDF gives neither).
//!
//! The guard calls [`mass_matrix`] and [`inverse_effective_mass`] in its real-time step and the
//! co-simulation harness integrates [`forward_dynamics`] at 1 kHz, so nothing here allocates:
//! the caller provides the output and scratch buffers, or a [`DynamicsWorkspace`] built once per
//! chain. Buffers of the wrong size and malformed chains are reported as [`DynamicsError`]s.

use super::chain::{Chain, ChainFrames, JointKind, Motion, Pose};
use crate::Vec3;

/// Relative pivot threshold of the Cholesky factorisation: a pivot at or below this fraction of
/// `M`'s largest diagonal entry means a joint (or combination of joints) that moves no mass. In
/// exact arithmetic that pivot would be zero; rounding leaves it around `1e-16` of the diagonal,
/// far below any genuine pivot of an arm (a wrist's inertia is rarely under `1e-6` of a
/// shoulder's).
const PIVOT_TOLERANCE: f64 = 1e-12;

/// Why a dynamics computation could not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicsError {
    /// A vector or buffer has the wrong length for the chain.
    Length {
        /// Which argument.
        what: &'static str,
        /// The length the chain needs (a minimum for scratch buffers).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The chain is malformed.
    BadChain {
        /// Index of the offending link.
        link: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A joint-space vector has a non-finite entry.
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// `M(q)` is not positive definite: some joint moves no mass (or the state is not finite),
    /// so the accelerations are not determined.
    NotPositiveDefinite,
}

impl std::fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DynamicsError::Length {
                what,
                expected,
                got,
            } => write!(f, "{what} has length {got}, the chain needs {expected}"),
            DynamicsError::BadChain { link, reason } => write!(f, "chain link {link}: {reason}"),
            DynamicsError::NonFinite { what } => write!(f, "{what} has a non-finite entry"),
            DynamicsError::NotPositiveDefinite => f.write_str(
                "mass matrix is not positive definite (a joint that moves no mass, or a \
                 non-finite state)",
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), DynamicsError> {
    if expected == got {
        Ok(())
    } else {
        Err(DynamicsError::Length {
            what,
            expected,
            got,
        })
    }
}

/// The structural invariants every function here indexes by: parents before children and
/// inputs within [`Chain::dof`]. [`Chain::forward_kinematics`] relies on them too.
fn check_chain(chain: &Chain) -> Result<(), DynamicsError> {
    let n = chain.dof();
    for (k, link) in chain.links.iter().enumerate() {
        if let Some(p) = link.parent {
            if p >= k {
                return Err(DynamicsError::BadChain {
                    link: k,
                    reason: "parent does not come before the link",
                });
            }
        }
        if let Some(m) = &link.motion {
            if m.input >= n {
                return Err(DynamicsError::BadChain {
                    link: k,
                    reason: "motion input is not one of the chain's joints",
                });
            }
        }
    }
    Ok(())
}

fn check_frames(chain: &Chain, frames: &ChainFrames) -> Result<(), DynamicsError> {
    check_len("frames.pose", chain.links.len(), frames.pose.len())?;
    check_len("frames.axis", chain.links.len(), frames.axis.len())
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), DynamicsError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(DynamicsError::NonFinite { what })
    }
}

/// The linear (at world point `p`) and angular velocity that link `i`'s motion gives per unit of
/// its input, i.e. its contribution to the input's Jacobian columns.
#[inline]
fn motion_columns(frames: &ChainFrames, i: usize, m: &Motion, p: &Vec3) -> (Vec3, Vec3) {
    let a = frames.axis[i];
    match m.kind {
        JointKind::Revolute => (
            a.cross(&(p - frames.pose[i].trans)) * m.multiplier,
            a * m.multiplier,
        ),
        JointKind::Prismatic => (a * m.multiplier, Vec3::zeros()),
    }
}

/// `M(q)` into `m` (row-major `n × n`, `n = chain.dof()`) from `frames` as
/// [`Chain::forward_kinematics`] computed them (any base pose):
/// `Σ_links J_vᵀ m J_v + J_ωᵀ (R I Rᵀ) J_ω` with `J_v` taken at the link's centre of mass.
///
/// The columns are built on the fly, motion by motion along each link's path to the root, so
/// nothing is allocated; the result is exactly symmetric.
pub fn mass_matrix(
    chain: &Chain,
    frames: &ChainFrames,
    m: &mut [f64],
) -> Result<(), DynamicsError> {
    check_chain(chain)?;
    check_frames(chain, frames)?;
    let n = chain.dof();
    check_len("mass matrix", n * n, m.len())?;
    fill_mass_matrix(chain, frames, n, m);
    Ok(())
}

/// [`mass_matrix`] on validated arguments.
fn fill_mass_matrix(chain: &Chain, frames: &ChainFrames, n: usize, m: &mut [f64]) {
    m.fill(0.0);
    for (k, link) in chain.links.iter().enumerate() {
        let Some(inertial) = &link.inertial else {
            continue;
        };
        let pose = &frames.pose[k];
        let c = pose.apply(&inertial.com);
        let inertia = pose.rot * inertial.inertia * pose.rot.transpose();
        // Only the upper triangle (in path order) is accumulated, then mirrored: the pair
        // (i, j) and (j, i) of motions give the same product, and mirroring keeps M exactly
        // symmetric whatever rounding does.
        let mut a = Some(k);
        while let Some(i) = a {
            let li = &chain.links[i];
            if let Some(mi) = &li.motion {
                let (vi, wi) = motion_columns(frames, i, mi, &c);
                let iwi = inertia * wi;
                let mut b = Some(i);
                while let Some(j) = b {
                    let lj = &chain.links[j];
                    if let Some(mj) = &lj.motion {
                        let (vj, wj) = motion_columns(frames, j, mj, &c);
                        let e = inertial.mass * vi.dot(&vj) + wj.dot(&iwi);
                        let (r, s) = (mi.input.min(mj.input), mi.input.max(mj.input));
                        // Two motions driven by one input meet on the diagonal twice (as
                        // (i, j) and (j, i)), once per order; the upper-triangle walk visits
                        // only one order, so it counts the cross term twice.
                        let weight = if r == s && i != j { 2.0 } else { 1.0 };
                        m[r * n + s] += weight * e;
                    }
                    b = lj.parent;
                }
            }
            a = li.parent;
        }
    }
    for r in 0..n {
        for s in 0..r {
            m[r * n + s] = m[s * n + r];
        }
    }
}

/// In-place Cholesky `M = L Lᵀ` on the lower triangle of the row-major `n × n` matrix `a`.
/// Returns `false` if `M` is not (numerically) positive definite, see [`PIVOT_TOLERANCE`].
fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    let max_diag = (0..n).map(|i| a[i * n + i]).fold(0.0, f64::max);
    if !max_diag.is_finite() || max_diag <= 0.0 {
        return false;
    }
    let tolerance = PIVOT_TOLERANCE * max_diag;
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        // Written so that a NaN pivot fails too.
        if d.is_nan() || d <= tolerance {
            return false;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / l;
        }
    }
    true
}

/// Solves `L y = x` in place (`x` becomes `y`), `L` the lower triangle of `a`.
fn forward_substitute(a: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= a[i * n + k] * x[k];
        }
        x[i] = s / a[i * n + i];
    }
}

/// Solves `Lᵀ y = x` in place, `L` the lower triangle of `a`.
fn back_substitute(a: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= a[k * n + i] * x[k];
        }
        x[i] = s / a[i * n + i];
    }
}

/// Length [`inverse_effective_mass`] needs of its scratch buffer: `n² + n`.
pub fn effective_mass_scratch_len(chain: &Chain) -> usize {
    let n = chain.dof();
    n * n + n
}

/// `wᵀ M(q)⁻¹ w` for a joint-space vector `w` (length `n`) at `frames`. With `w = Jᵀ u`, `J` a
/// point's Jacobian and `u` a unit direction, it is the inverse of the arm's effective mass at
/// that point along `u`.
///
/// `scratch` needs at least [`effective_mass_scratch_len`] (`n² + n`) entries: `M` is built and
/// Cholesky-factored in its first `n²`, and `L⁻¹ w` solved in the next `n`
/// (`wᵀ M⁻¹ w = |L⁻¹ w|²`).
///
/// If `M` is not positive definite — a joint that moves no mass (a link without inertial at the
/// end of the chain), a chain with no inertia at all, or non-finite frames — the answer is
/// `f64::INFINITY`: the point is treated as infinitely mobile, which is the conservative side
/// for the limiter (its bound then switches off for this arm instead of trusting a made-up
/// mass). A chain without joints gives 0: nothing can move the point.
///
/// For several `w` at one configuration, [`MassFactor`] factors `M` once.
pub fn inverse_effective_mass(
    chain: &Chain,
    frames: &ChainFrames,
    w: &[f64],
    scratch: &mut [f64],
) -> Result<f64, DynamicsError> {
    check_chain(chain)?;
    check_frames(chain, frames)?;
    let n = chain.dof();
    check_len("w", n, w.len())?;
    check_finite("w", w)?;
    if scratch.len() < n * n + n {
        return Err(DynamicsError::Length {
            what: "scratch",
            expected: n * n + n,
            got: scratch.len(),
        });
    }
    if n == 0 {
        return Ok(0.0);
    }
    let (m, rest) = scratch.split_at_mut(n * n);
    let y = &mut rest[..n];
    fill_mass_matrix(chain, frames, n, m);
    if !cholesky_in_place(m, n) {
        return Ok(f64::INFINITY);
    }
    y.copy_from_slice(w);
    forward_substitute(m, n, y);
    Ok(y.iter().map(|v| v * v).sum())
}

/// A Cholesky factor of `M(q)` kept for several queries at one configuration: the guard asks
/// `wᵀ M⁻¹ w` for each pair in contact, and factoring once per sample costs one [`mass_matrix`]
/// instead of one per query. Built once per chain by [`MassFactor::new`]; nothing allocates
/// after that.
#[derive(Debug, Clone)]
pub struct MassFactor {
    /// Row-major `n × n`: `L` on and below the diagonal, `M` strictly above it.
    l: Vec<f64>,
    /// Solve scratch.
    y: Vec<f64>,
    n: usize,
    links: usize,
    positive_definite: bool,
}

impl MassFactor {
    /// Storage for `chain`'s factor; until [`MassFactor::factor`] succeeds it reports `M` as
    /// not positive definite.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            l: vec![0.0; n * n],
            y: vec![0.0; n],
            n,
            links: chain.links.len(),
            positive_definite: false,
        }
    }

    /// Builds and factors `M(q)` at `frames`. Returns whether `M` is positive definite (see
    /// [`inverse_effective_mass`] for when it is not).
    pub fn factor(&mut self, chain: &Chain, frames: &ChainFrames) -> Result<bool, DynamicsError> {
        check_chain(chain)?;
        check_frames(chain, frames)?;
        check_len("mass factor (joints)", chain.dof(), self.n)?;
        check_len("mass factor (links)", chain.links.len(), self.links)?;
        self.factor_unchecked(chain, frames);
        Ok(self.positive_definite)
    }

    fn factor_unchecked(&mut self, chain: &Chain, frames: &ChainFrames) {
        fill_mass_matrix(chain, frames, self.n, &mut self.l);
        // No joints: M is the empty matrix, trivially positive definite.
        self.positive_definite = self.n == 0 || cholesky_in_place(&mut self.l, self.n);
    }

    /// Whether the last [`MassFactor::factor`] found `M` positive definite.
    pub fn is_positive_definite(&self) -> bool {
        self.positive_definite
    }

    /// `wᵀ M⁻¹ w` at the factored configuration; `f64::INFINITY` if `M` is not positive
    /// definite, as [`inverse_effective_mass`].
    pub fn inverse_effective_mass(&mut self, w: &[f64]) -> Result<f64, DynamicsError> {
        check_len("w", self.n, w.len())?;
        check_finite("w", w)?;
        if !self.positive_definite {
            return Ok(f64::INFINITY);
        }
        self.y.copy_from_slice(w);
        forward_substitute(&self.l, self.n, &mut self.y);
        Ok(self.y.iter().map(|v| v * v).sum())
    }

    /// `b ← M⁻¹ b` at the factored configuration, or [`DynamicsError::NotPositiveDefinite`].
    pub fn solve(&self, b: &mut [f64]) -> Result<(), DynamicsError> {
        check_len("b", self.n, b.len())?;
        if !self.positive_definite {
            return Err(DynamicsError::NotPositiveDefinite);
        }
        forward_substitute(&self.l, self.n, b);
        back_substitute(&self.l, self.n, b);
        Ok(())
    }
}

/// Per-link quantities of the Newton–Euler recursion, all in the world frame.
#[derive(Debug, Clone)]
struct LinkState {
    /// Angular velocity.
    omega: Vec<Vec3>,
    /// Angular acceleration.
    alpha: Vec<Vec3>,
    /// Linear acceleration of the link frame origin (gravity folded in as a base acceleration).
    acc: Vec<Vec3>,
    /// Force on the link from its parent (its own net force, then its subtree's).
    force: Vec<Vec3>,
    /// Moment about the link frame origin, as `force`.
    moment: Vec<Vec3>,
}

/// Everything [`inverse_dynamics`] and [`forward_dynamics`] need, allocated once per chain so
/// that the calls themselves never allocate.
#[derive(Debug, Clone)]
pub struct DynamicsWorkspace {
    frames: ChainFrames,
    links: LinkState,
    factor: MassFactor,
    rhs: Vec<f64>,
    dof: usize,
}

impl DynamicsWorkspace {
    /// A workspace sized for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let l = chain.links.len();
        let n = chain.dof();
        Self {
            frames: ChainFrames::new(chain),
            links: LinkState {
                omega: vec![Vec3::zeros(); l],
                alpha: vec![Vec3::zeros(); l],
                acc: vec![Vec3::zeros(); l],
                force: vec![Vec3::zeros(); l],
                moment: vec![Vec3::zeros(); l],
            },
            factor: MassFactor::new(chain),
            rhs: vec![0.0; n],
            dof: n,
        }
    }

    /// The link frames of the last [`inverse_dynamics`] or [`forward_dynamics`] call (so a
    /// caller can reuse them, e.g. for [`mass_matrix`] or collision geometry).
    pub fn frames(&self) -> &ChainFrames {
        &self.frames
    }

    /// The factor of `M(q)` at the last [`forward_dynamics`] call's `q`, e.g. for effective
    /// masses at the state just integrated.
    pub fn mass_factor(&mut self) -> &mut MassFactor {
        &mut self.factor
    }

    fn check(&self, chain: &Chain) -> Result<(), DynamicsError> {
        check_len("workspace (joints)", chain.dof(), self.dof)?;
        check_len(
            "workspace (links)",
            chain.links.len(),
            self.links.omega.len(),
        )?;
        check_frames(chain, &self.frames)
    }
}

/// The Newton–Euler passes on frames already computed, with `ddq = None` meaning zero.
fn newton_euler(
    chain: &Chain,
    frames: &ChainFrames,
    s: &mut LinkState,
    dq: &[f64],
    ddq: Option<&[f64]>,
    gravity: &Vec3,
    tau: &mut [f64],
) {
    // Outward: velocities and accelerations, then each link's net force and moment about its
    // frame origin. Gravity enters as an upward acceleration of the base, which every link then
    // inherits.
    for (k, link) in chain.links.iter().enumerate() {
        let (w_p, al_p, acc_p, o_p) = match link.parent {
            Some(p) => (s.omega[p], s.alpha[p], s.acc[p], frames.pose[p].trans),
            // The base is fixed, so where it is does not matter: r below only meets its zero
            // rates.
            None => (Vec3::zeros(), Vec3::zeros(), -gravity, frames.pose[k].trans),
        };
        let pose = &frames.pose[k];
        let r = pose.trans - o_p;
        let mut w = w_p;
        let mut al = al_p;
        let mut acc = acc_p + al_p.cross(&r) + w_p.cross(&w_p.cross(&r));
        if let Some(m) = &link.motion {
            // The axis is fixed in the parent, which turns at w_p: its rate adds the ω_p × a u
            // terms (Coriolis for a slider).
            let a = frames.axis[k];
            let u = m.multiplier * dq[m.input];
            let ud = ddq.map_or(0.0, |d| m.multiplier * d[m.input]);
            match m.kind {
                JointKind::Revolute => {
                    w += a * u;
                    al += a * ud + w_p.cross(&(a * u));
                }
                JointKind::Prismatic => {
                    acc += w_p.cross(&(a * u)) * 2.0 + a * ud;
                }
            }
        }
        s.omega[k] = w;
        s.alpha[k] = al;
        s.acc[k] = acc;
        match &link.inertial {
            Some(i) => {
                let rho = pose.rot * i.com;
                let acc_c = acc + al.cross(&rho) + w.cross(&w.cross(&rho));
                let inertia = pose.rot * i.inertia * pose.rot.transpose();
                let f = acc_c * i.mass;
                s.force[k] = f;
                s.moment[k] = inertia * al + w.cross(&(inertia * w)) + rho.cross(&f);
            }
            None => {
                s.force[k] = Vec3::zeros();
                s.moment[k] = Vec3::zeros();
            }
        }
    }

    // Inward: children come after their parents, so by the time link k is reached its wrench
    // holds its whole subtree's.
    tau.fill(0.0);
    for (k, link) in chain.links.iter().enumerate().rev() {
        let (f, n) = (s.force[k], s.moment[k]);
        if let Some(m) = &link.motion {
            let a = frames.axis[k];
            let along = match m.kind {
                JointKind::Revolute => a.dot(&n),
                JointKind::Prismatic => a.dot(&f),
            };
            tau[m.input] += m.multiplier * along;
        }
        if let Some(p) = link.parent {
            let r = frames.pose[k].trans - frames.pose[p].trans;
            s.force[p] += f;
            s.moment[p] += n + r.cross(&f);
        }
    }
}

/// Inverse dynamics by recursive Newton–Euler: the joint torques (forces, for prismatic inputs)
/// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` into `tau`, for the chain's root at `base` and the world's
/// gravitational acceleration `gravity` (`(0, 0, −9.81)` for an upright cell; zero for
/// `M q̈ + C q̇` alone). `q`, `dq`, `ddq` and `tau` have length `chain.dof()`; `ws` must be
/// [`DynamicsWorkspace::new`]`(chain)`. Afterwards `ws.frames()` holds the link frames at `q`.
#[allow(clippy::too_many_arguments)]
pub fn inverse_dynamics(
    chain: &Chain,
    base: &Pose,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    gravity: &Vec3,
    tau: &mut [f64],
    ws: &mut DynamicsWorkspace,
) -> Result<(), DynamicsError> {
    check_chain(chain)?;
    ws.check(chain)?;
    let n = chain.dof();
    check_len("q", n, q.len())?;
    check_len("dq", n, dq.len())?;
    check_len("ddq", n, ddq.len())?;
    check_len("tau", n, tau.len())?;
    chain.forward_kinematics(base, q, &mut ws.frames);
    newton_euler(
        chain,
        &ws.frames,
        &mut ws.links,
        dq,
        Some(ddq),
        gravity,
        tau,
    );
    Ok(())
}

/// Forward dynamics: `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` into `ddq`, with the conventions of
/// [`inverse_dynamics`] (so `forward_dynamics(inverse_dynamics(q̈)) = q̈`).
///
/// `M` is factored by Cholesky in `ws`; if it is not positive definite (a joint that moves no
/// mass, a chain without inertia, or a non-finite state) the accelerations are undetermined and
/// the call returns [`DynamicsError::NotPositiveDefinite`], leaving `ddq` unspecified.
#[allow(clippy::too_many_arguments)]
pub fn forward_dynamics(
    chain: &Chain,
    base: &Pose,
    q: &[f64],
    dq: &[f64],
    tau: &[f64],
    gravity: &Vec3,
    ddq: &mut [f64],
    ws: &mut DynamicsWorkspace,
) -> Result<(), DynamicsError> {
    check_chain(chain)?;
    ws.check(chain)?;
    let n = chain.dof();
    check_len("q", n, q.len())?;
    check_len("dq", n, dq.len())?;
    check_len("tau", n, tau.len())?;
    check_len("ddq", n, ddq.len())?;
    chain.forward_kinematics(base, q, &mut ws.frames);
    newton_euler(
        chain,
        &ws.frames,
        &mut ws.links,
        dq,
        None,
        gravity,
        &mut ws.rhs,
    );
    for (b, t) in ws.rhs.iter_mut().zip(tau) {
        *b = t - *b;
    }
    ws.factor.factor_unchecked(chain, &ws.frames);
    ws.factor.solve(&mut ws.rhs)?;
    if !ws.rhs.iter().all(|v| v.is_finite()) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    ddq.copy_from_slice(&ws.rhs);
    Ok(())
}
