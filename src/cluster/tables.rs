//! The compact depth-first tables of a model's hierarchy (report §4): a cluster table of
//! the internal nodes in depth-first preorder (children next to their parents), a triangle
//! table in the same order (every cluster's faces one contiguous range) and the vertex
//! table. Leaves are not full nodes: their box, areas and materials are derived from their
//! triangle when asked.

use super::build::MergeTree;
use super::obb::{Obb, fit_box, round_up};
use super::projected_area::ProjectedArea;
use super::quadric::{Sym3, outer, smallest_eigen};
use super::{ClusterHierarchy, MaterialBounds};
use crate::mesh::{Mesh, Rgb};
use glam::{DVec3, Quat, Vec3};
use rayon::prelude::*;

/// No parent (the root).
pub(crate) const NONE: u32 = u32::MAX;

/// Below this |Σ A_k n_k| / A the cluster is treated as closed and its z axis is the
/// smallest-variance PCA axis (`docs/MATH.md` "Element frames").
pub const CLOSED_RATIO: f64 = 1e-3;

/// One internal cluster: 108 bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(crate) struct Node {
    /// Cluster ids of the two children.
    pub children: [u32; 2],
    /// Internal index of the parent, [`NONE`] at the root.
    pub parent: u32,
    /// First face position of the contiguous range.
    pub first_face: u32,
    /// Number of faces.
    pub face_count: u32,
    /// Index into the material-bounds table.
    pub material: u32,
    /// The box frame as a unit quaternion (axes = q·x, q·y, q·z).
    pub frame: [f32; 4],
    pub centre: [f32; 3],
    pub half: [f32; 3],
    pub mid_offset: f32,
    pub area: f32,
    pub area_normal: [f32; 3],
    pub d_plus: [f32; 3],
    pub d_minus: [f32; 3],
}

/// The values of one face that its parent's sums are made from.
#[derive(Clone, Copy)]
struct FaceData {
    area_vector: DVec3,
    area: f64,
    centroid: DVec3,
    bounds: MaterialBounds,
}

/// The material bounds of one triangle: corners' reflectance (vertex colours where the
/// mesh has them; their mean is the triangle's area average) and its material's emittance.
pub(super) fn face_materials(
    material: (Rgb, Rgb),
    corners: [u32; 3],
    vertex_reflectance: Option<&[Rgb]>,
) -> MaterialBounds {
    let (rho, e) = material;
    match vertex_reflectance {
        None => MaterialBounds::uniform(rho, e),
        Some(vr) => {
            let c = corners.map(|v| vr[v as usize]);
            let f = |g: fn(f32, f32) -> f32| {
                Rgb(std::array::from_fn(|k| {
                    g(g(c[0].0[k], c[1].0[k]), c[2].0[k])
                }))
            };
            let mean = Rgb(std::array::from_fn(|k| {
                (c[0].0[k] + c[1].0[k] + c[2].0[k]) / 3.0
            }));
            MaterialBounds {
                reflectance_min: f(f32::min),
                reflectance_max: f(f32::max),
                reflectance_mean: mean,
                emittance_min: e,
                emittance_max: e,
                emittance_mean: e,
            }
        }
    }
}

