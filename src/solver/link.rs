//! What the hierarchical solvers share (DESIGN §3 "Galerkin coupling", "Oracle",
//! "Shooting", "Gathering"): the coupling of one link and the oracle's verdict on it
//! ([`Linker`]), the conservative facing test of a pair ([`mutually_facing`]), the leaf
//! update b = (1 − F_ii) ρ n·E of (3.11) with its clamp ([`Reflector`]), the integer tallies
//! of a task ([`Tally`]) and the per-task scratch ([`Scratch`]).
//!
//! The shooting solver applies these to unshot quantities (ΔB, ΔE), the gathering solver to
//! totals (B, E); the computations are the same.

use super::elements::{ElementData, ElementGeometry, TreeContext};
use super::options::{ClusterNormal, EmitterEstimate, SelfTransfer, SolveOptions};
use crate::basis::{Basis, RgbVector, SubBasis};
use crate::mesh::Rgb;
use crate::oracle::{
    AreaBounds, ControlPoints, Link, LinkSide, Oracle, Verdict, self_transfer_bounds,
};
use crate::transport::{InnerIntegral, NearField, coupling_observed};
use crate::visibility::{Exclusion, RayCounters, Visibility};
use glam::{DVec3, Vec3};

/// The iteration cap when `--max-iterations` is not given (shooting iterations and
/// gathering sweeps alike).
pub const DEFAULT_MAX_ITERATIONS: u32 = 100;

/// Fewest cubature points per axis of a link: one node per element would make the bounds
/// at the control point coincide with the computed value, so the oracle could never see an
/// error.
pub const MIN_LINK_ORDER: usize = 2;

/// The near-field treatment of the hierarchical solvers' couplings: no receiver or emitter
/// sub-cells (the constant term of a planar emitter is still Lambert's exact integral).
/// Measured on `builtin:cornell` at link error 1e-4, exact visibility, against the cached
/// Monte Carlo probes, while tuning (before the oracle's closest-point and corner terms and
/// the planar-cluster patches; the ranking held): (receiver, emitter) splits (2, 1) 10.3% surface error in 124 s for
/// linear/quadratic, (1, 0) 12.1% in 6.8 s, (0, 0) 12.3% in 2.1 s; constant/linear 14.3%,
/// 17.9%, 18.9% in 18.7, 1.5, 0.3 s. The hierarchy refines near pairs itself, so the
/// sub-cells buy little accuracy for their cost; a finer link error buys more (the same
/// scene at 1e-5 with (0, 0): 6.7% in 7.5 s).
pub const SHOOTING_NEAR_FIELD: NearField = NearField {
    receiver_splits: 0,
    emitter_splits: 0,
};

/// The work one task counted; integers, so the sum is the same in any order.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tally {
    pub(crate) links: u64,
    pub(crate) counters: RayCounters,
    pub(crate) clamps: u64,
    pub(crate) floor_accepts: u64,
    pub(crate) budget_reached: bool,
}

impl Tally {
    pub(crate) fn add(&mut self, other: &Tally) {
        self.links += other.links;
        self.counters.merge(&other.counters);
        self.clamps += other.clamps;
        self.floor_accepts += other.floor_accepts;
        self.budget_reached |= other.budget_reached;
    }
}

/// The per-task scratch of the coupling: the matrix K (row-major α·N_b + β) and the
/// oracle's control points.
pub(crate) struct Scratch {
    pub(crate) points: ControlPoints,
    pub(crate) k: Vec<DVec3>,
}

impl Scratch {
    /// Scratch for the pair (R, E): N_e × N_b coupling vectors.
    pub(crate) fn new<R: SubBasis<E>, E: Basis>() -> Self {
        let placeholder = AreaBounds::Planar {
            area: 0.0,
            normal: DVec3::Z,
        };
        Scratch {
            points: ControlPoints::new(placeholder, placeholder),
            k: vec![DVec3::ZERO; E::N * R::N],
        }
    }
}

/// True when light can pass from `emitter` to `receiver`: each faces the other
/// (conservative, DESIGN §3 "Facing test").
pub(crate) fn mutually_facing(emitter: &ElementGeometry, receiver: &ElementGeometry) -> bool {
    emitter.faces(receiver) && receiver.faces(emitter)
}

/// What a link computation reads, shared by the tasks of a solve.
pub(crate) struct Linker<'a, 's, E: Basis> {
    pub(crate) ctx: &'a TreeContext<'s, E>,
    pub(crate) oracle: &'a dyn Oracle,
    pub(crate) visibility: &'a dyn Visibility,
    pub(crate) options: &'a SolveOptions,
    /// Cubature points per axis: max(E's order, [`MIN_LINK_ORDER`]).
    pub(crate) order: usize,
    pub(crate) near_field: NearField,
    /// The area floor (m²): `--min-area` × the scene's area.
    pub(crate) min_area: f64,
}

