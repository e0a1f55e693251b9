//! A solution's surface error against cached reference probes (DESIGN §6): the one
//! measurement every accuracy figure of the project (tests, examples, `hofcr chart`) makes.

use super::probe_data::ReferenceProbe;
use super::surface_error::{luminance, relative_surface_error};
use crate::display::{IrradianceMap, Probe, probe_irradiance};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::visibility::ExactVisibility;

/// Reference irradiance at probes of one scene, with the nearest-point structure that finds
/// each probe's surface point in a solution's map.
pub struct Yardstick {
    nearest: ExactVisibility,
    probes: Vec<Probe>,
    truth: Vec<[f64; 3]>,
}

/// How far a map is from the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapError {
    /// The area-weighted surface L2 error of the luminance relative to the mean reference
    /// luminance ([`relative_surface_error`]).
    pub relative: f64,
    /// Σ luminance(estimate) / Σ luminance(reference): below 1 the solution lost light.
    pub mean_ratio: f64,
}

impl Yardstick {
    /// The yardstick of `scene` at `reference` (probes of that scene, e.g. read by
    /// [`read_reference_probes`](super::read_reference_probes)).
    pub fn new(scene: &Scene, reference: &[ReferenceProbe]) -> Result<Yardstick> {
        if reference.is_empty() {
            return Err(Error::Option("the reference holds no probes".into()));
        }
        Ok(Yardstick {
            nearest: ExactVisibility::build(scene, None)?,
            probes: reference.iter().map(|p| p.probe).collect(),
            truth: reference.iter().map(|p| p.irradiance).collect(),
        })
    }

    /// The probes measured at.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }

    /// The reference irradiance at each probe (W/m², RGB).
    pub fn truth(&self) -> &[[f64; 3]] {
        &self.truth
    }

    /// The irradiance `map` gives at each probe (max(0, n_probe · E), DESIGN §4 `--probes`).
    pub fn estimate(&self, map: &IrradianceMap) -> Vec<[f64; 3]> {
        probe_irradiance(map, &self.nearest, &self.probes)
            .into_iter()
            .map(|c| c.0.map(f64::from))
            .collect()
    }

    /// The error of `map` at the probes.
    pub fn error(&self, map: &IrradianceMap) -> Result<MapError> {
        self.error_of(&self.estimate(map))
    }

    /// The error of any per-probe estimate (another Monte Carlo run, say), in probe order.
    pub fn error_of(&self, estimate: &[[f64; 3]]) -> Result<MapError> {
        let relative = relative_surface_error(&self.truth, estimate)?;
        let sum = |v: &[[f64; 3]]| v.iter().map(luminance).sum::<f64>();
        Ok(MapError {
            relative,
            mean_ratio: sum(estimate) / sum(&self.truth),
        })
    }
}
