//! [`ElementGeometry`]: an element's geometry and materials in world space, computed from
//! its domain on each call (it costs far less than a link; keeping it would multiply the
//! solution's bytes), with the facing test and the coupling's view of the element.

use super::data::{Domain, TreeContext};
use crate::basis::{Basis, RectFrame};
use crate::cluster::ProjectedArea;
use crate::oracle::{AreaBounds, self_transfer_bounds};
use crate::rgb::Rgb;
use crate::solver::{ClusterNormal, SelfTransfer};
use crate::transport::{ElementShape, Patch, Projection, Shell, barycentric};
use crate::visibility::ExclusionItem;
use glam::{DVec3, Vec3};

/// A cluster is treated as planar (for the facing test) when A − A_n ≤ this × A.
const PLANAR_TOLERANCE: f64 = 1e-6;

/// A cluster is a sheet over its rectangle ([`Shell::sheet`]) when the faces facing against
/// its normal axis hold at most this × A of projected area (rounding) ...
const SHEET_TOLERANCE: f64 = 1e-6;

/// ... and it is gently curved, A_n ≥ this × A: a folded one (a room's corner, whose box
/// reaches through the walls beside it) is not. Measured: 0.8, 0.9 and 0.95 give the same
/// statue and thin-wall figures; a fold of two perpendicular faces has A_n = 0.71 A.
const SHEET_NORMAL_AREA: f64 = 0.9;

/// Everything the solver asks of an element's geometry and materials, in world space.
#[derive(Clone, Debug)]
pub struct ElementGeometry {
    /// The basis domain.
    pub shape: ElementShape,
    /// Surface area A (m²).
    pub area: f64,
    /// Σ_k A_k n_k (m²); for a sub-face element A n.
    pub area_normal: DVec3,
    /// The raw projected-area bounds, for the oracle.
    pub bounds: AreaBounds,
    /// The unit normal of the push rule's half-space (the frame's normal).
    pub frame_normal: DVec3,
    /// The centre of the domain.
    pub centre: DVec3,
    /// The box corners (cluster) or the triangle's corners repeated (sub-face).
    pub corners: [DVec3; 8],
    /// True for a sub-face element or a (numerically) planar cluster.
    pub planar: bool,
    /// Mean reflectance ρ_i (area-weighted).
    pub reflectance: Rgb,
    /// ⌈ρ_i⌉ per channel.
    pub reflectance_max: Rgb,
    /// Half the range of the emittance over the element's faces, per channel (0 for a
    /// sub-face element): what the mean emittance of a cluster hides.
    pub emittance_spread: Rgb,
    /// The box's surface area (0 for a sub-face element).
    pub box_surface_area: f64,
    /// Σ_k (D⁺_k + D⁻_k) (A for a sub-face element).
    pub sample_sum: f64,
    /// The faces the visibility queries ignore for this element (its own).
    pub exclusion: ExclusionItem,
    /// A cluster element's box, inside which its visibility queries ignore what they cross
    /// (None for a sub-face element).
    pub shell: Option<Shell>,
    /// F_ii estimated by rays, where the solve estimated it (None for a sub-face element).
    pub self_transfer_rays: Option<f64>,
    /// How far along `frame_normal` a concave cluster's nodes lie from its mid-rectangle
    /// (`docs/MATH.md` "A curved emitter's nodes"; 0 for convex and planar elements).
    pub node_shift: f64,
}

impl ElementGeometry {
    /// A_n = |Σ A_k n_k|.
    pub fn normal_area(&self) -> f64 {
        self.area_normal.length()
    }

    /// The cluster normal n_i of (3.11) under `convention`: Σ A_k n_k / A (length ≤ 1) or
    /// the unit average normal (the frame normal where Σ A_k n_k vanishes).
    pub fn cluster_normal(&self, convention: ClusterNormal) -> DVec3 {
        match convention {
            ClusterNormal::Sum => self.area_normal / self.area.max(f64::MIN_POSITIVE),
            ClusterNormal::Unit => self
                .area_normal
                .try_normalize()
                .unwrap_or(self.frame_normal),
        }
    }

    /// F_ii under `rule` (`docs/MATH.md` "Self-transfer bounds"): the midpoint of the corrected
    /// bounds, the report's upper bound, or the ray estimate clamped to the bounds; 0 for a
    /// sub-face element.
    pub fn self_transfer(&self, rule: SelfTransfer) -> f64 {
        if self.shell.is_none() {
            return 0.0;
        }
        let (lo, hi) = self_transfer_bounds(self.area, self.normal_area(), self.box_surface_area);
        match rule {
            SelfTransfer::Midpoint => 0.5 * (lo + hi),
            SelfTransfer::Upper => hi,
            // Within the bounds (they hold for the exact F_ii; the estimate is noisy).
            SelfTransfer::Rays => self
                .self_transfer_rays
                .map_or(0.5 * (lo + hi), |f| f.clamp(lo, hi)),
        }
    }

