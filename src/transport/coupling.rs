//! Galerkin coupling (report (3.9)–(3.10)): K_{iα;jβ} = (1/A_i) ∫ Φ_iα(x) ∫ m(x, y) Φ_jβ(y)
//! dA_y dA_x, a 3-vector per (α, β), by product cubature on both domains with visibility per
//! node pair and the emitter's projected area towards each receiver node ([`coupling`],
//! [`coupling_observed`], which also reports every node pair to a [`PairObserver`] such as
//! the oracle's samples). [`InnerIntegral`] holds the emitter side; a [`NearField`] says how
//! near and touching pairs are treated (receiver sub-cells, Lambert's exact polygon integral
//! for a planar emitter's constant term, emitter sub-cells). The derivation, and why the
//! hierarchical solvers use no sub-cells, are in `docs/MATH.md` "Galerkin coupling".

use super::element::ElementShape;
use super::front_part::{CellRules, DomainNode, crosses};
use super::kernel::{cluster_kernel, newell_normal, polygon_irradiance_vector};
use super::polygon_harmonics::polygon_harmonics;
use crate::basis::harmonics::{SH_COUNT, sh9};
use crate::basis::{Affine2, Basis, Domain, RectFrame, SubBasis, TriangleChild};
use crate::visibility::{Exclusion, RayCounters, Visibility};
use glam::DVec3;
use std::f64::consts::PI;

/// Receiver sub-cell levels for near pairs.
pub const MAX_RECEIVER_SPLITS: u32 = 2;
/// Emitter sub-cell levels for the higher terms of near pairs.
pub const EMITTER_NEAR_SPLITS: u32 = 1;
/// A pair is near when the distance between a point and an element is below this many
/// element diameters.
pub const NEAR_FACTOR: f64 = 1.0;

/// True when point `x` is near the element whose domain lies in `ball` (centre, radius): its
/// distance to the ball under [`NEAR_FACTOR`] diameters.
pub fn is_near(ball: (DVec3, f64), x: DVec3) -> bool {
    (x - ball.0).length() - ball.1 < NEAR_FACTOR * 2.0 * ball.1
}

/// How hard a coupling works on near pairs: the receiver sub-cell levels and the emitter
/// sub-cell levels for the higher terms (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NearField {
    /// Receiver sub-cell levels near the emitter.
    pub receiver_splits: u32,
    /// Emitter sub-cell levels for the higher radiosity terms of near pairs.
    pub emitter_splits: u32,
}

impl NearField {
    /// The dense solver's treatment: [`MAX_RECEIVER_SPLITS`] and [`EMITTER_NEAR_SPLITS`].
    pub const DENSE: NearField = NearField {
        receiver_splits: MAX_RECEIVER_SPLITS,
        emitter_splits: EMITTER_NEAR_SPLITS,
    };
}

/// How an element's surface projects towards a direction: the factor max(0, ±r·n) dA
/// integrated over the element (`docs/MATH.md`).
pub enum Projection<'a> {
    /// A planar element with unit front normal n and area A: A max(0, n·ω).
    Planar {
        /// The unit front normal.
        normal: DVec3,
    },
    /// A face cluster: the energy-preserving estimate Â(ω) for a unit direction ω.
    Cluster(&'a (dyn Fn(DVec3) -> f64 + Sync)),
}

/// An oriented box in world space: a cluster element's bounding box, inside which a
/// visibility query of the element ignores what it crosses (`docs/MATH.md` "Visibility").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shell {
    /// The centre.
    pub centre: DVec3,
    /// Unit axes.
    pub axes: [DVec3; 3],
    /// Half-extents along the axes.
    pub half: [f64; 3],
    /// True when no face of the element faces against `axes[2]`: its surface is one sheet
    /// over its rectangle (a height field), the case [`Shell::towards`] stretches.
    pub sheet: bool,
}

