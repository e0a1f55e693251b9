//! [`SceneTotals`]: the sums over every placed triangle that a solve needs (the oracle's
//! threshold, the convergence test's scales, the area floor), made once per prepared scene.

use crate::mesh::Scene;

/// The sums over every placed triangle a solve needs: each is a pass over the triangles
/// (30 ms for the largest object power at 1M triangles), so a [`PreparedScene`](super::PreparedScene) makes them
/// once and its solves do not follow the input size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneTotals {
    /// [`largest_object_power`] (W).
    pub largest_object_power: f64,
    /// [`largest_emittance`] (W/m²).
    pub largest_emittance: f64,
    /// The emitted power, the largest channel (W).
    pub emitted_power: f64,
    /// The placed triangles' area (m²).
    pub total_area: f64,
}

impl SceneTotals {
    /// The totals of `scene`.
    pub fn of(scene: &Scene) -> SceneTotals {
        SceneTotals {
            largest_object_power: largest_object_power(scene),
            largest_emittance: largest_emittance(scene),
            emitted_power: scene.emitted_power().into_iter().fold(0.0, f64::max),
            total_area: scene.total_area(),
        }
    }
}

/// The largest power ∫ e dA an instance emits (W, the largest channel).
pub fn largest_object_power(scene: &Scene) -> f64 {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = &scene.model_of(inst).mesh;
            let mut p = [0.0f64; 3];
            for t in 0..mesh.triangle_count() {
                let e = scene.material(inst, t).emittance;
                let a = scene.world_area_vector(inst, t).length();
                for (pc, ec) in p.iter_mut().zip(e.0) {
                    *pc += a * f64::from(ec);
                }
            }
            p.into_iter().fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The largest emittance of any placed triangle (W/m², the largest channel).
pub fn largest_emittance(scene: &Scene) -> f64 {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = &scene.model_of(inst).mesh;
            (0..mesh.triangle_count())
                .map(|t| f64::from(scene.material(inst, t).emittance.max_channel()))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}
