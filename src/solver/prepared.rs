//! [`PreparedScene`]: a scene made ready for solves — the cluster hierarchy of every model
//! and a visibility structure, built once — and the one front door to every solver,
//! [`PreparedScene::run`].
//!
//! ```no_run
//! # fn main() -> hofcr::Result<()> {
//! use hofcr::basis::BasisPair;
//! use hofcr::cluster::ClusterWeights;
//! use hofcr::solver::{PreparedScene, SolveOptions, SolverKind};
//! let scene = hofcr::mesh::load_scene("builtin:cornell")?;
//! let options = SolveOptions::default();
//! let prepared = PreparedScene::new(&scene, &options, &ClusterWeights::default(), &mut |_, _| {})?;
//! for solver in [SolverKind::Shoot, SolverKind::Gather] {
//!     let o = SolveOptions { solver, ..options.clone() };
//!     let solved = prepared.run(BasisPair::ConstantLinear, &o, None, &mut |r| println!("{r:?}"))?;
//!     println!("{} leaves", solved.stats.leaf_elements);
//! }
//! # Ok(()) }
//! ```

use super::dense::solve_dense;
use super::driver::{IterationReport, SolveArgs, solve};
use super::element::ElementMemory;
use super::leaf_table::LeafTable;
use super::options::{
    EmitterVariation, SelfTransfer, SolveOptions, SolverKind, UnfilledNear, VisibilityKind,
};
use super::stats::SolveStats;
use super::totals::SceneTotals;
use crate::basis::{Basis, BasisPair, PairVisitor, SubBasis};
use crate::cluster::{
    ClusterHierarchy, ClusterStats, ClusterWeights, PrebuiltHierarchy, build_scene,
    check_clustering_memory,
};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::oracle::{BfaOracle, Oracle};
use crate::visibility::{ExactVisibility, MultiresVisibility, Visibility, cluster_self_transfer};
use std::sync::OnceLock;
use std::time::Instant;

/// What a solve returns: the solved leaves (make an
/// [`IrradianceMap`](crate::solution::IrradianceMap) of them to query or write them), the
/// statistics, the element memory and the report of every iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// The leaf elements with their irradiance coefficients, and the face → leaf table.
    pub leaves: LeafTable,
    /// The statistics (the stats JSON of the command-line contract).
    pub stats: SolveStats,
    /// The element hierarchy's bytes, formula and rest (zero for the dense solver).
    pub memory: ElementMemory,
    /// The reports of every iteration (none for the dense solver).
    pub iterations: Vec<IterationReport>,
}

/// How a visibility structure keys the faces it can exclude from a query.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaceKeys {
    /// By [`face_keys`]: a face's position in its hierarchy's depth-first order, so a
    /// cluster's faces are one key range (what the hierarchical solvers need).
    Hierarchy,
    /// By mesh face index (what the dense solver's one-triangle exclusions use).
    Mesh,
}

/// The visibility keys the hierarchical solvers need: for each model, mesh face → its
/// position in the hierarchy's depth-first face order, so that a cluster's faces are one key
/// range (pass to [`ExactVisibility::build`] or [`MultiresVisibility::new`]).
pub fn face_keys(hierarchies: &[&ClusterHierarchy]) -> Vec<Vec<u32>> {
    hierarchies
        .iter()
        .map(|h| {
            let mut keys = vec![0u32; h.triangle_count()];
            for (pos, &f) in h.faces().iter().enumerate() {
                keys[f as usize] = pos as u32;
            }
            keys
        })
        .collect()
}

/// A scene made ready for solves (see the module documentation). Build it once and solve
/// it for several basis pairs, solvers or options with [`PreparedScene::run`].
pub struct PreparedScene<'s> {
    scene: &'s Scene,
    hierarchies: Vec<ClusterHierarchy>,
    visibility: Box<dyn Visibility>,
    keys: FaceKeys,
    /// The kind and κ of the visibility, for the dense solver's own structure.
    visibility_kind: VisibilityKind,
    kappa: f64,
    /// Bytes of the visibility structure beyond the hierarchies.
    visibility_bytes: usize,
    cluster_stats: ClusterStats,
    totals: SceneTotals,
    seconds: f64,
    /// Per model, F_CC per cluster by rays: made by the first solve that asks for it.
    self_transfer: OnceLock<Vec<Vec<f32>>>,
}

/// Rays per face of the self-transfer estimate ([`cluster_self_transfer`]).
pub const SELF_TRANSFER_RAYS: u32 = 4;