impl Shell {
    /// The parameter interval [t0, t1] ⊆ [0, 1] of the segment p + t d inside the box, or
    /// None when it misses.
    pub fn clip(&self, p: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let q = p - self.centre;
        for k in 0..3 {
            let (o, v, h) = (q.dot(self.axes[k]), d.dot(self.axes[k]), self.half[k]);
            if v.abs() < 1e-300 {
                if o.abs() > h {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-h - o) / v, (h - o) / v);
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }

    /// The region a query along `d` from (or towards) the element ignores: the box, and for
    /// a sheet and a direction into its front (`d · axes[2] > 0`) the box stretched above its
    /// front face by its own height (`docs/MATH.md` "Visibility"): the nodes lie on the
    /// mid-rectangle, up to half the box's height under the surface, where a neighbour's
    /// faces rising just above the box hid the light from whole nodes. A planar cluster's
    /// box has no height; a cluster whose faces turn back (both sides of a thin wall) is not
    /// stretched.
    pub fn towards(&self, d: DVec3) -> Shell {
        if !self.sheet || d.dot(self.axes[2]) <= 0.0 {
            return *self;
        }
        let h = self.half[2];
        Shell {
            centre: self.centre + self.axes[2] * h,
            half: [self.half[0], self.half[1], 2.0 * h],
            ..*self
        }
    }
}

/// An element as the coupling sees it.
pub struct Patch<'a> {
    /// Its domain in world space (cubature nodes are placed on it).
    pub shape: ElementShape,
    /// Its surface area A.
    pub area: f64,
    /// Its projected area.
    pub projection: Projection<'a>,
    /// As a receiver, the unit normal of the half-space it takes light from: emitter
    /// points behind it are skipped. A planar element's normal, a planar cluster's
    /// Σ A_k n_k direction; `None` for a cluster that is not planar (its vector irradiance
    /// takes light from every direction).
    pub front: Option<DVec3>,
    /// A cluster element's box: the part of a visibility segment inside it is not tested
    /// (its nodes lie on the box's mid-rectangle, under or over its own surface); `None`
    /// for planar elements, whose nodes lie on their surface.
    pub shell: Option<Shell>,
    /// How far a rectangle's cubature nodes beyond its inscribed ellipse move along its
    /// normal, per unit of r² − 1 (r² = s² + t² > 1): onto the continuation of a spherical
    /// cap whose rim is that ellipse (`docs/MATH.md` "A curved emitter's nodes"). 0 keeps
    /// every node on the rectangle.
    pub rim_bend: f64,
}

impl Patch<'static> {
    /// A planar triangle element (corners counter-clockwise around its front).
    pub fn triangle(corners: [DVec3; 3]) -> Patch<'static> {
        let a = 0.5 * (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        Patch {
            shape: ElementShape::Triangle(corners),
            area: a.length(),
            projection: Projection::Planar {
                normal: a.normalize_or_zero(),
            },
            front: Some(a.normalize_or_zero()),
            shell: None,
            rim_bend: 0.0,
        }
    }

    /// A planar rectangle element: its frame, front = x × y.
    pub fn rectangle(frame: RectFrame) -> Patch<'static> {
        Patch {
            shape: ElementShape::Rectangle(frame),
            area: frame.area(),
            projection: Projection::Planar {
                normal: frame.normal(),
            },
            front: Some(frame.normal()),
            shell: None,
            rim_bend: 0.0,
        }
    }
}

impl Patch<'_> {
    /// The world point of the cubature node at domain coordinates `p`: on the domain, bent
    /// by [`Patch::rim_bend`] beyond a rectangle's inscribed ellipse.
    pub fn node(&self, p: [f64; 2]) -> DVec3 {
        let x = self.shape.world(p);
        match self.shape {
            ElementShape::Rectangle(f) if self.rim_bend != 0.0 => {
                x + self.rim_bend * (p[0] * p[0] + p[1] * p[1] - 1.0).max(0.0) * f.normal()
            }
            _ => x,
        }
    }

    /// Projected area towards unit direction `w`.
    pub fn projected_area(&self, w: DVec3) -> f64 {
        match &self.projection {
            Projection::Planar { normal } => self.area * normal.dot(w).max(0.0),
            Projection::Cluster(f) => f(w).max(0.0),
        }
    }

    /// The unit normal of a planar element.
    pub fn planar_normal(&self) -> Option<DVec3> {
        match self.projection {
            Projection::Planar { normal } => Some(normal),
            Projection::Cluster(_) => None,
        }
    }

    /// Centre and radius of a ball holding the element's domain.
    pub fn bounding_ball(&self) -> (DVec3, f64) {
        self.shape.ball()
    }
}

