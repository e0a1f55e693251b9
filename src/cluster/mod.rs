//! Face cluster hierarchy (report §3.1, §4; `docs/MATH.md` "Cluster construction", "Element
//! frames"): greedy dual-edge contraction into a binary tree of face clusters per model, each
//! with an oriented box, areas, projected-area bounds and material bounds, stored in compact
//! depth-first tables.
//!
//! A hierarchy lives in its model's space; an instance's similarity x ↦ sRx + t maps it to
//! the world: areas, Σ A_k n_k and D^± scale by s², frames rotate, boxes scale by s.
//!
//! ```
//! # use hofcr::cluster::{ClusterHierarchy, ClusterWeights};
//! # use hofcr::mesh::{Material, Mesh, MeshParts};
//! # use glam::Vec3;
//! let parts = MeshParts {
//!     positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
//!     triangles: vec![[0, 1, 2], [1, 3, 2]],
//!     triangle_materials: vec![0, 0],
//!     materials: vec![Material::default_grey()],
//!     ..MeshParts::default()
//! };
//! let mesh = Mesh::new(&hofcr::error::Source("square".into()), parts)?;
//! let h = ClusterHierarchy::build(&mesh, &ClusterWeights::default())?;
//! let root = h.root();
//! assert_eq!(h.face_range(root).len(), 2);
//! assert!((h.area(root) - 1.0).abs() < 1e-6);
//! # Ok::<(), hofcr::Error>(())
//! ```

mod build;
mod memory_check;
mod obb;
mod outline;
mod projected_area;
mod quadric;
pub(crate) mod tables;

pub use build::MergeTree;
pub use memory_check::{
    CLUSTERING_BYTES_PER_TRIANGLE, available_memory_bytes, check_clustering_memory,
};
pub use obb::{Obb, P2, Rect2, convex_hull, min_area_rect, rect_along};
pub use outline::Outline;
pub use projected_area::ProjectedArea;
pub use quadric::CostTerms;
pub use tables::CLOSED_RATIO;

use crate::error::{Error, Result};
use crate::mesh::{Mesh, Rgb, Scene};
use crate::storage::Table;
use glam::{DVec3, Quat, Vec3};
use serde::Serialize;
use std::ops::Range;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;
use tables::{NONE, Node, face_materials};

/// The weights of the three contraction cost terms (`docs/MATH.md` "Cluster construction",
/// `--cluster-weights P,O,S`):
///
/// cost = P · planarity + O · orientation + S · shape + ln(A / A_model)
///        + ln 2 · max(0, d − 2 log₂ n)
///
/// with planarity = mean squared corner-to-plane distance / A, orientation = area-weighted
/// mean of (1 − n·n_f)² (n the best-fit normal), shape = (γ − max(γ₁, γ₂)) / γ,
/// γ = P²/(4πA); every term is dimensionless, so the hierarchy does not change when the
/// mesh is scaled by a power of two.
///
/// The last term is a fixed balance term, not in Garland et al.: without it the shape term
/// is negative whenever a triangle joins a compact blob, so on finely tessellated smooth
/// surfaces (where planarity and orientation are ~0) the greedy order feeds triangles one
/// by one into growing blobs — a 1M-triangle torus gave a tree 5 110 deep. With it,
/// doubling a cluster costs ln 2 ≈ 0.69, merges proceed roughly level by level and the
/// depth stays O(log N) on most meshes.
///
/// The last, the depth term, is not in Garland et al. either: d is the depth the merged
/// cluster's tree would have and n its faces. The balance term prices a merge by its area
/// alone, so a big cluster could take small neighbours one by one at no extra cost: a
/// smooth 99K-triangle UV sphere (slivers at its poles) gave a tree 344 deep, a bumpy one
/// 65. A merge beyond twice a balanced tree's depth now pays ln 2 per level, what doubling
/// its area costs: 38 and 49 levels (the Venus 33 → 31). The proximity phase, joining a
/// scan's loose pieces, doubles its gap cost per such level (the dragon 84 → 54; `docs/MATH.md`
/// "Cluster balance and depth").
///
/// Defaults P = 1000, O = 100, S = 1, chosen so that all three terms matter: measured on
/// the Venus (median weighted terms per merge), planarity is 0.2–0.6 from 4 to 512 faces,
/// orientation grows from 0.006 at 16 faces to 0.6 at 2 048, shape stays 0.13 — all of the
/// order of the level spacing 0.69. (Theory for a cluster of angular extent θ on a sphere:
/// planarity ≈ θ²/150, orientation ≈ θ⁴/12, shape O(0.1).)
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ClusterWeights {
    /// Weight of the planarity term.
    pub planarity: f64,
    /// Weight of the orientation term.
    pub orientation: f64,
    /// Weight of the shape (compactness) term.
    pub shape: f64,
}