/// Lays out the merge tree depth-first and computes every internal cluster's box, areas,
/// projected-area samples and material bounds.
pub(super) fn layout(mesh: &Mesh, tree: &MergeTree) -> ClusterHierarchy {
    let n = tree.leaves;
    let internal = tree.merges.len();
    let mut nodes = vec![Node::default(); internal];
    let mut faces: Vec<u32> = Vec::with_capacity(n);
    let mut leaf_parent = vec![NONE; n];
    let mut depth = 0u32;
    // Preorder with an explicit stack: (tree node, parent internal index, depth).
    let mut internal_of = Vec::with_capacity(internal);
    let mut stack = vec![(tree.root(), NONE, 0u32)];
    while let Some((t, parent, d)) = stack.pop() {
        depth = depth.max(d);
        if (t as usize) < n {
            let pos = faces.len();
            faces.push(t);
            leaf_parent[pos] = parent;
            if parent != NONE {
                set_child(&mut nodes[parent as usize], (internal + pos) as u32);
            }
            continue;
        }
        let i = internal_of.len() as u32;
        internal_of.push(t);
        nodes[i as usize] = Node {
            parent,
            first_face: faces.len() as u32,
            children: [NONE; 2],
            ..Node::default()
        };
        if parent != NONE {
            set_child(&mut nodes[parent as usize], i);
        }
        let [l, r] = tree.merges[t as usize - n];
        stack.push((r, i, d + 1));
        stack.push((l, i, d + 1));
    }

    let tris = mesh.triangles();
    let vr = mesh.vertex_reflectance();
    let mats: Vec<(Rgb, Rgb)> = mesh
        .materials()
        .iter()
        .map(|m| (m.reflectance, m.emittance))
        .collect();
    let face_material: Vec<u32> = faces
        .iter()
        .map(|&t| mesh.triangle_materials()[t as usize])
        .collect();
    let triangles: Vec<[u32; 3]> = faces.iter().map(|&t| tris[t as usize]).collect();
    let corners: Vec<[Vec3; 3]> = faces
        .par_iter()
        .map(|&t| mesh.corners(t as usize))
        .collect();
    let area_vectors: Vec<DVec3> = faces
        .par_iter()
        .map(|&t| mesh.area_vector(t as usize))
        .collect();
    // A leaf's sums, made when its parent is summed rather than stored for every face.
    let face_data = |pos: usize| {
        let c = corners[pos];
        let area_vector = area_vectors[pos];
        FaceData {
            area_vector,
            area: area_vector.length(),
            centroid: (c[0].as_dvec3() + c[1].as_dvec3() + c[2].as_dvec3()) / 3.0,
            bounds: face_materials(mats[face_material[pos] as usize], triangles[pos], vr),
        }
    };

    // Bottom-up sums: children follow their parent in preorder, so reverse preorder sees
    // both children before the parent.
    let mut sums: Vec<Sums> = vec![Sums::default(); internal];
    for i in (0..internal).rev() {
        let mut s = Sums::default();
        let mut count = 0u32;
        for c in nodes[i].children {
            let (cs, cc) = if (c as usize) < internal {
                (sums[c as usize], nodes[c as usize].face_count)
            } else {
                (
                    Sums::of_face(
                        &face_data(c as usize - internal),
                        face_material[c as usize - internal],
                    ),
                    1,
                )
            };
            s = if count == 0 { cs } else { s.add(&cs) };
            count += cc;
        }
        nodes[i].face_count = count;
        sums[i] = s;
    }
    let mut summaries: Vec<MaterialBounds> = if vr.is_none() {
        mats.iter()
            .map(|&(rho, e)| MaterialBounds::uniform(rho, e))
            .collect()
    } else {
        Vec::new()
    };
    for i in 0..internal {
        let s = &sums[i];
        nodes[i].material = match (vr, s.material) {
            (None, Some(m)) => m,
            _ => {
                summaries.push(s.bounds_mean());
                (summaries.len() - 1) as u32
            }
        };
    }

    let geo: Vec<(Obb, Quat, [f64; 3], [f64; 3])> = (0..internal)
        .into_par_iter()
        .map_init(Vec::new, |scratch, i| {
            let (f0, fc) = (nodes[i].first_face as usize, nodes[i].face_count as usize);
            let pts = corners[f0..f0 + fc].as_flattened();
            let s = &sums[i];
            let centroid = s.area_centroid / s.area;
            let z = cluster_axis(s.area_normal, s.area, pts);
            let (obb, q) = fit_box(pts, z, centroid, scratch);
            let axes = obb.axes.map(Vec3::as_dvec3);
            let (dp, dm) = ProjectedArea::samples(&area_vectors[f0..f0 + fc], axes);
            (obb, q, dp, dm)
        })
        .collect();
    for (i, (obb, q, dp, dm)) in geo.into_iter().enumerate() {
        let nd = &mut nodes[i];
        nd.frame = q.to_array();
        nd.centre = obb.centre.to_array();
        nd.half = obb.half.to_array();
        nd.mid_offset = obb.mid_offset;
        nd.area = sums[i].area as f32;
        nd.area_normal = sums[i].area_normal.as_vec3().to_array();
        // Rounded up: (3.3) stays an upper bound after the f32 storage.
        nd.d_plus = dp.map(round_up);
        nd.d_minus = dm.map(round_up);
    }
    drop(internal_of);
    ClusterHierarchy {
        nodes: nodes.into(),
        faces: faces.into(),
        leaf_parent: leaf_parent.into(),
        triangles: triangles.into(),
        // Shared with the mesh, not copied.
        vertices: mesh.positions_table().clone(),
        face_material: face_material.into(),
        materials: mats,
        vertex_reflectance: mesh.vertex_reflectance_table().cloned(),
        summaries: summaries.into(),
        depth,
    }
}