/// p ↦ outer(inner(p)).
fn compose(outer: &Affine2, inner: &Affine2) -> Affine2 {
    let [[a, b], [c, d]] = outer.linear;
    let [[e, f], [g, h]] = inner.linear;
    Affine2 {
        linear: [
            [a * e + b * g, a * f + b * h],
            [c * e + d * g, c * f + d * h],
        ],
        offset: outer.apply(inner.offset),
    }
}

/// The four sub-cells of a cell of `domain` (quadrants, or the midpoint children).
fn split(domain: Domain, cell: &Affine2) -> [Affine2; 4] {
    match domain {
        Domain::Rectangle => [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)].map(|(x, y)| {
            compose(
                cell,
                &Affine2 {
                    linear: [[0.5, 0.0], [0.0, 0.5]],
                    offset: [x, y],
                },
            )
        }),
        Domain::Triangle => TriangleChild::ALL.map(|c| compose(cell, &c.map())),
    }
}

/// The corners of a cell's domain in its own coordinates.
fn cell_corners(domain: Domain) -> &'static [[f64; 2]] {
    match domain {
        Domain::Rectangle => &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        Domain::Triangle => &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    }
}

/// Centre and radius of a ball holding a cell of `shape`.
fn cell_ball(shape: &ElementShape, cell: &Affine2) -> (DVec3, f64) {
    let pts: Vec<DVec3> = cell_corners(shape.domain())
        .iter()
        .map(|&p| shape.world(cell.apply(p)))
        .collect();
    let c = pts.iter().fold(DVec3::ZERO, |a, &p| a + p) / pts.len() as f64;
    let r = pts.iter().map(|&p| (p - c).length()).fold(0.0, f64::max);
    (c, r)
}

/// The receiver cells: the whole domain, split recursively where it is near the emitter.
fn receiver_cells(receiver: &Patch, emitter_ball: (DVec3, f64), splits: u32) -> Vec<Affine2> {
    let mut out = Vec::new();
    let mut stack = vec![(Affine2::IDENTITY, 0u32)];
    while let Some((cell, depth)) = stack.pop() {
        let (c, r) = cell_ball(&receiver.shape, &cell);
        let gap = (c - emitter_ball.0).length() - emitter_ball.1 - r;
        // Split a cell only while it is large against its distance to the emitter.
        if depth < splits && gap < NEAR_FACTOR * 2.0 * r {
            stack.extend(split(receiver.shape.domain(), &cell).map(|c| (c, depth + 1)));
        } else {
            out.push(cell);
        }
    }
    out
}

/// Clips a polygon to the open half-space (p − x)·n > 0 (Sutherland–Hodgman).
fn clip_to_front(polygon: &[DVec3], x: DVec3, n: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    let k = polygon.len();
    for i in 0..k {
        let (a, b) = (polygon[i], polygon[(i + 1) % k]);
        let (da, db) = ((a - x).dot(n), (b - x).dot(n));
        if da > 0.0 {
            out.push(a);
        }
        if (da > 0.0) != (db > 0.0) {
            let t = da / (da - db);
            if t.is_finite() {
                out.push(a + (b - a) * t);
            }
        }
    }
    out
}

/// One emitter node: weight (the weights sum to 1 over the element), world point, basis
/// values.
struct EmitterNode<R: Basis> {
    w: f64,
    y: DVec3,
    phi: R::Array<f64>,
}

/// The emitter's nodes, over the whole domain or split into sub-cells.
struct EmitterNodes<R: Basis> {
    nodes: Vec<EmitterNode<R>>,
}

