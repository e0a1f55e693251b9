//! [`VertexYardstick`]: a solution's error at the scene's own vertices — the numbers a user
//! who bakes vertex colours sees — against a per-vertex Monte Carlo reference
//! ([`MonteCarlo::vertex_estimate`], the estimator of `hofcr reference … --out F.csv`), on
//! every k-th used vertex row. Build one with [`cached_vertex_reference`]; measure a map
//! with [`VertexYardstick::error`] and [`VertexYardstick::error_by_block`].
//!
//! [`MonteCarlo::vertex_estimate`]: super::MonteCarlo::vertex_estimate
//! [`cached_vertex_reference`]: super::cached_vertex_reference

use super::surface_error::{luminance, relative_surface_error};
use super::yardstick::MapError;
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::solution::{IrradianceMap, VertexTable};

/// Reference vertex irradiance at sampled rows of a scene's [`VertexTable`].
pub struct VertexYardstick {
    table: VertexTable,
    rows: Vec<u32>,
    truth: Vec<[f64; 3]>,
    /// The reference's own standard error per row (luminance).
    std_error: Vec<f64>,
}

/// One output block's (one object's) part of a map's per-vertex error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockError {
    /// The block (index into `Scene::blocks`).
    pub block: u32,
    /// Sampled vertices in it.
    pub vertices: usize,
    /// √(mean of (Y_est − Y_ref)²) / mean Y_ref over its vertices, and Σ Y_est / Σ Y_ref.
    pub error: MapError,
}

/// Every `stride`-th used row of `table` (rows no face uses are skipped), in row order.
pub fn sampled_rows(table: &VertexTable, stride: usize) -> Vec<u32> {
    table
        .rows()
        .iter()
        .enumerate()
        .filter(|(_, r)| !r.is_unused())
        .step_by(stride.max(1))
        .map(|(i, _)| i as u32)
        .collect()
}

impl VertexYardstick {
    /// The yardstick of `scene` with reference irradiance `truth` (RGB, W/m²) and its
    /// luminance standard error `std_error` at `rows` of the scene's vertex table.
    pub fn new(
        scene: &Scene,
        rows: Vec<u32>,
        truth: Vec<[f64; 3]>,
        std_error: Vec<f64>,
    ) -> Result<VertexYardstick> {
        let table = VertexTable::new(scene);
        if rows.len() != truth.len() || rows.len() != std_error.len() || rows.is_empty() {
            return Err(Error::Option(format!(
                "vertex yardstick: {} rows against {} reference values",
                rows.len(),
                truth.len()
            )));
        }
        if let Some(&r) = rows.iter().find(|&&r| r as usize >= table.len()) {
            return Err(Error::Option(format!(
                "vertex yardstick: row {r} of a scene with {} vertex rows",
                table.len()
            )));
        }
        Ok(VertexYardstick {
            table,
            rows,
            truth,
            std_error,
        })
    }

    /// The sampled rows.
    pub fn rows(&self) -> &[u32] {
        &self.rows
    }

    /// The reference's RMS standard error over the mean reference luminance: the floor
    /// under any measured error (the measured error² ≈ the true error² + this²).
    pub fn reference_std_error(&self) -> f64 {
        let n = self.truth.len() as f64;
        let mean = self.truth.iter().map(luminance).sum::<f64>() / n;
        (self.std_error.iter().map(|s| s * s).sum::<f64>() / n).sqrt() / mean
    }

    /// The vertex irradiance `map` gives at the sampled rows
    /// ([`IrradianceMap::vertex_irradiance`], what the CSV's `irr_*` columns hold).
    pub fn estimate(&self, map: &IrradianceMap) -> Vec<[f64; 3]> {
        let all = map.vertex_irradiance(&self.table);
        self.rows
            .iter()
            .map(|&r| all[r as usize].0.map(f64::from))
            .collect()
    }

    /// The per-vertex error of `map`: RMS of the luminance difference over the mean
    /// reference luminance, and the mean ratio.
    pub fn error(&self, map: &IrradianceMap) -> Result<MapError> {
        self.error_of(&self.estimate(map))
    }

    /// The per-vertex error of an estimate from [`VertexYardstick::estimate`].
    pub fn error_of(&self, estimate: &[[f64; 3]]) -> Result<MapError> {
        error_of(&self.truth, estimate)
    }

    /// The per-vertex error of an estimate (from [`VertexYardstick::estimate`]) split by
    /// output block, in block order.
    pub fn error_by_block(&self, estimate: &[[f64; 3]]) -> Result<Vec<BlockError>> {
        if estimate.len() != self.truth.len() {
            return Err(Error::Option(format!(
                "vertex yardstick: {} reference values against {} estimates",
                self.truth.len(),
                estimate.len()
            )));
        }
        // Per block: its reference and estimated values.
        type Values = (Vec<[f64; 3]>, Vec<[f64; 3]>);
        let mut by: std::collections::BTreeMap<u32, Values> = Default::default();
        for ((&r, t), e) in self.rows.iter().zip(&self.truth).zip(estimate) {
            let block = self.table.rows()[r as usize].block;
            let (ts, es) = by.entry(block).or_default();
            ts.push(*t);
            es.push(*e);
        }
        by.into_iter()
            .filter(|(_, (t, _))| t.iter().map(luminance).sum::<f64>() > 0.0)
            .map(|(block, (t, e))| {
                Ok(BlockError {
                    block,
                    vertices: t.len(),
                    error: error_of(&t, &e)?,
                })
            })
            .collect()
    }
}

fn error_of(truth: &[[f64; 3]], estimate: &[[f64; 3]]) -> Result<MapError> {
    let relative = relative_surface_error(truth, estimate)?;
    let sum = |v: &[[f64; 3]]| v.iter().map(luminance).sum::<f64>();
    Ok(MapError {
        relative,
        mean_ratio: sum(estimate) / sum(truth),
    })
}