impl Default for ClusterWeights {
    /// P = 1000, O = 100, S = 1: see the type's documentation.
    fn default() -> Self {
        ClusterWeights {
            planarity: 1000.0,
            orientation: 100.0,
            shape: 1.0,
        }
    }
}

impl ClusterWeights {
    /// The weighted cost P · planarity + O · orientation + S · shape (without the balance
    /// term).
    pub fn combine(&self, t: &CostTerms) -> f64 {
        self.planarity * t.planarity + self.orientation * t.orientation + self.shape * t.shape
    }
}

impl FromStr for ClusterWeights {
    type Err = Error;

    /// Parses `P,O,S`: three finite, non-negative numbers, not all zero.
    fn from_str(s: &str) -> Result<Self> {
        let bad = |why: &str| {
            Error::setting(
                "cluster_weights",
                format!(
                    "'{s}': {why} (expected P,O,S: three non-negative numbers, e.g. 1000,100,1)"
                ),
            )
        };
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad(&format!("{} values given", parts.len())));
        }
        let mut w = [0.0f64; 3];
        for (k, p) in parts.iter().enumerate() {
            let v: f64 = p
                .parse()
                .map_err(|_| bad(&format!("'{p}' is not a number")))?;
            if !v.is_finite() || v < 0.0 {
                return Err(bad(&format!("'{p}' must be finite and ≥ 0")));
            }
            w[k] = v;
        }
        if w.iter().all(|&v| v == 0.0) {
            return Err(bad("the weights are all zero"));
        }
        Ok(ClusterWeights {
            planarity: w[0],
            orientation: w[1],
            shape: w[2],
        })
    }
}

/// A cluster of one model's hierarchy. Ids below [`ClusterHierarchy::internal_count`] are
/// internal clusters in depth-first preorder (the root is 0); the others are leaves, one
/// per triangle, in the order of [`ClusterHierarchy::faces`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct ClusterId(pub u32);

/// Minimum, maximum and area-averaged reflectance and emittance of a cluster's faces
/// (report §4), per-vertex colours included.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct MaterialBounds {
    /// Smallest reflectance per channel.
    pub reflectance_min: Rgb,
    /// Largest reflectance per channel.
    pub reflectance_max: Rgb,
    /// Σ A_k ρ_k / A.
    pub reflectance_mean: Rgb,
    /// Smallest emittance per channel (W/m²).
    pub emittance_min: Rgb,
    /// Largest emittance per channel (W/m²).
    pub emittance_max: Rgb,
    /// Σ A_k e_k / A (W/m²).
    pub emittance_mean: Rgb,
}

impl MaterialBounds {
    /// The bounds of a constant material.
    pub fn uniform(reflectance: Rgb, emittance: Rgb) -> MaterialBounds {
        MaterialBounds {
            reflectance_min: reflectance,
            reflectance_max: reflectance,
            reflectance_mean: reflectance,
            emittance_min: emittance,
            emittance_max: emittance,
            emittance_mean: emittance,
        }
    }
}

