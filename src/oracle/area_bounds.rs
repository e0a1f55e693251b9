//! [`AreaBounds`]: the projected-area bounds (3.2)/(3.3) of an element, which the oracle and
//! the coupling's emitter estimate read.

use crate::cluster::ProjectedArea;
use glam::DVec3;

/// The projected-area bounds of an element: ⌊A(ω)⌋ ≤ A(ω) ≤ ⌈A(ω)⌉ for unit ω.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaBounds {
    /// A planar element: both bounds are A max(0, n·ω).
    Planar {
        /// Its area A.
        area: f64,
        /// Its unit front normal n.
        normal: DVec3,
    },
    /// A face cluster: (3.2) and (3.3) from its summary (world space).
    Cluster(ProjectedArea),
}

impl AreaBounds {
    /// The lower bound ⌊A(ω)⌋ (3.2).
    pub fn lower(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.lower(w),
        }
    }

    /// The upper bound ⌈A(ω)⌉ (3.3).
    pub fn upper(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.upper(w),
        }
    }

    /// The energy-preserving estimate Â(ω) of `docs/MATH.md` (`docs/MATH.md` "Clusters as emitters and receivers"; exact for planar elements).
    pub fn estimate(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.estimate(w),
        }
    }

    /// The estimate of what leaves the element with self-transfer F_ii
    /// ([`ProjectedArea::external_estimate`]; a planar element's exact projection).
    pub fn external_estimate(&self, w: DVec3, self_transfer: f64) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.external_estimate(w, self_transfer),
        }
    }

    /// The relative spread (⌈A(ω)⌉ − ⌊A(ω)⌋) / Â(ω): 0 for planar elements; when Â
    /// vanishes (grazing) the spread is measured against 10⁻⁹ of the upper bound, so an
    /// element seen edge-on but with faces towards ω counts as very uncertain.
    pub fn relative_spread(&self, w: DVec3) -> f64 {
        let (lo, hi) = (self.lower(w), self.upper(w));
        if hi <= lo {
            return 0.0;
        }
        (hi - lo) / self.estimate(w).max(1e-9 * hi)
    }
}