impl<R: Basis> EmitterNodes<R> {
    /// The nodes over `emitter`'s domain split `splits` times; with `front` (a planar
    /// receiver's plane), each cell the plane cuts takes its nodes from the part in front of
    /// it, the only part the receiver sees.
    fn new(
        emitter: &Patch,
        order: usize,
        splits: u32,
        front: Option<(DVec3, DVec3)>,
        tolerance: f64,
    ) -> Self {
        let domain = emitter.shape.domain();
        let rules = CellRules::of(domain, order);
        let mut cells = vec![Affine2::IDENTITY];
        for _ in 0..splits {
            cells = cells.iter().flat_map(|c| split(domain, c)).collect();
        }
        let mut at = Vec::new();
        for cell in &cells {
            rules.cell_nodes(&emitter.shape, cell, front, tolerance, &mut at);
        }
        let nodes = at
            .into_iter()
            .map(|(p, w)| EmitterNode {
                w,
                y: emitter.node(p),
                phi: R::eval(domain, p),
            })
            .collect();
        EmitterNodes { nodes }
    }
}

/// Sees every node pair a coupling evaluates, so that the refinement oracle can bound the
/// transfer at the receiver's nodes with the coupling's own rays (`docs/MATH.md` "Oracle":
/// "reusing the coupling rays").
pub trait PairObserver {
    /// A receiver node x (world point) with its cubature weight w (a share of the receiver's
    /// area) and the irradiance basis values Φ_α(x) there; the emitter nodes seen from it
    /// follow.
    fn receiver_node(&mut self, x: DVec3, w: f64, phi: &[f64]);
    /// An emitter node y with its cubature weight w_q, seen from the last receiver node
    /// with the visibility τ(x, y) ∈ [0, 1] and the solid angle w_q Â_j(−ω) τ / r² it
    /// stands for there; `traced` is false (and τ = 0) when y lies behind the receiver's
    /// front and no ray was cast.
    fn emitter_node(&mut self, y: DVec3, w: f64, visibility: f64, solid_angle: f64, traced: bool);
}

/// An observer that ignores everything.
pub struct NoObserver;

impl PairObserver for NoObserver {
    fn receiver_node(&mut self, _: DVec3, _: f64, _: &[f64]) {}
    fn emitter_node(&mut self, _: DVec3, _: f64, _: f64, _: f64, _: bool) {}
}

/// The context of one coupling computation: the emitter's nodes (plain and near), the
/// visibility oracle and exclusion, the counters.
pub struct InnerIntegral<'a, R: Basis> {
    emitter: &'a Patch<'a>,
    far: EmitterNodes<R>,
    near: EmitterNodes<R>,
    ball: (DVec3, f64),
    /// The outline of a planar emitter, wound counter-clockwise around its front normal.
    polygon: Option<Vec<DVec3>>,
    /// A planar emitter's plane: a point of it and its unit front normal.
    plane: Option<(DVec3, DVec3)>,
    order: usize,
    visibility: &'a dyn Visibility,
    exclude: &'a Exclusion,
    near_field: NearField,
}

impl<'a, R: Basis> InnerIntegral<'a, R> {
    /// Prepares the inner integral over `emitter` with `order` Gauss points per axis and
    /// the dense solver's near-field treatment ([`NearField::DENSE`]).
    pub fn new(
        emitter: &'a Patch<'a>,
        order: usize,
        visibility: &'a dyn Visibility,
        exclude: &'a Exclusion,
    ) -> Self {
        Self::with_near_field(emitter, order, visibility, exclude, NearField::DENSE)
    }

    /// [`InnerIntegral::new`] with another near-field treatment.
    pub fn with_near_field(
        emitter: &'a Patch<'a>,
        order: usize,
        visibility: &'a dyn Visibility,
        exclude: &'a Exclusion,
        near_field: NearField,
    ) -> Self {
        InnerIntegral {
            emitter,
            far: EmitterNodes::new(emitter, order, 0, None, 0.0),
            near: EmitterNodes::new(emitter, order, near_field.emitter_splits, None, 0.0),
            order,
            ball: emitter.bounding_ball(),
            polygon: emitter.planar_normal().map(|_| {
                cell_corners(emitter.shape.domain())
                    .iter()
                    .map(|&p| emitter.shape.world(p))
                    .collect()
            }),
            plane: emitter.planar_normal().map(|n| {
                (
                    emitter.shape.world(cell_corners(emitter.shape.domain())[0]),
                    n,
                )
            }),
            visibility,
            exclude,
            near_field,
        }
    }