    /// The signed distance along `frame_normal` from the domain's centre to the plane
    /// through `p` parallel to it, kept within the box (`corners`).
    pub fn shift_to(&self, p: DVec3) -> f64 {
        let (lo, hi) = self
            .corners
            .iter()
            .map(|&q| self.height(q))
            .fold((0.0f64, 0.0f64), |(lo, hi), d| (lo.min(d), hi.max(d)));
        self.height(p).clamp(lo, hi)
    }

    /// The domain the cubature nodes lie on with `--node-plane outline`: a concave cluster's
    /// rectangle moved by `node_shift` along its normal, to the plane of its outline
    /// (`docs/MATH.md` "A curved emitter's nodes"); the domain itself otherwise. Only the
    /// nodes move: the basis functions read a point's projection onto the plane, which the
    /// move keeps.
    pub fn outline_shape(&self) -> ElementShape {
        match self.shape {
            ElementShape::Rectangle(f) if self.node_shift != 0.0 => {
                let [x, y] = f.axes();
                RectFrame::new(
                    f.center() + self.node_shift * f.normal(),
                    x,
                    y,
                    f.half_extents(),
                )
                .map_or(self.shape, ElementShape::Rectangle)
            }
            _ => self.shape,
        }
    }

    /// The [`Patch::rim_bend`] of a concave cluster's nodes on its outline: 2 `node_shift`.
    /// For a spherical cap of rim radius a (its rectangle's half-extent), radius R and
    /// sagitta σ = a²/(2R) the outline's plane lies σ/2 in front of the mid-rectangle, and
    /// beyond the rim (at ρ = r a) the sphere continues (ρ² − a²)/(2R) = σ (r² − 1) in front
    /// of that plane, where a node on the plane would lie outside the closed surface; 0 for
    /// other elements (their `node_shift` is 0).
    pub fn rim_bend(&self) -> f64 {
        2.0 * self.node_shift
    }

    /// True when the element's surface covers its domain to within 1% of its area (always
    /// for a triangle; for a cluster, when its rectangle's area is at most 1.01 A).
    pub fn fills_rectangle(&self) -> bool {
        self.shape.fills(self.area)
    }

    /// The signed distance of `p` from the domain's plane along its normal.
    fn height(&self, p: DVec3) -> f64 {
        (p - self.centre).dot(self.frame_normal)
    }

    /// The normal whose cosine weighs a receiver's emitter nodes (`docs/MATH.md` "The
    /// emitter's radiosity at the nodes"): a planar element's, else the direction of
    /// Σ A n (None where it vanishes: no cosine).
    pub fn link_normal(&self) -> Option<DVec3> {
        if self.planar {
            Some(self.frame_normal)
        } else {
            self.area_normal.try_normalize()
        }
    }

    /// True when light leaving this element's front can reach some point of `other`:
    /// conservative (`docs/MATH.md` "Facing test"), exact only for a planar element, for which
    /// some corner of `other` must lie strictly in front of its plane.
    pub fn faces(&self, other: &ElementGeometry) -> bool {
        if !self.planar {
            return true;
        }
        let tol = 1e-7 * self.area.sqrt();
        other.corners.iter().any(|&c| self.height(c) > tol)
    }

    /// The coupling's view of the element: its domain and its projected area, the
    /// energy-preserving estimate for clusters (or the report's mean of the bounds).
    pub fn patch<'a>(&self, estimate: &'a (dyn Fn(DVec3) -> f64 + Sync)) -> Patch<'a> {
        // A cluster has a shell (planar clusters have planar bounds too, but not a sub-face's
        // patch).
        match self.bounds {
            AreaBounds::Planar { normal, .. } if self.shell.is_none() => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Planar { normal },
                front: Some(normal),
                shell: None,
                rim_bend: 0.0,
            },
            // A planar cluster's rectangle need not match its outline, so it keeps the
            // cluster projection (no polygon formula), but as a receiver it takes light
            // only from its front: without that, emitter nodes behind its plane subtract
            // (measured on builtin:cornell: the short box's front face at a third of its
            // irradiance).
            // A planar cluster that fills its rectangle is a planar patch: the near field
            // then gets Lambert's exact polygon integral (the rectangle is its outline).
            _ if self.planar && self.fills_rectangle() => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Planar {
                    normal: self.frame_normal,
                },
                front: Some(self.frame_normal),
                shell: None,
                rim_bend: 0.0,
            },
            _ => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Cluster(estimate),
                front: self
                    .planar
                    .then(|| self.area_normal.try_normalize())
                    .flatten(),
                shell: self.shell,
                rim_bend: 0.0,
            },
        }
    }
}