impl<'s> PreparedScene<'s> {
    /// Builds the hierarchies (reporting `cluster_progress(done, total)` in triangles) and
    /// the visibility structure of `options.visibility` with `options.kappa`, keyed by
    /// [`face_keys`].
    pub fn new(
        scene: &'s Scene,
        options: &SolveOptions,
        weights: &ClusterWeights,
        cluster_progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self> {
        Self::with_prebuilt(scene, &[], options, weights, cluster_progress)
    }

    /// [`PreparedScene::new`], reusing the hierarchies of `prebuilt` (per model, as
    /// [`crate::model::LoadedScene::prebuilt`] has them) where they were built with
    /// `weights`.
    pub fn with_prebuilt(
        scene: &'s Scene,
        prebuilt: &[Option<PrebuiltHierarchy>],
        options: &SolveOptions,
        weights: &ClusterWeights,
        cluster_progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self> {
        let start = Instant::now();
        check_clustering_memory(scene, prebuilt)?;
        let (hierarchies, cluster_stats) = build_scene(scene, prebuilt, weights, cluster_progress)?;
        let keys = face_keys(&hierarchies.iter().collect::<Vec<_>>());
        let (visibility, visibility_bytes): (Box<dyn Visibility>, usize) = match options.visibility
        {
            VisibilityKind::Exact => {
                let v = ExactVisibility::build(scene, Some(&keys))?;
                let bytes = v.bytes();
                (Box::new(v), bytes)
            }
            VisibilityKind::Multires => {
                let v = MultiresVisibility::new(
                    scene,
                    hierarchies.clone(),
                    Some(&keys),
                    options.kappa as f32,
                )?;
                // It holds its own copy of the hierarchies, counted once in model_bytes.
                let bytes = v.bytes().saturating_sub(cluster_stats.model_bytes);
                (Box::new(v), bytes)
            }
        };
        Ok(PreparedScene {
            scene,
            hierarchies,
            visibility,
            keys: FaceKeys::Hierarchy,
            visibility_kind: options.visibility,
            kappa: options.kappa,
            visibility_bytes,
            cluster_stats,
            totals: SceneTotals::of(scene),
            seconds: start.elapsed().as_secs_f64(),
            self_transfer: OnceLock::new(),
        })
    }

    /// A scene prepared with hierarchies and a visibility structure the caller built
    /// (`visibility` keyed as `keys` says; its bytes are not counted in the statistics'
    /// `model_bytes`). The hierarchical solvers need one hierarchy per model and
    /// [`FaceKeys::Hierarchy`]; the dense solver needs no hierarchy and uses a
    /// [`FaceKeys::Mesh`] structure as it is (given the other kind, it builds its own exact
    /// one).
    pub fn from_parts(
        scene: &'s Scene,
        hierarchies: Vec<ClusterHierarchy>,
        visibility: Box<dyn Visibility>,
        keys: FaceKeys,
    ) -> Result<Self> {
        let dense_only = keys == FaceKeys::Mesh && hierarchies.is_empty();
        if hierarchies.len() != scene.models.len() && !dense_only {
            return Err(Error::Option(format!(
                "{} cluster hierarchies for {} models",
                hierarchies.len(),
                scene.models.len()
            )));
        }
        let model_bytes: usize = hierarchies.iter().map(ClusterHierarchy::model_bytes).sum();
        let triangles: usize = hierarchies
            .iter()
            .map(ClusterHierarchy::triangle_count)
            .sum();
        let cluster_stats = ClusterStats {
            triangles,
            clusters: hierarchies.iter().map(ClusterHierarchy::len).sum(),
            depth: hierarchies
                .iter()
                .map(ClusterHierarchy::depth)
                .max()
                .unwrap_or(0),
            seconds: 0.0,
            model_bytes,
            bytes_per_triangle: model_bytes as f64 / triangles.max(1) as f64,
        };
        Ok(PreparedScene {
            scene,
            hierarchies,
            visibility,
            keys,
            visibility_kind: VisibilityKind::Exact,
            kappa: 1.0,
            visibility_bytes: 0,
            cluster_stats,
            totals: SceneTotals::of(scene),
            seconds: 0.0,
            self_transfer: OnceLock::new(),
        })
    }

    /// Solves the scene for `pair` with the solver of `options.solver`: hierarchical
    /// shooting or gathering with `oracle` (None: the report's [`BfaOracle`], threshold
    /// `link_error` × the largest power an object emits), calling `on_iteration` after every
    /// iteration; or the dense Galerkin ground truth (which takes no oracle). The statistics
    /// include the preparation's seconds and the visibility structure's bytes in
    /// `model_bytes`. (`options.visibility` and `options.kappa` were fixed at preparation.)
    pub fn run(
        &self,
        pair: BasisPair,
        options: &SolveOptions,
        oracle: Option<&dyn Oracle>,
        on_iteration: &mut dyn FnMut(&IterationReport),
    ) -> Result<Solved> {
        if options.solver == SolverKind::Dense {
            if oracle.is_some() {
                return Err(Error::Option(
                    "the dense solver refines nothing: it takes no oracle".into(),
                ));
            }
            return self.run_dense(pair, options);
        }
        if self.keys != FaceKeys::Hierarchy {
            return Err(Error::Option(
                "the hierarchical solvers need a visibility structure keyed by face_keys".into(),
            ));
        }
        let report = BfaOracle {
            threshold: options.link_error * self.totals.largest_object_power,
            report_self_bound: options.self_transfer == SelfTransfer::Upper,
            emitter_variation: options.emitter_variation == EmitterVariation::On,
            refine_unfilled_near: options.unfilled_near == UnfilledNear::Refine,
        };
        struct Visit<'a, 'b> {
            args: SolveArgs<'a>,
            oracle: &'a dyn Oracle,
            on_iteration: &'b mut dyn FnMut(&IterationReport),
        }
        impl PairVisitor for Visit<'_, '_> {
            type Output = Result<Solved>;
            fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output {
                solve::<R, E>(self.args, self.oracle, self.on_iteration)
            }
        }
        let hierarchies = self.hierarchies();
        let (self_transfer, self_transfer_seconds) = match options.self_transfer {
            SelfTransfer::Rays => self.self_transfer_tables()?,
            _ => (&[][..], 0.0),
        };
        let mut solved = pair.dispatch(Visit {
            args: SolveArgs {
                scene: self.scene,
                hierarchies: &hierarchies,
                pair,
                options,
                visibility: self.visibility(),
                totals: &self.totals,
                self_transfer,
            },
            oracle: oracle.unwrap_or(&report),
            on_iteration,
        })?;
        solved.stats.preprocess_seconds += self.seconds + self_transfer_seconds;
        solved.stats.model_bytes += self.visibility_bytes as u64;
        Ok(solved)
    }

    /// The per-model F_CC tables by rays, made on the first call (with the seconds that
    /// took; 0 afterwards).
    fn self_transfer_tables(&self) -> Result<(&[Vec<f32>], f64)> {
        if let Some(t) = self.self_transfer.get() {
            return Ok((t, 0.0));
        }
        let start = Instant::now();
        let tables = self
            .hierarchies
            .iter()
            .map(|h| cluster_self_transfer(h, SELF_TRANSFER_RAYS))
            .collect::<Result<Vec<_>>>()?;
        let seconds = start.elapsed().as_secs_f64();
        let t = self.self_transfer.get_or_init(|| tables);
        Ok((t, seconds))
    }

    /// The dense solver, on a visibility structure keyed by mesh face: the prepared one
    /// when it is, else one of the prepared kind built for this solve.
    fn run_dense(&self, pair: BasisPair, options: &SolveOptions) -> Result<Solved> {
        options.validate()?;
        if self.keys == FaceKeys::Mesh {
            return solve_dense(self.scene, pair, options, self.visibility());
        }
        let t = Instant::now();
        let (own, bytes): (Box<dyn Visibility>, usize) = match self.visibility_kind {
            VisibilityKind::Multires => {
                let v = MultiresVisibility::new(
                    self.scene,
                    self.hierarchies.clone(),
                    None,
                    self.kappa as f32,
                )?;
                let bytes = v.bytes();
                (Box::new(v), bytes)
            }
            VisibilityKind::Exact => {
                let v = ExactVisibility::build(self.scene, None)?;
                let bytes = v.bytes();
                (Box::new(v), bytes)
            }
        };
        let build_seconds = t.elapsed().as_secs_f64();
        let mut solved = solve_dense(self.scene, pair, options, own.as_ref())?;
        solved.stats.preprocess_seconds += build_seconds;
        solved.stats.model_bytes += bytes as u64;
        Ok(solved)
    }

    /// The scene's sums its solves use (made once, here).
    pub fn totals(&self) -> &SceneTotals {
        &self.totals
    }

    /// The statistics of the cluster build.
    pub fn cluster_stats(&self) -> &ClusterStats {
        &self.cluster_stats
    }

    /// Seconds spent preparing (hierarchies and visibility).
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// One hierarchy per model.
    pub fn hierarchies(&self) -> Vec<&ClusterHierarchy> {
        self.hierarchies.iter().collect()
    }

    /// The visibility structure the solves use.
    pub fn visibility(&self) -> &dyn Visibility {
        self.visibility.as_ref()
    }

    /// Bytes of the visibility structure beyond the hierarchies (added to `model_bytes`).
    pub fn visibility_bytes(&self) -> usize {
        self.visibility_bytes
    }

    /// The scene prepared.
    pub fn scene(&self) -> &'s Scene {
        self.scene
    }
}