    /// The inner integral as `receiver` sees it: where a planar receiver's plane cuts the
    /// emitter, the emitter's nodes come from the part in front of that plane, the only part
    /// the receiver's points take light from (the cut of [`coupling_observed`]'s receiver
    /// cells, from the other side).
    pub fn seen_from(mut self, receiver: &Patch) -> Self {
        let Some(n) = receiver.front else {
            return self;
        };
        let o = receiver.shape.corners()[0];
        let tolerance = self.tolerance(receiver);
        // Most pairs are not cut: keep the nodes made already.
        if !crosses(
            &self.emitter.shape.corners().map(|c| (c - o).dot(n)),
            tolerance,
        ) {
            return self;
        }
        let (plane, splits) = (Some((o, n)), self.near_field.emitter_splits);
        self.far = EmitterNodes::new(self.emitter, self.order, 0, plane, tolerance);
        self.near = EmitterNodes::new(self.emitter, self.order, splits, plane, tolerance);
        self
    }

    /// How far a corner may lie behind a plane and still count as on it, for the cut cells:
    /// cluster frames come from single-precision boxes, so an element touching the other's
    /// plane (a wall under a ceiling light) reads a few 1e-8 of its size behind it.
    fn tolerance(&self, receiver: &Patch) -> f64 {
        1e-5 * (self.ball.1 + receiver.bounding_ball().1)
    }

    /// τ(x, y) over the part of the segment outside the receiver's and the emitter's boxes
    /// (the whole segment for planar elements).
    fn transmittance(
        &self,
        x: DVec3,
        y: DVec3,
        xf: glam::Vec3,
        receiver_shell: Option<&Shell>,
        counters: &mut RayCounters,
    ) -> f64 {
        let d = y - x;
        let start = receiver_shell
            .and_then(|s| s.towards(d).clip(x, d))
            .filter(|(t0, _)| *t0 <= 0.0)
            .map_or(0.0, |(_, t1)| t1);
        let end = self
            .emitter
            .shell
            .as_ref()
            .and_then(|s| s.towards(-d).clip(x, d))
            .filter(|(_, t1)| *t1 >= 1.0)
            .map_or(1.0, |(t0, _)| t0);
        if start <= 0.0 && end >= 1.0 {
            return f64::from(self.visibility.transmittance(
                xf,
                y.as_vec3(),
                self.exclude,
                counters,
            ));
        }
        if start >= end {
            return 1.0;
        }
        let (a, b) = (x + d * start, x + d * end);
        f64::from(
            self.visibility
                .transmittance(a.as_vec3(), b.as_vec3(), self.exclude, counters),
        )
    }

    /// ∫_{A_j} m(x, y) Φ_jβ(y) dA_y for every β: the irradiance vector at `x` due to each
    /// radiosity basis function of the emitter (W/m² per unit coefficient). With a planar
    /// receiver normal `n_x`, only emitter points in front of x count.
    pub fn at(&self, x: DVec3, n_x: Option<DVec3>, counters: &mut RayCounters) -> R::Array<DVec3> {
        self.at_observed(x, n_x, None, None, counters, &mut NoObserver)
    }

    /// The point of the emitter's domain where the ray from `x` along the irradiance vector
    /// `e` of its (clipped) outline `poly` meets its plane (the domain point nearest x when
    /// the ray runs along the plane).
    fn mean_source_point(&self, x: DVec3, e: DVec3, poly: &[DVec3]) -> DVec3 {
        let n = newell_normal(poly);
        let (d, h) = (
            e.normalize_or_zero(),
            poly.first().map_or(0.0, |p| (*p - x).dot(n)),
        );
        let along = d.dot(n);
        let hit = if along.abs() > 1e-12 * n.length() {
            x + d * (h / along)
        } else {
            x
        };
        self.emitter.shape.closest_point(hit)
    }