fn set_child(node: &mut Node, child: u32) {
    if node.children[0] == NONE {
        node.children[0] = child;
    } else {
        node.children[1] = child;
    }
}

/// The z axis of a cluster (`docs/MATH.md` "Element frames"): Σ A_k n_k normalised, or, when
/// |Σ A_k n_k| < 10⁻³ A (closed clusters), the smallest-variance axis of its face corners.
pub(super) fn cluster_axis(area_normal: DVec3, area: f64, pts: &[Vec3]) -> DVec3 {
    let l = area_normal.length();
    if l >= CLOSED_RATIO * area && l > 0.0 {
        return area_normal / l;
    }
    let mean = pts.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / pts.len() as f64;
    let mut cov: Sym3 = [0.0; 6];
    for p in pts {
        let o = outer(p.as_dvec3() - mean, 1.0);
        for k in 0..6 {
            cov[k] += o[k];
        }
    }
    match smallest_eigen(&cov) {
        (_, Some(v)) => v,
        // A sphere-like cluster has no preferred axis: any fixed one will do.
        (_, None) => {
            if l > 0.0 {
                area_normal / l
            } else {
                DVec3::Z
            }
        }
    }
}

/// Sums over a cluster's faces.
#[derive(Clone, Copy, Default)]
struct Sums {
    area: f64,
    area_normal: DVec3,
    area_centroid: DVec3,
    rho: [f64; 3],
    e: [f64; 3],
    rho_min: Rgb,
    rho_max: Rgb,
    e_min: Rgb,
    e_max: Rgb,
    /// The one material of all faces, if there is one.
    material: Option<u32>,
}

impl Sums {
    fn of_face(d: &FaceData, material: u32) -> Sums {
        let b = &d.bounds;
        Sums {
            area: d.area,
            area_normal: d.area_vector,
            area_centroid: d.centroid * d.area,
            rho: b.reflectance_mean.0.map(|v| f64::from(v) * d.area),
            e: b.emittance_mean.0.map(|v| f64::from(v) * d.area),
            rho_min: b.reflectance_min,
            rho_max: b.reflectance_max,
            e_min: b.emittance_min,
            e_max: b.emittance_max,
            material: Some(material),
        }
    }

    fn add(&self, o: &Sums) -> Sums {
        let lo = |a: Rgb, b: Rgb| Rgb(std::array::from_fn(|k| a.0[k].min(b.0[k])));
        let hi = |a: Rgb, b: Rgb| Rgb(std::array::from_fn(|k| a.0[k].max(b.0[k])));
        Sums {
            area: self.area + o.area,
            area_normal: self.area_normal + o.area_normal,
            area_centroid: self.area_centroid + o.area_centroid,
            rho: std::array::from_fn(|k| self.rho[k] + o.rho[k]),
            e: std::array::from_fn(|k| self.e[k] + o.e[k]),
            rho_min: lo(self.rho_min, o.rho_min),
            rho_max: hi(self.rho_max, o.rho_max),
            e_min: lo(self.e_min, o.e_min),
            e_max: hi(self.e_max, o.e_max),
            material: if self.material == o.material {
                self.material
            } else {
                None
            },
        }
    }

    /// The bounds with the area-weighted means, the means clamped into [min, max] against
    /// rounding.
    fn bounds_mean(&self) -> MaterialBounds {
        let mean = |s: [f64; 3], lo: Rgb, hi: Rgb| {
            Rgb(std::array::from_fn(|k| {
                ((s[k] / self.area) as f32).clamp(lo.0[k], hi.0[k])
            }))
        };
        MaterialBounds {
            reflectance_min: self.rho_min,
            reflectance_max: self.rho_max,
            reflectance_mean: mean(self.rho, self.rho_min, self.rho_max),
            emittance_min: self.e_min,
            emittance_max: self.e_max,
            emittance_mean: mean(self.e, self.e_min, self.e_max),
        }
    }
}