impl<E: Basis> TreeContext<'_, E> {
    /// An element's basis domain in world space alone ([`ElementGeometry::shape`], without
    /// the bounds and materials).
    pub(crate) fn shape(&self, instance: u32, domain: &Domain) -> ElementShape {
        match *domain {
            Domain::SubFace(sf) => ElementShape::Triangle(sf.corners),
            Domain::Cluster(cid) => {
                let sim = self.instance(instance).transform;
                ElementShape::Rectangle(cluster_frame(
                    &self.hierarchy(instance).obb(cid).transformed(&sim),
                ))
            }
        }
    }

    /// An element's geometry and materials in world space.
    pub(crate) fn geometry(&self, instance: u32, domain: &Domain) -> ElementGeometry {
        let inst = self.instance(instance);
        let cid = match *domain {
            Domain::SubFace(sf) => {
                let c = sf.corners;
                let an = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                let area = an.length();
                let normal = an.normalize_or_zero();
                let face_corners = self.face_corners(instance, sf.position as usize);
                let rho_at = |p: DVec3| {
                    self.scene
                        .reflectance_at(inst, sf.face as usize, barycentric(&face_corners, p))
                };
                let centre = (c[0] + c[1] + c[2]) / 3.0;
                let mut rho_max = rho_at(c[0]);
                for p in &c[1..] {
                    let r = rho_at(*p);
                    for ch in 0..3 {
                        rho_max.0[ch] = rho_max.0[ch].max(r.0[ch]);
                    }
                }
                return ElementGeometry {
                    shape: ElementShape::Triangle(c),
                    area,
                    area_normal: an,
                    bounds: AreaBounds::Planar { area, normal },
                    frame_normal: normal,
                    centre,
                    corners: [c[0], c[1], c[2], c[0], c[1], c[2], c[0], c[1]],
                    planar: true,
                    reflectance: rho_at(centre),
                    reflectance_max: rho_max,
                    emittance_spread: Rgb([0.0; 3]),
                    box_surface_area: 0.0,
                    sample_sum: area,
                    exclusion: ExclusionItem {
                        instance,
                        keys: sf.position..sf.position + 1,
                    },
                    shell: None,
                    self_transfer_rays: None,
                    node_shift: 0.0,
                };
            }
            Domain::Cluster(cid) => cid,
        };
        let h = self.hierarchy(instance);
        let sim = inst.transform;
        let obb = h.obb(cid).transformed(&sim);
        let projected: ProjectedArea = h.projected(cid).transformed(&sim);
        let area = projected.area;
        let frame = cluster_frame(&obb);
        let mats = self.cluster_materials(instance, cid);
        let range = h.face_range(cid);
        let planar = area - projected.normal_area() <= PLANAR_TOLERANCE * area;
        ElementGeometry {
            shape: ElementShape::Rectangle(frame),
            area,
            area_normal: projected.area_normal,
            // A planar cluster's bounds are A max(0, n·ω) exactly; from the f32 samples their
            // spread is rounding noise (10⁻⁷ to 10⁻⁵ towards grazing directions), which chose
            // the side the oracle refines and made a scaled scene solve differently.
            bounds: if planar {
                AreaBounds::Planar {
                    area,
                    normal: projected.area_normal.normalize_or_zero(),
                }
            } else {
                AreaBounds::Cluster(projected)
            },
            frame_normal: frame.normal(),
            centre: frame.center(),
            corners: obb.corners().map(Vec3::as_dvec3),
            planar,
            reflectance: mats.reflectance_mean,
            reflectance_max: mats.reflectance_max,
            emittance_spread: Rgb(
                [0, 1, 2].map(|c| 0.5 * (mats.emittance_max.0[c] - mats.emittance_min.0[c]))
            ),
            box_surface_area: obb.surface_area(),
            sample_sum: projected.sample_sum(),
            exclusion: ExclusionItem {
                instance,
                keys: range.start as u32..range.end as u32,
            },
            shell: Some(Shell {
                centre: obb.centre.as_dvec3(),
                axes: obb.axes.map(Vec3::as_dvec3),
                half: obb.half.as_dvec3().to_array(),
                // D⁻ along the box's normal axis: the faces facing against it.
                sheet: projected.d_minus[2] <= SHEET_TOLERANCE * area
                    && projected.normal_area() >= SHEET_NORMAL_AREA * area,
            }),
            self_transfer_rays: self.self_transfer_estimate(instance, domain),
            node_shift: 0.0,
        }
    }
}

/// The element frame of a cluster: the box's mid-rectangle (`docs/MATH.md` "Element frames").
/// A box flat along an in-plane axis (a one-row cluster) gets a tiny extent there, so the
/// frame stays valid.
fn cluster_frame(obb: &crate::cluster::Obb) -> RectFrame {
    let h = obb.half.as_dvec3();
    let floor = 1e-9 * h.length().max(f64::MIN_POSITIVE);
    let origin = obb.frame_origin().as_dvec3();
    let (x, y) = (obb.axes[0].as_dvec3(), obb.axes[1].as_dvec3());
    RectFrame::new(origin, x, y, [h.x.max(floor), h.y.max(floor)])
        .or_else(|_| {
            let (a, b) = obb.axes[2].as_dvec3().any_orthonormal_pair();
            RectFrame::new(origin, a, b, [h.x.max(floor), h.y.max(floor)])
        })
        .unwrap_or_else(|_| {
            // Only a non-finite box gets here; a unit frame at the origin keeps the solve
            // running (its element then receives and emits nothing measurable).
            RectFrame::new(DVec3::ZERO, DVec3::X, DVec3::Y, [1.0, 1.0])
                .unwrap_or_else(|_| unreachable!("the unit frame is valid"))
        })
}