    /// [`InnerIntegral::at`], reporting every emitter node to `observer`.
    /// With `sh`, also the harmonics of the incident radiance per β
    /// (`docs/MATH.md` "Directional irradiance"): Σ_q s_q Y_lm(ω_q) Φ_jβ(y_q), s_q the node's
    /// radiance weight τ Â_j(−ω) w / (π r²), whose ω-weighted sum is the vector.
    pub fn at_observed(
        &self,
        x: DVec3,
        n_x: Option<DVec3>,
        receiver_shell: Option<&Shell>,
        mut sh: Option<&mut R::Array<[f64; SH_COUNT]>>,
        counters: &mut RayCounters,
        observer: &mut dyn PairObserver,
    ) -> R::Array<DVec3> {
        let mut inner = R::Array::<DVec3>::default();
        let near = is_near(self.ball, x);
        // A constant radiosity basis near a planar emitter needs only the visibility from
        // the nodes: its one term is Lambert's exact integral.
        let split_nodes = near && (R::N > 1 || self.polygon.is_none());
        let nodes = if split_nodes { &self.near } else { &self.far };
        let (mut vis_sum, mut w_sum) = (0.0f64, 0.0f64);
        // Σ_q w_q Â_q τ_q / r_q²: the solid angle the nodes say the emitter fills.
        let mut solid_angle = 0.0f64;
        let xf = x.as_vec3();
        for EmitterNode { w, y, phi } in &nodes.nodes {
            let r = *y - x;
            if n_x.is_some_and(|n| r.dot(n) <= 0.0) {
                observer.emitter_node(*y, *w, 0.0, 0.0, false);
                continue;
            }
            let len = r.length();
            if len == 0.0 {
                continue;
            }
            let p = self.emitter.projected_area(-r / len);
            let vis = self.transmittance(x, *y, xf, receiver_shell, counters);
            observer.emitter_node(*y, *w, vis, w * p.max(0.0) * vis / (len * len), true);
            vis_sum += w * vis;
            w_sum += w;
            if p <= 0.0 || vis <= 0.0 {
                continue;
            }
            let k = cluster_kernel(x, *y, w * p) * vis;
            solid_angle += w * p * vis / (len * len);
            for (acc, f) in inner.as_mut().iter_mut().zip(phi.as_ref()) {
                *acc += k * *f;
            }
            if let Some(sh) = sh.as_deref_mut() {
                let s = w * p * vis / (PI * len * len);
                let y = sh9(r / len);
                for (acc, f) in sh.as_mut().iter_mut().zip(phi.as_ref()) {
                    for (a, y) in acc.iter_mut().zip(y) {
                        *a += s * y * *f;
                    }
                }
            }
        }
        // A near receiver's few close nodes can claim more solid angle than the emitter's
        // bounding ball subtends (`docs/MATH.md` "The solid-angle bound"): the vector's and
        // the harmonics' inner integral are scaled down to that bound (the distribution of
        // directions kept).
        {
            let (c, radius) = self.ball;
            let d = (x - c).length();
            let bound = if d > radius {
                2.0 * PI * (1.0 - (1.0 - (radius / d).powi(2)).max(0.0).sqrt())
            } else {
                4.0 * PI
            };
            if solid_angle > bound {
                let scale = bound / solid_angle;
                if let Some(sh) = sh.as_deref_mut() {
                    for b in sh.as_mut() {
                        b.iter_mut().for_each(|v| *v *= scale);
                    }
                }
                for v in inner.as_mut() {
                    *v *= scale;
                }
            }
        }
        if let (true, Some(corners)) = (near, &self.polygon) {
            let poly = match n_x {
                Some(n) => clip_to_front(corners, x, n),
                None => corners.clone(),
            };
            let vis_mean = if w_sum > 0.0 { vis_sum / w_sum } else { 0.0 };
            // Φ_0 = 1: the constant term is the exact polygon integral — and so are its
            // harmonics (a few nodes of a large polygon just under x would weigh a 1/r² they
            // do not stand for).
            let exact = polygon_irradiance_vector(x, &poly);
            inner.as_mut()[0] = exact * vis_mean;
            if let Some(sh) = sh {
                let l = polygon_harmonics(x, &poly).map(|v| v * vis_mean);
                // The higher radiosity functions at the point the light's mean direction
                // comes from (one point: exact for the constant, first order for the rest),
                // not at nodes whose 1/r² the near receiver would magnify.
                let phi = R::eval(
                    self.emitter.shape.domain(),
                    self.emitter
                        .shape
                        .local(self.mean_source_point(x, exact, &poly)),
                );
                for (b, f) in sh.as_mut().iter_mut().zip(phi.as_ref()).skip(1) {
                    *b = l.map(|v| v * f);
                }
                sh.as_mut()[0] = l;
            }
        }
        inner
    }
}

