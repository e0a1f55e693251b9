//! [`Linker`]: what the hierarchical solvers share for one link — the coupling K of (3.9)
//! between a receiver and an emitter, the oracle's verdict on it, the floors that stop
//! refinement and the conservative facing test ([`mutually_facing`]). Shooting applies it
//! to unshot quantities (ΔB, ΔE), gathering to totals (B, E).

use super::element::{ElementData, ElementGeometry, TreeContext};
use super::options::{ClusterNormal, Directional, EmitterEstimate, NodePlane, SolveOptions};
use super::received::keeps_harmonics;
use super::reflector::Reflector;
use super::tally::Tally;
use crate::basis::harmonics::SH_COUNT;
use crate::basis::{Basis, SubBasis};
use crate::oracle::{Link, LinkSamples, LinkSide, Oracle, SelfLink, Verdict};
use crate::rgb::Rgb;
use crate::transport::{InnerIntegral, NearField, coupling_observed};
use crate::visibility::{Exclusion, Visibility};
use glam::DVec3;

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

/// The per-task scratch of the coupling: the matrix K (row-major α·N_b + β) and the node
/// pairs the oracle reads.
pub(crate) struct Scratch {
    pub(crate) samples: LinkSamples,
    pub(crate) k: Vec<DVec3>,
    /// The harmonic coupling (same layout as `k`) of a receiver that keeps harmonics.
    pub(crate) k_sh: Vec<[f64; SH_COUNT]>,
}

impl Scratch {
    /// Scratch for the pair (R, E): N_e × N_b coupling vectors.
    pub(crate) fn new<R: SubBasis<E>, E: Basis>() -> Self {
        Scratch {
            samples: LinkSamples::default(),
            k: vec![DVec3::ZERO; E::N * R::N],
            k_sh: vec![[0.0; SH_COUNT]; E::N * R::N],
        }
    }
}

/// True when light can pass from `emitter` to `receiver`: each faces the other
/// (conservative, `docs/MATH.md` "Facing test").
pub(crate) fn mutually_facing(emitter: &ElementGeometry, receiver: &ElementGeometry) -> bool {
    emitter.faces(receiver) && receiver.faces(emitter)
}

/// What a link computation reads, shared by the tasks of a solve.
pub(crate) struct Linker<'a, 's, E: Basis> {
    pub(crate) ctx: &'a TreeContext<'s, E>,
    pub(crate) oracle: &'a dyn Oracle,
    pub(crate) visibility: &'a dyn Visibility,
    pub(crate) options: &'a SolveOptions,
    /// Cubature points per axis (receiver, emitter) of a link to a planar receiver and to a
    /// curved one ([`SolveOptions::link_orders`]).
    pub(crate) orders: [(usize, usize); 2],
    pub(crate) near_field: NearField,
    /// The area floor (m²): `min_area` × the scene's area.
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

    /// Whether element `gi` keeps harmonics in this solve.
    pub(crate) fn keeps_harmonics(&self, gi: &ElementGeometry) -> bool {
        keeps_harmonics(self.options.directional, gi.planar)
    }

