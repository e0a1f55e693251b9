//! Projected-area queries of a face cluster (report §3.1, (3.1)–(3.3); `docs/MATH.md` "Clusters
//! as emitters and receivers").
//!
//! The true (unoccluded) projected area of a cluster in direction ω is
//! A(ω) = Σ_k A_k max(0, n_k·ω). It is bounded by
//! ⌊A(ω)⌋ = A_n max(0, n̂·ω) = max(0, (Σ_k A_k n_k)·ω)                        (3.2)
//! ⌈A(ω)⌉ = Σ_j (u_j·ω)⁺ D⁺_j + (−u_j·ω)⁺ D⁻_j,  D^±_j = Σ_k A_k (±n_k·u_j)⁺    (3.3)
//! over the box's three axes (six samples), and estimated for transport by the
//! energy-preserving Â(ω) = ⌊A⌋ + c (⌈A⌉ − ⌊A⌋), c = (A − A_n) / (ΣD − A_n).

use glam::DVec3;

/// The projected-area summary of one cluster: its area, Σ A_k n_k, its box axes and the six
/// samples D^±_j. All three estimates are O(1) per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectedArea {
    /// A = Σ_k A_k.
    pub area: f64,
    /// Σ_k A_k n_k; its length is A_n of (3.1).
    pub area_normal: DVec3,
    /// The box axes u_0, u_1, u_2.
    pub axes: [DVec3; 3],
    /// D⁺_j = Σ_k A_k (n_k·u_j)⁺.
    pub d_plus: [f64; 3],
    /// D⁻_j = Σ_k A_k (−n_k·u_j)⁺.
    pub d_minus: [f64; 3],
}

impl ProjectedArea {
    /// The samples D^±_j of faces with area vectors `area_vectors` (A_k n_k) along `axes`.
    pub fn samples(area_vectors: &[DVec3], axes: [DVec3; 3]) -> ([f64; 3], [f64; 3]) {
        let mut dp = [0.0; 3];
        let mut dm = [0.0; 3];
        for a in area_vectors {
            for j in 0..3 {
                let s = a.dot(axes[j]);
                if s > 0.0 {
                    dp[j] += s;
                } else {
                    dm[j] -= s;
                }
            }
        }
        (dp, dm)
    }

    /// The summary placed by an instance's similarity x ↦ sRx + t: A, Σ A_k n_k and D^±
    /// scale by s², the vectors rotate (`docs/MATH.md` "Instances").
    pub fn transformed(&self, sim: &crate::mesh::Similarity) -> ProjectedArea {
        let k = sim.area_factor();
        let q = sim.rotation().as_dquat();
        ProjectedArea {
            area: self.area * k,
            area_normal: q * self.area_normal * k,
            axes: self.axes.map(|a| q * a),
            d_plus: self.d_plus.map(|d| d * k),
            d_minus: self.d_minus.map(|d| d * k),
        }
    }

    /// A_n = |Σ_k A_k n_k| (3.1).
    pub fn normal_area(&self) -> f64 {
        self.area_normal.length()
    }

    /// ΣD = Σ_j D⁺_j + D⁻_j, which is ≥ A because Σ_j |n·u_j| ≥ 1 for unit n.
    pub fn sample_sum(&self) -> f64 {
        self.d_plus.iter().chain(&self.d_minus).sum()
    }

    /// The lower bound (3.2): ⌊A(ω)⌋ = max(0, (Σ_k A_k n_k)·ω), for a unit ω.
    pub fn lower(&self, w: DVec3) -> f64 {
        self.area_normal.dot(w).max(0.0)
    }

    /// The upper bound (3.3): ⌈A(ω)⌉ = Σ_j (u_j·ω)⁺ D⁺_j + (−u_j·ω)⁺ D⁻_j, for a unit ω.
    /// Never below [`ProjectedArea::lower`]: for a planar cluster the two agree, and the f32
    /// rounding of the stored samples could otherwise put (3.3) a few ulps under (3.2).
    pub fn upper(&self, w: DVec3) -> f64 {
        self.upper_raw(w).max(self.lower(w))
    }

    /// (3.3) exactly as the samples give it.
    pub fn upper_raw(&self, w: DVec3) -> f64 {
        (0..3)
            .map(|j| {
                let s = self.axes[j].dot(w);
                if s > 0.0 {
                    s * self.d_plus[j]
                } else {
                    -s * self.d_minus[j]
                }
            })
            .sum()
    }

    /// The blend factor c = (A − A_n) / (ΣD − A_n) ∈ [0, 1] of the energy-preserving
    /// estimate; 0 for a planar cluster (A_n = A).
    pub fn blend(&self) -> f64 {
        let an = self.normal_area();
        let num = self.area - an;
        let den = self.sample_sum() - an;
        if num > 0.0 && den > 0.0 {
            (num / den).min(1.0)
        } else {
            0.0
        }
    }

    /// The energy-preserving estimate Â(ω) = ⌊A⌋ + c (⌈A⌉ − ⌊A⌋) of `docs/MATH.md`: between the
    /// bounds, exact for planar clusters, and ∫_{S²} Â dω = π A_n + c π (ΣD − A_n) = π A, so
    /// a cluster of radiosity b emits exactly b A. (For a sphere c = 2/3.)
    pub fn estimate(&self, w: DVec3) -> f64 {
        let lo = self.lower(w);
        lo + self.blend() * (self.upper(w) - lo)
    }

    /// The estimate of what leaves the cluster, Â_ext(ω) = ⌊A⌋ + c_ext (⌈A⌉ − ⌊A⌋) with
    /// c_ext = max(0, A (1 − F_ii) − A_n) / (ΣD − A_n): ∫_{S²} Â_ext dω = π A (1 − F_ii), the
    /// light of a uniform emission that does not land on the cluster itself (`self_transfer`
    /// = F_ii ≤ 1 − A_n/A). A concave spherical cap (F_ii = 1 − A_n/A) gets ⌊A⌋: the disc
    /// over its rim, exact; a convex cluster (F_ii = 0) gets [`ProjectedArea::estimate`].
    pub fn external_estimate(&self, w: DVec3, self_transfer: f64) -> f64 {
        let an = self.normal_area();
        let num = self.area * (1.0 - self_transfer) - an;
        let den = self.sample_sum() - an;
        let c = if num > 0.0 && den > 0.0 {
            (num / den).min(1.0)
        } else {
            0.0
        };
        let lo = self.lower(w);
        lo + c * (self.upper(w) - lo)
    }
}