/// The face cluster hierarchy of one model: a binary tree whose leaves are its triangles,
/// stored as depth-first tables (report §4).
///
/// The big tables are [`Table`]s: owned by the heap when built, borrowed from the mapping
/// when opened from a `.hfc` file ([`crate::model::read_hfc`]); either way a clone shares them.
#[derive(Clone, Debug, PartialEq)]
pub struct ClusterHierarchy {
    pub(crate) nodes: Table<Node>,
    pub(crate) faces: Table<u32>,
    pub(crate) leaf_parent: Table<u32>,
    pub(crate) triangles: Table<[u32; 3]>,
    pub(crate) vertices: Table<Vec3>,
    pub(crate) face_material: Table<u32>,
    pub(crate) materials: Vec<(Rgb, Rgb)>,
    pub(crate) vertex_reflectance: Option<Table<Rgb>>,
    pub(crate) summaries: Table<MaterialBounds>,
    pub(crate) depth: u32,
}

/// A hierarchy that came with its model (from a `.hfc` file), and the weights it was built
/// with: [`build_scene`] reuses it instead of building one when the weights asked for are
/// the same. It must be the hierarchy of the model's mesh.
#[derive(Clone, Debug)]
pub struct PrebuiltHierarchy {
    /// The cost weights it was built with.
    pub weights: ClusterWeights,
    /// The hierarchy (shared; its tables may borrow from a mapped file).
    pub hierarchy: Arc<ClusterHierarchy>,
}

/// Statistics of building every model of a scene (`hofcr cluster --stats`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClusterStats {
    /// Triangles over all models (each model once, however many instances).
    pub triangles: usize,
    /// Clusters over all models, leaves included (2N − 1 per model of N triangles).
    pub clusters: usize,
    /// The deepest leaf's depth (root = 0) over all models.
    pub depth: u32,
    /// Wall-clock seconds for building all hierarchies (a prebuilt hierarchy reused from a
    /// `.hfc` file costs nothing here).
    pub seconds: f64,
    /// Bytes of the tables of all models.
    pub model_bytes: usize,
    /// model_bytes / triangles.
    pub bytes_per_triangle: f64,
}

/// Builds the hierarchy of every model of `scene` (one per `scene.models[i]`, shared by its
/// instances), calling `progress(done, total)` with triangles as the unit. A model whose
/// entry of `prebuilt` (indexed like `scene.models`; missing entries are `None`) is a
/// [`PrebuiltHierarchy`] built with the same `weights` is not rebuilt: its hierarchy is
/// shared (a clone of its tables, no copy).
pub fn build_scene(
    scene: &Scene,
    prebuilt: &[Option<PrebuiltHierarchy>],
    weights: &ClusterWeights,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<ClusterHierarchy>, ClusterStats)> {
    let start = Instant::now();
    let total: usize = scene.models.iter().map(|m| m.mesh.triangle_count()).sum();
    let mut offset = 0;
    let mut out = Vec::with_capacity(scene.models.len());
    for (i, m) in scene.models.iter().enumerate() {
        let n = m.mesh.triangle_count();
        let h = match prebuilt.get(i).and_then(Option::as_ref) {
            Some(p) if p.weights == *weights => {
                progress(offset + n, total);
                ClusterHierarchy::clone(&p.hierarchy)
            }
            _ => ClusterHierarchy::build_with_progress(&m.mesh, weights, &mut |d, t| {
                progress(offset + d * n / t.max(1), total)
            })?,
        };
        offset += n;
        out.push(h);
    }
    let model_bytes: usize = out.iter().map(ClusterHierarchy::model_bytes).sum();
    let stats = ClusterStats {
        triangles: total,
        clusters: out.iter().map(ClusterHierarchy::len).sum(),
        depth: out.iter().map(ClusterHierarchy::depth).max().unwrap_or(0),
        seconds: start.elapsed().as_secs_f64(),
        model_bytes,
        bytes_per_triangle: model_bytes as f64 / total.max(1) as f64,
    };
    Ok((out, stats))
}

