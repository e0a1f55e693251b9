//! The per-vertex table of DESIGN §4 (CSV rows in file order) with what DESIGN §3 "Vertex
//! radiosity" needs at each row: the adjacent faces with their areas, the area-weighted
//! normal, e_v and ρ_v.

use crate::mesh::Scene;
use glam::{DVec3, Vec3};

/// A face adjacent to a vertex row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdjacentFace {
    /// The instance index.
    pub instance: u32,
    /// The triangle's index in its model's mesh.
    pub face: u32,
    /// Its placed (world) area in m².
    pub area: f64,
}

/// One output row: a vertex of the scene's source files, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexRow {
    /// World position.
    pub position: Vec3,
    /// Normalised Σ_f A_f n_f over the adjacent faces (zero when there are none).
    pub normal: Vec3,
    /// The faces using this vertex, over every (instance, local vertex) that maps to it.
    pub faces: Vec<AdjacentFace>,
    /// The first (instance, local vertex) mapping to this row, if any.
    pub local: Option<(u32, u32)>,
    /// e_v: the area-weighted mean emittance of the adjacent faces (W/m²).
    pub emittance: [f64; 3],
    /// ρ_v: the area-weighted mean reflectance of the adjacent faces, or the vertex colour
    /// where the mesh has per-vertex reflectance (and no material override).
    pub reflectance: [f64; 3],
}

/// All rows of a scene in the CSV order of DESIGN §4: the scene's blocks in order, each
/// block's source vertices 0..vertex_count; a row maps to instances' local vertices through
/// [`Model::source_vertex`](crate::mesh::Model::source_vertex). Rows no face uses have their
/// position and no faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VertexTable {
    /// The rows.
    pub rows: Vec<VertexRow>,
}

impl VertexTable {
    /// Builds the table of `scene`.
    pub fn new(scene: &Scene) -> VertexTable {
        let mut offsets = Vec::with_capacity(scene.blocks.len());
        let mut total = 0usize;
        for b in &scene.blocks {
            offsets.push(total);
            total += b.vertex_count as usize;
        }
        let mut rows: Vec<VertexRow> = (0..total)
            .map(|_| VertexRow {
                position: Vec3::ZERO,
                normal: Vec3::ZERO,
                faces: Vec::new(),
                local: None,
                emittance: [0.0; 3],
                reflectance: [0.0; 3],
            })
            .collect();
        for (b, block) in scene.blocks.iter().enumerate() {
            for &(src, p) in &block.unused {
                if let Some(r) = rows.get_mut(offsets[b] + src as usize) {
                    r.position = p;
                }
            }
        }
        let mut area_vectors = vec![DVec3::ZERO; total];
        let mut colour: Vec<Option<[f64; 3]>> = vec![None; total];
        for (i, inst) in scene.instances.iter().enumerate() {
            let Some(&offset) = offsets.get(inst.block as usize) else {
                continue;
            };
            let count = scene.blocks[inst.block as usize].vertex_count as usize;
            let model = scene.model_of(inst);
            let mesh = &model.mesh;
            let row_of = |v: usize| {
                let s = model.source_vertex(v) as usize;
                (s < count).then_some(offset + s)
            };
            for v in 0..mesh.vertex_count() {
                if let Some(r) = row_of(v) {
                    let row = &mut rows[r];
                    if row.local.is_none() {
                        row.local = Some((i as u32, v as u32));
                        row.position = inst.transform.point(mesh.positions()[v]);
                        if inst.material_override.is_none() {
                            colour[r] = mesh.vertex_reflectance().map(|c| c[v].0.map(f64::from));
                        }
                    }
                }
            }
            for (f, tri) in mesh.triangles().iter().enumerate() {
                let av = scene.world_area_vector(inst, f);
                let area = av.length();
                let m = scene.material(inst, f);
                for &v in tri {
                    let Some(r) = row_of(v as usize) else {
                        continue;
                    };
                    let row = &mut rows[r];
                    row.faces.push(AdjacentFace {
                        instance: i as u32,
                        face: f as u32,
                        area,
                    });
                    area_vectors[r] += av;
                    for c in 0..3 {
                        row.emittance[c] += area * f64::from(m.emittance.0[c]);
                        row.reflectance[c] += area * f64::from(m.reflectance.0[c]);
                    }
                }
            }
        }
        for (r, row) in rows.iter_mut().enumerate() {
            let a: f64 = row.faces.iter().map(|f| f.area).sum();
            if a > 0.0 {
                for c in 0..3 {
                    row.emittance[c] /= a;
                    row.reflectance[c] /= a;
                }
            }
            if let Some(c) = colour[r] {
                row.reflectance = c;
            }
            let n = area_vectors[r];
            if n.length() > 0.0 {
                row.normal = n.normalize().as_vec3();
            }
        }
        VertexTable { rows }
    }
}
