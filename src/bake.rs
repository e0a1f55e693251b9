//! The bake pipeline that `hofcr bake` and the Python package (`python/`) share: the solve
//! of a loaded scene into its irradiance map and statistics ([`solve_scene`]), the vertex
//! values the outputs write ([`VertexValues`]) and the statistics file's layout
//! ([`BakeStats`], the `--stats` JSON of `docs/CLI.md`). Progress and logging are the
//! caller's, through the callbacks.

use crate::basis::BasisPair;
use crate::cluster::{ClusterWeights, PrebuiltHierarchy};
use crate::error::Result;
use crate::final_gather::GatherStats;
use crate::mesh::{Rgb, Scene};
use crate::sampling::PointEstimate;
use crate::solution::{ExtraColumns, IrradianceMap, STANDARD_ERROR_COLUMNS, VertexTable};
use crate::solver::{IterationReport, PreparedScene, SolveOptions, SolveStats};
use serde::Serialize;

/// Prepares `scene` (cluster hierarchies, reusing `prebuilt`, and visibility), calling
/// `on_clusters(done, total)` in triangles, then runs `options.solver` for `pair` with the
/// report's oracle, calling `on_iteration` after every iteration (for gathering, a sweep).
/// Returns the irradiance map and the solve's statistics (`peak_heap_bytes` is the
/// caller's to fill, from its allocator).
pub fn solve_scene(
    scene: &Scene,
    prebuilt: &[Option<PrebuiltHierarchy>],
    pair: BasisPair,
    options: &SolveOptions,
    weights: &ClusterWeights,
    on_clusters: &mut dyn FnMut(usize, usize),
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<(IrradianceMap, SolveStats)> {
    let prepared = PreparedScene::with_prebuilt(scene, prebuilt, options, weights, on_clusters)?;
    let result = prepared.run(pair, options, None, on_iteration)?;
    Ok((IrradianceMap::from(result.leaves), result.stats))
}

/// The per-vertex irradiance the outputs write, from the map or gathered (with its
/// standard error, the CSV's `irr_se_*` columns).
pub struct VertexValues {
    /// Irradiance per row.
    pub irradiance: Vec<Rgb>,
    /// The standard error per row, when gathered.
    pub std_error: Option<Vec<Rgb>>,
}

impl VertexValues {
    /// The map's vertex irradiance.
    pub fn from_map(map: &IrradianceMap, table: &VertexTable) -> VertexValues {
        VertexValues {
            irradiance: map.vertex_irradiance(table),
            std_error: None,
        }
    }

    /// Gathered estimates.
    pub fn gathered(est: &[PointEstimate]) -> VertexValues {
        VertexValues {
            irradiance: est.iter().map(PointEstimate::irradiance_rgb).collect(),
            std_error: Some(est.iter().map(PointEstimate::std_error_rgb).collect()),
        }
    }

    /// The standard-error columns, when gathered.
    pub fn columns(&self) -> Option<ExtraColumns<'_>> {
        self.std_error.as_ref().map(|v| ExtraColumns {
            names: STANDARD_ERROR_COLUMNS,
            values: v,
        })
    }
}

/// The stats file of `bake`: the solve's keys, and the final gather's under
/// `final_gather` when one ran (`docs/CLI.md`).
#[derive(Serialize)]
pub struct BakeStats<'a> {
    /// The solve's statistics.
    #[serde(flatten)]
    pub solve: &'a SolveStats,
    /// The final gather's, when one ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_gather: Option<GatherReport<'a>>,
}

/// The `final_gather` object: the output points' gather, and the image's under `image`
/// when one was drawn.
#[derive(Serialize)]
pub struct GatherReport<'a> {
    /// The output points' gather.
    #[serde(flatten)]
    pub vertices: &'a GatherStats,
    /// The image's gather, when an image was gathered.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub image: Option<&'a crate::display::ImageGatherStats>,
}