/// The largest model the 32-bit cluster ids can address (2N − 1 ids).
pub const MAX_TRIANGLES: usize = (u32::MAX / 2) as usize;

impl ClusterHierarchy {
    /// Builds the hierarchy of `mesh` by greedy dual-edge contraction (`docs/MATH.md` "Cluster
    /// construction"). O(N log N), deterministic, and bitwise the same for the mesh scaled
    /// by any power of two.
    pub fn build(mesh: &Mesh, weights: &ClusterWeights) -> Result<ClusterHierarchy> {
        Self::build_with_progress(mesh, weights, &mut |_, _| {})
    }

    /// [`ClusterHierarchy::build`], calling `progress(done, total)` now and then (total =
    /// the triangle count; done reaches it at the end).
    pub fn build_with_progress(
        mesh: &Mesh,
        weights: &ClusterWeights,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<ClusterHierarchy> {
        let (tree, _) = Self::merge_tree(mesh, weights, progress, false)?;
        let h = tables::layout(mesh, &tree);
        progress(mesh.triangle_count(), mesh.triangle_count());
        Ok(h)
    }

    /// The raw merge tree of the contraction, and with `record` the cost terms of each
    /// accepted merge in order (for studying the weights). Progress counts merges as
    /// 90% of the triangle count.
    pub fn merge_tree(
        mesh: &Mesh,
        weights: &ClusterWeights,
        progress: &mut dyn FnMut(usize, usize),
        record: bool,
    ) -> Result<(MergeTree, Option<Vec<CostTerms>>)> {
        let n = mesh.triangle_count();
        if n > MAX_TRIANGLES {
            return Err(Error::Option(format!(
                "model '{}' has {n} triangles; the cluster hierarchy holds at most {MAX_TRIANGLES}",
                mesh.name()
            )));
        }
        for (name, w) in [
            ("planarity", weights.planarity),
            ("orientation", weights.orientation),
            ("shape", weights.shape),
        ] {
            if !w.is_finite() || w < 0.0 {
                return Err(Error::Option(format!(
                    "cluster weight {name} = {w} must be finite and ≥ 0"
                )));
            }
        }
        let mut scaled = |d: usize, t: usize| progress(d * (n - n / 10) / t.max(1), n);
        Ok(build::contract(mesh, weights, &mut scaled, record))
    }

    /// True when the tables borrow from a memory-mapped `.hfc` file
    /// ([`crate::model::read_hfc`]).
    pub fn is_mapped(&self) -> bool {
        self.nodes.is_mapped() || self.faces.is_mapped()
    }

    /// Number of clusters, leaves included (2N − 1).
    pub fn len(&self) -> usize {
        self.nodes.len() + self.faces.len()
    }

    /// Never true: a mesh has at least one triangle.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Number of internal clusters (N − 1).
    pub fn internal_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of triangles (leaves).
    pub fn triangle_count(&self) -> usize {
        self.faces.len()
    }

    /// The depth of the deepest leaf (root = 0).
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// The root: the model's top-level cluster (report §3.4.1).
    pub fn root(&self) -> ClusterId {
        ClusterId(0)
    }

    /// The roots of this model (one); a scene's top-level clusters are its models' roots.
    pub fn roots(&self) -> &'static [ClusterId] {
        &[ClusterId(0)]
    }

    /// True when `id` is a leaf (one triangle).
    pub fn is_leaf(&self, id: ClusterId) -> bool {
        id.0 as usize >= self.nodes.len()
    }

    fn node(&self, id: ClusterId) -> Option<&Node> {
        self.nodes.get(id.0 as usize)
    }

    /// The face position of a leaf (its index into [`ClusterHierarchy::faces`]).
    fn leaf_pos(&self, id: ClusterId) -> usize {
        id.0 as usize - self.nodes.len()
    }