/// The coupling coefficients K_{iα;jβ} (3.9) of `receiver` i and `emitter` j for the pair
/// (R, E), written row-major into `out` (index α·N_b + β; `out.len()` must be E::N·R::N).
/// `order` is the Gauss points per axis on both elements (at least E::CUBATURE_ORDER is
/// sensible). Returns nothing; counts rays in `counters`.
pub fn coupling<R: SubBasis<E>, E: Basis>(
    receiver: &Patch,
    inner: &InnerIntegral<'_, R>,
    order: usize,
    counters: &mut RayCounters,
    out: &mut [DVec3],
) {
    coupling_observed::<R, E>(receiver, inner, order, counters, out, None, &mut NoObserver);
}

/// [`coupling`], reporting every receiver node and every node pair to `observer`; with
/// `out_sh` (E::N·R::N entries, row-major like `out`), also the harmonic coupling
/// K^sh_{iα;jβ,lm}: the same integral of the radiance's Y_lm instead of its direction.
pub fn coupling_observed<R: SubBasis<E>, E: Basis>(
    receiver: &Patch,
    inner: &InnerIntegral<'_, R>,
    order: usize,
    counters: &mut RayCounters,
    out: &mut [DVec3],
    mut out_sh: Option<&mut [[f64; SH_COUNT]]>,
    observer: &mut dyn PairObserver,
) {
    debug_assert_eq!(out.len(), E::N * R::N);
    out.iter_mut().for_each(|k| *k = DVec3::ZERO);
    if let Some(o) = out_sh.as_deref_mut() {
        debug_assert_eq!(o.len(), E::N * R::N);
        o.fill([0.0; SH_COUNT]);
    }
    let mut inner_sh = R::Array::<[f64; SH_COUNT]>::default();
    let domain = receiver.shape.domain();
    let rules = CellRules::of(domain, order);
    let n_x = receiver.front;
    let tolerance = inner.tolerance(receiver);
    let mut nodes: Vec<DomainNode> = Vec::new();
    for cell in receiver_cells(receiver, inner.ball, inner.near_field.receiver_splits) {
        // A cell cut by a planar emitter's plane takes its nodes from the part in front.
        nodes.clear();
        rules.cell_nodes(&receiver.shape, &cell, inner.plane, tolerance, &mut nodes);
        for &(p, w) in &nodes {
            let x = receiver.node(p);
            let phi = E::eval(domain, p);
            observer.receiver_node(x, w, phi.as_ref());
            let want_sh = out_sh.is_some();
            if want_sh {
                inner_sh = R::Array::<[f64; SH_COUNT]>::default();
            }
            let v = inner.at_observed(
                x,
                n_x,
                receiver.shell.as_ref(),
                want_sh.then_some(&mut inner_sh),
                counters,
                observer,
            );
            for (a, fa) in phi.as_ref().iter().enumerate() {
                for (b, vb) in v.as_ref().iter().enumerate() {
                    out[a * R::N + b] += *vb * (w * fa);
                }
            }
            if let Some(o) = out_sh.as_deref_mut() {
                for (a, fa) in phi.as_ref().iter().enumerate() {
                    for (b, sb) in inner_sh.as_ref().iter().enumerate() {
                        for (acc, s) in o[a * R::N + b].iter_mut().zip(sb) {
                            *acc += s * (w * fa);
                        }
                    }
                }
            }
        }
    }
}
