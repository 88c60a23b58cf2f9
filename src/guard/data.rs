//! The per-instance workspace: everything the step writes. Allocated once from a [`Model`];
//! the step reuses it in place.

use super::impedance::ImpedanceState;
use super::model::Model;
use crate::geometry::primitives::Coarse;
use crate::robot::puma560::Frames;
use crate::Vec3;

/// Scratch and state of one guard instance. Only [`ImpedanceState`] carries over between
/// samples; everything else is recomputed each step (so restoring the impedance state restores
/// the instance exactly).
#[derive(Debug, Clone)]
pub struct Data {
    /// World frames 0..=6 of both arms, from the last step.
    pub frames: [Frames; 2],
    /// World-frame coarse models, `coarse[arm][body]`.
    pub(crate) coarse: [Vec<Coarse>; 2],
    /// World-frame polytope vertices, `vertices[arm][body][vertex]`; valid where `fresh` is set.
    pub(crate) vertices: [Vec<Vec<Vec3>>; 2],
    /// Whether `vertices[arm][body]` was transformed for the current configuration.
    pub(crate) fresh: [Vec<bool>; 2],
    /// Pair order of the coarse stage: (lower bound, pair index).
    pub(crate) order: Vec<(f64, u32)>,
    /// Per pair, the vector between the closest points of the two principal axes: where GJK
    /// starts (recomputed every sample, so not state).
    pub(crate) toward: Vec<Vec3>,
    /// Per pair, the exact distance found by the last fine stage (`INFINITY` where no GJK ran),
    /// and the witness points: the pairs the step blends.
    pub(crate) pair_distance: Vec<f64>,
    pub(crate) pair_points: Vec<(Vec3, Vec3)>,
    /// The impedance law's memory.
    pub impedance: ImpedanceState,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let bodies = model.bodies();
        let verts = || {
            bodies
                .iter()
                .map(|b| vec![Vec3::zeros(); b.vertices.len()])
                .collect::<Vec<_>>()
        };
        let coarse = || bodies.iter().map(|b| b.coarse).collect::<Vec<_>>();
        Self {
            frames: [Frames::default(); 2],
            coarse: [coarse(), coarse()],
            vertices: [verts(), verts()],
            fresh: [vec![false; bodies.len()], vec![false; bodies.len()]],
            order: vec![(0.0, 0); model.pair_count()],
            toward: vec![Vec3::zeros(); model.pair_count()],
            pair_distance: vec![f64::INFINITY; model.pair_count()],
            pair_points: vec![(Vec3::zeros(), Vec3::zeros()); model.pair_count()],
            impedance: ImpedanceState::default(),
        }
    }

    /// Clears the state kept between samples (the `f̈` filter), as after construction.
    pub fn reset(&mut self) {
        self.impedance = ImpedanceState::default();
    }

    /// World-frame vertices of `arm`'s body `body` for the last configuration, transforming
    /// them first if the last distance query did not need them.
    pub fn world_vertices(&mut self, model: &Model, arm: usize, body: usize) -> &[Vec3] {
        self.ensure_vertices(model, arm, body);
        &self.vertices[arm][body]
    }

    /// World-frame coarse model of `arm`'s body `body` for the last configuration.
    pub fn world_coarse(&self, arm: usize, body: usize) -> &Coarse {
        &self.coarse[arm][body]
    }

    pub(crate) fn ensure_vertices(&mut self, model: &Model, arm: usize, body: usize) {
        if self.fresh[arm][body] {
            return;
        }
        let b = &model.bodies()[body];
        let (r, o) = (
            self.frames[arm].rot[b.frame],
            self.frames[arm].origin[b.frame],
        );
        for (w, v) in self.vertices[arm][body].iter_mut().zip(&b.vertices) {
            *w = r * v + o;
        }
        self.fresh[arm][body] = true;
    }
}