    /// The leaf cluster of face position `pos` (0 ≤ pos < N).
    pub fn leaf(&self, pos: usize) -> ClusterId {
        ClusterId((self.nodes.len() + pos) as u32)
    }

    /// The two children of an internal cluster, `None` for a leaf.
    pub fn children(&self, id: ClusterId) -> Option<[ClusterId; 2]> {
        self.node(id).map(|n| n.children.map(ClusterId))
    }

    /// The parent, `None` for the root.
    pub fn parent(&self, id: ClusterId) -> Option<ClusterId> {
        let p = match self.node(id) {
            Some(n) => n.parent,
            None => self.leaf_parent[self.leaf_pos(id)],
        };
        (p != NONE).then_some(ClusterId(p))
    }

    /// The cluster's faces as a contiguous range of positions into
    /// [`ClusterHierarchy::faces`] (depth-first order: a child's range lies inside its
    /// parent's).
    pub fn face_range(&self, id: ClusterId) -> Range<usize> {
        match self.node(id) {
            Some(n) => n.first_face as usize..(n.first_face + n.face_count) as usize,
            None => {
                let p = self.leaf_pos(id);
                p..p + 1
            }
        }
    }

    /// For each face position, the mesh's triangle index (the triangle table's order).
    pub fn faces(&self) -> &[u32] {
        &self.faces
    }