impl<E: Basis> Linker<'_, '_, E> {
    /// Whether an element's floors (minimum area, sub-face depth) allow splitting it.
    pub(crate) fn floors_allow<R: SubBasis<E>>(&self, data: &ElementData<R, E>) -> bool {
        data.can_split(self.options.max_depth) && data.area() > self.min_area
    }

    /// A_i n_i with the cluster normal of (3.11) (Σ A_k n_k itself for `sum`, unrounded).
    pub(crate) fn area_normal(&self, gi: &ElementGeometry) -> DVec3 {
        match self.options.cluster_normal {
            ClusterNormal::Sum => gi.area_normal,
            ClusterNormal::Unit => gi.cluster_normal(ClusterNormal::Unit) * gi.area,
        }
    }

    /// Computes the coupling K_{iα;jβ} (3.9) of receiver `gi` and emitter `gj` into
    /// `scratch.k`, filling the oracle's control points, and counts the link.
    pub(crate) fn couple<R: SubBasis<E>>(
        &self,
        gi: &ElementGeometry,
        gj: &ElementGeometry,
        scratch: &mut Scratch,
        tally: &mut Tally,
    ) {
        let mean = self.options.emitter_estimate == EmitterEstimate::Mean;
        let estimate = |b: AreaBounds| {
            move |w: DVec3| {
                if mean {
                    0.5 * (b.lower(w) + b.upper(w))
                } else {
                    b.estimate(w)
                }
            }
        };
        let (est_i, est_j) = (estimate(gi.bounds), estimate(gj.bounds));
        let (patch_i, patch_j) = (gi.patch(&est_i), gj.patch(&est_j));
        let exclude = Exclusion::two(gi.exclusion.clone(), gj.exclusion.clone());
        let inner = InnerIntegral::<R>::with_near_field(
            &patch_j,
            self.order,
            self.visibility,
            &exclude,
            self.near_field,
        );
        scratch.points.reset(gi.bounds, gj.bounds, gj.shape);
        coupling_observed::<R, E>(
            &patch_i,
            &inner,
            self.order,
            &mut tally.counters,
            &mut scratch.k,
            &mut scratch.points,
        );
        tally.links += 1;
    }

    /// The oracle's verdict on the link whose coupling [`Linker::couple`] left in
    /// `scratch`, with B_j0 = `emitter_radiosity` (ΔB_j0 while shooting, B_j0 while
    /// gathering); counts an acceptance at a floor.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn decide<R: SubBasis<E>>(
        &self,
        gi: &ElementGeometry,
        gj: &ElementGeometry,
        emitter_radiosity: Rgb,
        receiver_refinable: bool,
        emitter_refinable: bool,
        scratch: &Scratch,
        tally: &mut Tally,
    ) -> Verdict {
        let verdict = self.oracle.link(&Link {
            receiver: LinkSide {
                bounds: gi.bounds,
                area: gi.area,
                refinable: receiver_refinable,
            },
            emitter: LinkSide {
                bounds: gj.bounds,
                area: gj.area,
                refinable: emitter_refinable,
            },
            direction: (gj.centre - gi.centre).try_normalize().unwrap_or(DVec3::Z),
            points: &scratch.points,
            coupling: &scratch.k,
            radiosity_count: R::N,
            receiver_area_normal: self.area_normal(gi),
            emitter_radiosity,
            receiver_reflectance_max: gi.reflectance_max,
        });
        if verdict.at_floor {
            tally.floor_accepts += 1;
        }
        verdict
    }

    /// ΔFA of the link in `scratch`: the largest gap between the coupling's transfer and
    /// the bounds at the control points (what the oracle's δ multiplies by B_j0 ⌈ρ_i⌉).
    pub(crate) fn gap<R: SubBasis<E>>(&self, gi: &ElementGeometry, scratch: &Scratch) -> f64 {
        scratch
            .points
            .transfer_gap(&scratch.k, R::N, self.area_normal(gi))
    }

    /// The leaf update of element `gi` (a sub-face element when `subface`).
    pub(crate) fn reflector(&self, gi: &ElementGeometry, subface: bool) -> Reflector {
        Reflector::new(gi, subface, self.options)
    }
}

