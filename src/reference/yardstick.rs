//! A solution's surface error against cached reference probes (`docs/VALIDATION.md`): the one
//! measurement every accuracy figure of the project (tests, examples, `hofcr chart`) makes.

use super::probe_data::ReferenceProbe;
use super::surface_error::{luminance, relative_surface_error};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::solution::{IrradianceMap, Probe, probe_irradiance};
use crate::visibility::ExactVisibility;

/// Reference irradiance at probes of one scene, with the nearest-point structure that finds
/// each probe's surface point in a solution's map.
pub struct Yardstick {
    nearest: ExactVisibility,
    probes: Vec<Probe>,
    truth: Vec<[f64; 3]>,
    /// The instance of each probe's nearest surface point.
    instances: Vec<Option<u32>>,
}

/// One instance's part of a map's error (the error decomposed by object).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstanceError {
    /// The instance (index into `Scene::instances`).
    pub instance: u32,
    /// Probes on it (∝ its area: the probes are uniform by area).
    pub probes: usize,
    /// Its share of Σ (Y_est − Y_ref)² over all probes: the shares sum to 1.
    pub squared_share: f64,
    /// √(mean over its probes of (Y_est − Y_ref)²) / its mean reference luminance.
    pub relative: f64,
    /// Σ Y_est / Σ Y_ref over its probes.
    pub mean_ratio: f64,
}

/// The bins of a probe normal's z (up = +z) that [`Yardstick::error_by_tilt`] splits by:
/// down, tilted down, sideways, tilted up, up, as half-open ranges [lo, hi).
pub const TILT_BINS: [(&str, f32, f32); 5] = [
    ("down", -1.01, -0.75),
    ("tilted down", -0.75, -0.25),
    ("sideways", -0.25, 0.25),
    ("tilted up", 0.25, 0.75),
    ("up", 0.75, 1.01),
];

/// One group's part of a map's error (by normal tilt: the group is the index into
/// [`TILT_BINS`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupError {
    /// The group.
    pub group: u32,
    /// Probes in it.
    pub probes: usize,
    /// Its share of Σ (Y_est − Y_ref)² over all probes.
    pub squared_share: f64,
    /// √(mean over its probes of (Y_est − Y_ref)²) / its mean reference luminance.
    pub relative: f64,
    /// Σ Y_est / Σ Y_ref over its probes.
    pub mean_ratio: f64,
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
        let nearest = ExactVisibility::build(scene, None)?;
        let mut counters = crate::visibility::RayCounters::default();
        let instances = reference
            .iter()
            .map(|p| {
                nearest
                    .nearest_point(p.probe.position, &mut counters)
                    .map(|n| n.instance)
            })
            .collect();
        Ok(Yardstick {
            nearest,
            probes: reference.iter().map(|p| p.probe).collect(),
            truth: reference.iter().map(|p| p.irradiance).collect(),
            instances,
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

    /// The irradiance `map` gives at each probe ([`IrradianceMap::irradiance`] about the
    /// probe's normal, `docs/CLI.md` `--probes`).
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

    /// The error of an estimate split by the instance each probe lies on, in instance order
    /// (instances without probes left out).
    pub fn error_by_instance(&self, estimate: &[[f64; 3]]) -> Result<Vec<InstanceError>> {
        Ok(self
            .error_by(estimate, |k| self.instances[k])?
            .into_iter()
            .map(|g| InstanceError {
                instance: g.group,
                probes: g.probes,
                squared_share: g.squared_share,
                relative: g.relative,
                mean_ratio: g.mean_ratio,
            })
            .collect())
    }

    /// The error of an estimate split by the tilt of each probe's normal ([`TILT_BINS`]; bins
    /// without probes left out): where a directional representation gains or loses.
    pub fn error_by_tilt(&self, estimate: &[[f64; 3]]) -> Result<Vec<GroupError>> {
        self.error_by(estimate, |k| {
            let z = self.probes[k].normal.z;
            TILT_BINS
                .iter()
                .position(|&(_, lo, hi)| z >= lo && z < hi)
                .map(|b| b as u32)
        })
    }

    /// The error split by `group(probe index)` (None: in the total only), in group order.
    fn error_by(
        &self,
        estimate: &[[f64; 3]],
        group: impl Fn(usize) -> Option<u32>,
    ) -> Result<Vec<GroupError>> {
        if estimate.len() != self.truth.len() {
            return Err(Error::Option(format!(
                "surface error: {} reference values against {} estimates",
                self.truth.len(),
                estimate.len()
            )));
        }
        // Per group: probes, Σ squared difference, Σ Y_ref, Σ Y_est.
        let mut sums: std::collections::BTreeMap<u32, (usize, f64, f64, f64)> = Default::default();
        let mut total = 0.0;
        for (k, (t, e)) in self.truth.iter().zip(estimate).enumerate() {
            let (yr, ye) = (luminance(t), luminance(e));
            total += (ye - yr).powi(2);
            if let Some(g) = group(k) {
                let s = sums.entry(g).or_default();
                *s = (s.0 + 1, s.1 + (ye - yr).powi(2), s.2 + yr, s.3 + ye);
            }
        }
        Ok(sums
            .into_iter()
            .map(|(group, (n, sq, yr, ye))| GroupError {
                group,
                probes: n,
                squared_share: if total > 0.0 { sq / total } else { 0.0 },
                relative: (sq / n as f64).sqrt() / (yr / n as f64),
                mean_ratio: ye / yr,
            })
            .collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solution::Probe;

    #[test]
    fn the_error_by_instance_sums_to_the_whole() {
        // Two plates: probes on both, an estimate wrong on one of them only.
        let scene = crate::mesh::load_scene("builtin:plates").unwrap();
        let probes = crate::reference::surface_probes(&scene, 200, 3);
        let reference: Vec<ReferenceProbe> = probes
            .iter()
            .map(|p| ReferenceProbe {
                probe: Probe {
                    position: p.position,
                    normal: p.normal,
                },
                irradiance: [1.0; 3],
                std_error: [0.0; 3],
            })
            .collect();
        let y = Yardstick::new(&scene, &reference).unwrap();
        let first = y.instances[0].unwrap();
        let estimate: Vec<[f64; 3]> = y
            .instances
            .iter()
            .map(|i| {
                if *i == Some(first) {
                    [1.5; 3]
                } else {
                    [1.0; 3]
                }
            })
            .collect();
        let parts = y.error_by_instance(&estimate).unwrap();
        assert_eq!(parts.iter().map(|p| p.probes).sum::<usize>(), 200);
        let share: f64 = parts.iter().map(|p| p.squared_share).sum();
        assert!((share - 1.0).abs() < 1e-12, "{share}");
        let wrong = parts.iter().find(|p| p.instance == first).unwrap();
        assert!((wrong.squared_share - 1.0).abs() < 1e-12);
        assert!((wrong.relative - 0.5).abs() < 1e-12 && (wrong.mean_ratio - 1.5).abs() < 1e-12);
        // The plates face up and down: the tilt split has those two bins, the same parts.
        let tilts = y.error_by_tilt(&estimate).unwrap();
        assert_eq!(tilts.len(), 2);
        assert_eq!(tilts.iter().map(|p| p.probes).sum::<usize>(), 200);
        let share: f64 = tilts.iter().map(|p| p.squared_share).sum();
        assert!((share - 1.0).abs() < 1e-12, "{share}");
        assert!(tilts.iter().all(|g| g.group == 0 || g.group == 4));
    }
}