    /// The triangle table in face-position order (vertex indices into
    /// [`ClusterHierarchy::vertices`], which is the mesh's vertex list).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The vertex table.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    fn leaf_corners(&self, pos: usize) -> [Vec3; 3] {
        self.triangles[pos].map(|v| self.vertices[v as usize])
    }

    /// The area vector of the triangle at face position `pos`, computed in f64 exactly as
    /// [`Mesh::area_vector`] does.
    pub fn face_area_vector(&self, pos: usize) -> DVec3 {
        let [a, b, c] = self.leaf_corners(pos).map(Vec3::as_dvec3);
        0.5 * (b - a).cross(c - a)
    }

    fn leaf_box(&self, pos: usize) -> (Obb, Quat) {
        let c = self.leaf_corners(pos);
        let a = self.face_area_vector(pos);
        let centroid = c.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / 3.0;
        obb::fit_box(&c, a.normalize(), centroid, &mut Vec::with_capacity(3))
    }

    /// The oriented box (its mid-rectangle is the element frame of `docs/MATH.md`).
    pub fn obb(&self, id: ClusterId) -> Obb {
        match self.node(id) {
            Some(n) => {
                let q = Quat::from_array(n.frame);
                Obb {
                    centre: Vec3::from_array(n.centre),
                    axes: obb::frame_axes(q),
                    half: Vec3::from_array(n.half),
                    mid_offset: n.mid_offset,
                }
            }
            None => self.leaf_box(self.leaf_pos(id)).0,
        }
    }

    /// A = Σ_k A_k (m²).
    pub fn area(&self, id: ClusterId) -> f64 {
        match self.node(id) {
            Some(n) => f64::from(n.area),
            None => self.face_area_vector(self.leaf_pos(id)).length(),
        }
    }

    /// Σ_k A_k n_k, whose length is A_n (3.1) and whose direction is the unnormalised
    /// cluster normal of `docs/MATH.md` times A.
    pub fn area_normal(&self, id: ClusterId) -> DVec3 {
        match self.node(id) {
            Some(n) => Vec3::from_array(n.area_normal).as_dvec3(),
            None => self.face_area_vector(self.leaf_pos(id)),
        }
    }

    /// A_n = |Σ_k A_k n_k| (3.1), ≤ A.
    pub fn normal_area(&self, id: ClusterId) -> f64 {
        self.area_normal(id).length()
    }

    /// The projected-area summary: A, Σ A_k n_k, the box axes and D^±_j (3.3).
    pub fn projected(&self, id: ClusterId) -> ProjectedArea {
        match self.node(id) {
            Some(n) => ProjectedArea {
                area: f64::from(n.area),
                area_normal: Vec3::from_array(n.area_normal).as_dvec3(),
                axes: obb::frame_axes(Quat::from_array(n.frame)).map(Vec3::as_dvec3),
                d_plus: n.d_plus.map(f64::from),
                d_minus: n.d_minus.map(f64::from),
            },
            None => {
                let pos = self.leaf_pos(id);
                let a = self.face_area_vector(pos);
                let axes = self.leaf_box(pos).0.axes.map(Vec3::as_dvec3);
                let (d_plus, d_minus) = ProjectedArea::samples(&[a], axes);
                ProjectedArea {
                    area: a.length(),
                    area_normal: a,
                    axes,
                    d_plus,
                    d_minus,
                }
            }
        }
    }

    /// D⁺_j = Σ_k A_k (n_k·u_j)⁺ for the three box axes (3.3).
    pub fn d_plus(&self, id: ClusterId) -> [f64; 3] {
        self.projected(id).d_plus
    }

    /// D⁻_j = Σ_k A_k (−n_k·u_j)⁺ for the three box axes (3.3).
    pub fn d_minus(&self, id: ClusterId) -> [f64; 3] {
        self.projected(id).d_minus
    }

    /// The box's surface area 2(ab + bc + ca).
    pub fn box_surface_area(&self, id: ClusterId) -> f64 {
        self.obb(id).surface_area()
    }

    /// The lower bound (3.2) of the projected area in the unit direction `w`.
    pub fn projected_area_lower(&self, id: ClusterId, w: DVec3) -> f64 {
        self.projected(id).lower(w)
    }

    /// The upper bound (3.3) of the projected area in the unit direction `w`.
    pub fn projected_area_upper(&self, id: ClusterId, w: DVec3) -> f64 {
        self.projected(id).upper(w)
    }

    /// The energy-preserving estimate Â(w) of `docs/MATH.md` (see [`ProjectedArea::estimate`]).
    pub fn projected_area_estimate(&self, id: ClusterId, w: DVec3) -> f64 {
        self.projected(id).estimate(w)
    }

    /// Minimum, maximum and area-averaged reflectance and emittance.
    pub fn materials(&self, id: ClusterId) -> MaterialBounds {
        match self.node(id) {
            Some(n) => self.summaries[n.material as usize],
            None => {
                let pos = self.leaf_pos(id);
                face_materials(
                    self.materials[self.face_material[pos] as usize],
                    self.triangles[pos],
                    self.vertex_reflectance.as_deref(),
                )
            }
        }
    }

    /// The bytes of all tables: cluster, triangle, vertex, face map, leaf parents, face
    /// materials, material table, vertex colours and material bounds.
    pub fn model_bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.len() * size_of::<Node>()
            + self.faces.len() * 4
            + self.leaf_parent.len() * 4
            + self.triangles.len() * 12
            + self.vertices.len() * 12
            + self.face_material.len() * 4
            + self.materials.len() * size_of::<(Rgb, Rgb)>()
            + self.vertex_reflectance.as_ref().map_or(0, |v| v.len() * 12)
            + self.summaries.len() * size_of::<MaterialBounds>()
    }

    /// The cluster's planarity term: mean squared distance of its face corners to their
    /// best-fit plane, divided by its area (dimensionless; 0 for a planar cluster).
    pub fn planarity(&self, id: ClusterId) -> f64 {
        let mut q: Option<quadric::ClusterQuadric> = None;
        let origin = self.obb(id).centre.as_dvec3();
        for pos in self.face_range(id) {
            let c = self.leaf_corners(pos).map(|p| p.as_dvec3() - origin);
            let f = quadric::ClusterQuadric::triangle(c, self.face_area_vector(pos));
            q = Some(match q {
                Some(q) => q.merge(&f, 0.0),
                None => f,
            });
        }
        // A cluster has at least one face.
        q.map_or(0.0, |q| q.fit_plane().1)
    }
}