/// The leaf update of (3.11) with the self-transfer factor: b_α = (1 − F_ii) ρ_i n_i · E_α
/// on the radiosity block, F_ii the midpoint of the corrected bounds (or the upper bound,
/// `--self-transfer upper`; 0 on sub-face elements), n_i the cluster normal of
/// `--cluster-normal`; b_0 < 0 is clamped to 0 with the channel's higher coefficients.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reflector {
    normal: Vec3,
    reflectance: Rgb,
    /// 1 − F_ii.
    keep: f32,
}

impl Reflector {
    /// The update of element `gi` under `options`.
    pub(crate) fn new(gi: &ElementGeometry, subface: bool, options: &SolveOptions) -> Self {
        let n = gi.cluster_normal(options.cluster_normal).as_vec3();
        let (lo, hi) = if subface {
            (0.0, 0.0)
        } else {
            self_transfer_bounds(gi.area, gi.normal_area(), gi.box_surface_area)
        };
        let f = match options.self_transfer {
            SelfTransfer::Midpoint => 0.5 * (lo + hi),
            SelfTransfer::Upper => hi,
        };
        Reflector {
            normal: n,
            reflectance: gi.reflectance,
            keep: (1.0 - f) as f32,
        }
    }

    /// (1 − F_ii) ρ n·E on the radiosity block, b_0 ≥ 0 (clamps counted in `tally`).
    pub(crate) fn reflect<R: SubBasis<E>, E: Basis>(
        &self,
        e: &E::Array<RgbVector>,
        tally: &mut Tally,
    ) -> R::Array<Rgb> {
        let mut b = R::Array::<Rgb>::default();
        for (out, e) in b.as_mut().iter_mut().zip(e.as_ref()) {
            for ch in 0..3 {
                out.0[ch] = self.keep * self.reflectance.0[ch] * self.normal.dot(e.0[ch]);
            }
        }
        for ch in 0..3 {
            if b.as_ref()[0].0[ch] < 0.0 {
                for c in b.as_mut() {
                    c.0[ch] = 0.0;
                }
                tally.clamps += 1;
            }
        }
        b
    }
}

/// How a hierarchical solve ended, for [`finish_solve`].
pub(crate) struct SolveEnd {
    /// `shoot` or `gather`.
    pub(crate) solver: &'static str,
    pub(crate) preprocess_seconds: f64,
    pub(crate) solve_seconds: f64,
    pub(crate) iterations: u32,
    pub(crate) converged: bool,
    pub(crate) residual: f64,
    /// The tallies of every iteration, summed.
    pub(crate) total: Tally,
    pub(crate) links_stored: u64,
    pub(crate) link_bytes: u64,
    /// Solution bytes beyond the element tree's (a gathering solver's arena and links).
    pub(crate) extra_bytes: u64,
    pub(crate) reports: Vec<super::IterationReport>,
}

/// The irradiance map of `tree`'s leaves and the statistics (DESIGN §4 keys) of a
/// hierarchical solve: what both solvers return.
pub(crate) fn finish_solve<R: SubBasis<E>, E: Basis>(
    scene: &crate::mesh::Scene,
    hierarchies: &[&crate::cluster::ClusterHierarchy],
    pair: crate::basis::BasisPair,
    tree: &super::ElementTree<'_, R, E>,
    end: SolveEnd,
) -> crate::error::Result<super::ShootingResult> {
    let mut map = crate::display::IrradianceMap::new(pair, scene);
    tree.fill_map(&mut map)?;
    let memory = tree.memory();
    let stats = super::SolveStats {
        solver: end.solver.into(),
        basis: pair.to_string(),
        triangles: scene.triangle_count(),
        clusters: hierarchies.iter().map(|h| h.len()).sum(),
        vertices: scene.vertex_count(),
        preprocess_seconds: end.preprocess_seconds,
        solve_seconds: end.solve_seconds,
        iterations: end.iterations,
        converged: end.converged,
        residual: end.residual,
        elements: memory.internal + memory.leaves,
        leaf_elements: memory.leaves,
        links: end.total.links,
        links_stored: end.links_stored,
        link_bytes: end.link_bytes,
        rays: end.total.counters.rays,
        clamps: end.total.clamps,
        model_bytes: hierarchies.iter().map(|h| h.model_bytes() as u64).sum(),
        solution_bytes: memory.total() as u64 + end.extra_bytes,
        peak_heap_bytes: 0,
        accepted_at_floor: end.total.floor_accepts,
        element_budget_reached: end.total.budget_reached,
        formula_bytes: memory.formula_bytes as u64,
    };
    Ok(super::ShootingResult {
        map,
        stats,
        memory,
        iterations: end.reports,
    })
}