    /// Computes the coupling K_{iα;jβ} (3.9) of receiver `gi` and emitter `gj` into
    /// `scratch.k` (and the harmonic coupling into `scratch.k_sh` when the receiver keeps
    /// harmonics), filling the oracle's control points, and counts the link.
    pub(crate) fn couple<R: SubBasis<E>>(
        &self,
        gi: &ElementGeometry,
        gj: &ElementGeometry,
        emitter_internal: bool,
        scratch: &mut Scratch,
        tally: &mut Tally,
    ) {
        let harmonics = self.keeps_harmonics(gi);
        // The receiver's projection is never evaluated (its nodes take the vector).
        let est_i = |w: DVec3| gi.bounds.estimate(w);
        let est_j = self.emission(gj, emitter_internal);
        let (mut patch_i, mut patch_j) = (gi.patch(&est_i), gj.patch(&est_j));
        match self.options.node_plane {
            NodePlane::Outline => {
                for (patch, g) in [(&mut patch_i, gi), (&mut patch_j, gj)] {
                    patch.shape = g.outline_shape();
                    patch.rim_bend = g.rim_bend();
                }
            }
            NodePlane::Emitter => patch_j.shape = gj.outline_shape(),
            NodePlane::Box => {}
        }
        let exclude = Exclusion::two(gi.exclusion.clone(), gj.exclusion.clone());
        let (receiver_order, emitter_order) = self.orders[usize::from(!gi.planar)];
        let inner = InnerIntegral::<R>::with_near_field(
            &patch_j,
            emitter_order,
            self.visibility,
            &exclude,
            self.near_field,
        )
        .seen_from(&patch_i);
        scratch.samples.clear();
        coupling_observed::<R, E>(
            &patch_i,
            &inner,
            receiver_order,
            &mut tally.counters,
            &mut scratch.k,
            harmonics.then_some(scratch.k_sh.as_mut_slice()),
            &mut scratch.samples,
        );
        if harmonics && self.options.directional == Directional::Fluence {
            for k in &mut scratch.k_sh {
                k[4..].fill(0.0);
            }
        }
        tally.links += 1;
    }

    /// The projected area through which emitter `gj` sends its radiosity to the rest of the
    /// scene (`docs/MATH.md` "Clusters as emitters and receivers"): the report's mean of the
    /// bounds, or the energy-preserving Â; on a curved element that keeps its self-transfer
    /// (harmonics), what leaves it, Â_ext, which sends π A (1 − F_ii): an element with
    /// children (`internal`) sends that, their links carry the rest; a leaf, whose radiosity
    /// is already what leaves it, (1 − F_ii) B_f, sends b A in Â_ext's directions.
    fn emission(&self, gj: &ElementGeometry, internal: bool) -> impl Fn(DVec3) -> f64 + Sync {
        let b = gj.bounds;
        let mean = self.options.emitter_estimate == EmitterEstimate::Mean;
        let external = !mean && self.keeps_harmonics(gj);
        let f = if external {
            gj.self_transfer(self.options.self_transfer)
        } else {
            0.0
        };
        let scale = if internal || f <= 0.0 {
            1.0
        } else if f < 1.0 - 1e-9 {
            1.0 / (1.0 - f)
        } else {
            0.0
        };
        move |w: DVec3| {
            if mean {
                0.5 * (b.lower(w) + b.upper(w))
            } else if external {
                scale * b.external_estimate(w, f)
            } else {
                b.estimate(w)
            }
        }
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
        emitter_radiosity_spread: Rgb,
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
            samples: &scratch.samples,
            emitter_shape: gj.shape,
            coupling: &scratch.k,
            radiosity_count: R::N,
            receiver_area_normal: self.area_normal(gi),
            emitter_radiosity,
            emitter_radiosity_spread,
            receiver_reflectance_max: gi.reflectance_max,
        });
        if verdict.at_floor {
            tally.floor_accepts += 1;
        }
        verdict
    }

    /// The oracle's verdict on the self-link of element `gi` with B_i0 = `radiosity` (ΔB_i0
    /// while shooting, B_i0 while gathering); `internal` when it has children already.
    /// Counts an acceptance at a floor.
    pub(crate) fn decide_self(
        &self,
        gi: &ElementGeometry,
        radiosity: Rgb,
        refinable: bool,
        internal: bool,
        tally: &mut Tally,
    ) -> Verdict {
        let verdict = self.oracle.self_link(&SelfLink {
            area: gi.area,
            normal_area: gi.normal_area(),
            box_surface_area: gi.box_surface_area,
            sample_sum: gi.sample_sum,
            radiosity,
            reflectance_max: gi.reflectance_max,
            refinable,
            internal,
            self_transfer: gi.self_transfer(self.options.self_transfer),
        });
        if verdict.at_floor {
            tally.floor_accepts += 1;
        }
        verdict
    }

    /// The leaf update of element `data` with geometry `gi`.
    pub(crate) fn reflector<R: SubBasis<E>>(
        &self,
        gi: &ElementGeometry,
        data: &ElementData<R, E>,
    ) -> Reflector {
        Reflector::new(gi, self.options, data.moments())
    }
}
