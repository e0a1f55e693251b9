//! The per-vertex output table of `docs/CLI.md`: one row per input vertex in file order, with
//! its object, world position, area-weighted normal, adjacent faces and surface properties. Every
//! solver's CSV and the Monte Carlo reference fill the same table, so the layout lives once.

use crate::mesh::{Rgb, Scene};
use glam::{DVec3, Vec3};
use std::ops::Range;

/// A face adjacent to a vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceRef {
    /// Index into [`Scene::instances`].
    pub instance: u32,
    /// Triangle index in the instance's mesh.
    pub face: u32,
    /// The face's placed (world) area, m².
    pub area: f32,
    /// The face's world unit normal.
    pub normal: Vec3,
}

/// One output row: an input vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexRow {
    /// The output block ([`Scene::blocks`]) it belongs to.
    pub block: u32,
    /// Its index in the block's source vertex list (the CSV `vertex` column).
    pub index: u32,
    /// World position.
    pub position: Vec3,
    /// Normalised area-weighted sum of the adjacent faces' normals (zero when unused).
    pub normal: Vec3,
    /// The adjacent faces, a range into the table's faces ([`VertexTable::faces_of`]; empty when unused).
    pub faces: Range<u32>,
    /// e_v: the area-weighted mean emittance of the adjacent faces.
    pub emittance: Rgb,
    /// ρ_v: the vertex colour where the mesh has one, else the area-weighted mean
    /// reflectance of the adjacent faces.
    pub reflectance: Rgb,
}

impl VertexRow {
    /// True when no face uses the vertex.
    pub fn is_unused(&self) -> bool {
        self.faces.is_empty()
    }

    /// b(v) = e_v + ρ_v irr(v) (`docs/MATH.md` "Vertex radiosity").
    pub fn radiosity(&self, irradiance: Rgb) -> Rgb {
        Rgb([0, 1, 2].map(|c| self.emittance.0[c] + self.reflectance.0[c] * irradiance.0[c]))
    }
}

/// All output rows of a scene, in the order of `docs/CLI.md`: blocks in scene order, each block's
/// vertices in file order.
#[derive(Clone, Debug, Default)]
pub struct VertexTable {
    rows: Vec<VertexRow>,
    faces: Vec<FaceRef>,
    /// The first row of each block.
    block_start: Vec<u32>,
    /// Each block's object name ([`crate::mesh::VertexBlock::name`]).
    objects: Vec<String>,
}

impl VertexTable {
    /// Builds the table of `scene`.
    pub fn new(scene: &Scene) -> VertexTable {
        let mut rows = Vec::new();
        let mut faces = Vec::new();
        let mut block_start = Vec::with_capacity(scene.blocks.len());
        for (b, block) in scene.blocks.iter().enumerate() {
            block_start.push(rows.len() as u32);
            let n = block.vertex_count as usize;
            // Per source vertex: the adjacent faces and the vertex colour, if any.
            let mut adjacent: Vec<Vec<FaceRef>> = vec![Vec::new(); n];
            let mut position = vec![Vec3::ZERO; n];
            let mut colour: Vec<Option<Rgb>> = vec![None; n];
            for &(i, p) in &block.unused {
                if let Some(slot) = position.get_mut(i as usize) {
                    *slot = p;
                }
            }
            for (ii, inst) in scene.instances.iter().enumerate() {
                if inst.block as usize != b {
                    continue;
                }
                let model = scene.model_of(inst);
                let mesh = &model.mesh;
                for (v, p) in mesh.positions().iter().enumerate() {
                    let s = model.source_vertex(v) as usize;
                    if s < n {
                        position[s] = inst.transform.point(*p);
                        if let (None, Some(vr)) =
                            (&inst.material_override, mesh.vertex_reflectance())
                        {
                            colour[s] = Some(vr[v]);
                        }
                    }
                }
                for (t, tri) in mesh.triangles().iter().enumerate() {
                    let a = scene.world_area_vector(inst, t);
                    let area = a.length();
                    let f = FaceRef {
                        instance: ii as u32,
                        face: t as u32,
                        area: area as f32,
                        normal: (a / area).as_vec3(),
                    };
                    for &v in tri {
                        let s = model.source_vertex(v as usize) as usize;
                        if s < n {
                            adjacent[s].push(f);
                        }
                    }
                }
            }
            for (i, adj) in adjacent.into_iter().enumerate() {
                let start = faces.len() as u32;
                let mut nsum = DVec3::ZERO;
                let mut wsum = 0.0f64;
                let mut e = [0.0f64; 3];
                let mut r = [0.0f64; 3];
                for f in &adj {
                    let w = f64::from(f.area);
                    nsum += w * f.normal.as_dvec3();
                    wsum += w;
                    let m = scene.material(&scene.instances[f.instance as usize], f.face as usize);
                    for c in 0..3 {
                        e[c] += w * f64::from(m.emittance.0[c]);
                        r[c] += w * f64::from(m.reflectance.0[c]);
                    }
                }
                faces.extend_from_slice(&adj);
                let mean = |s: [f64; 3]| {
                    if wsum > 0.0 {
                        Rgb(s.map(|v| (v / wsum) as f32))
                    } else {
                        Rgb::ZERO
                    }
                };
                let normal = if nsum.length_squared() > 0.0 {
                    nsum.normalize().as_vec3()
                } else {
                    Vec3::ZERO
                };
                rows.push(VertexRow {
                    block: b as u32,
                    index: i as u32,
                    position: position[i],
                    normal,
                    faces: start..faces.len() as u32,
                    emittance: mean(e),
                    reflectance: if adj.is_empty() {
                        Rgb::ZERO
                    } else {
                        colour[i].unwrap_or_else(|| mean(r))
                    },
                });
            }
        }
        VertexTable {
            rows,
            faces,
            block_start,
            objects: scene.blocks.iter().map(|b| b.name.clone()).collect(),
        }
    }

    /// The row of vertex `vertex` of the mesh of instance `instance` of `scene` (the scene
    /// the table was built from); None when there is no such vertex.
    pub fn row_of(&self, scene: &Scene, instance: u32, vertex: u32) -> Option<usize> {
        let inst = scene.instances.get(instance as usize)?;
        let model = scene.model_of(inst);
        if vertex as usize >= model.mesh.vertex_count() {
            return None;
        }
        let b = inst.block as usize;
        let start = *self.block_start.get(b)? as usize;
        let end = self
            .block_start
            .get(b + 1)
            .map_or(self.rows.len(), |&e| e as usize);
        let row = start + model.source_vertex(vertex as usize) as usize;
        (row < end).then_some(row)
    }

    /// The rows in output order.
    pub fn rows(&self) -> &[VertexRow] {
        &self.rows
    }

    /// The object a row belongs to: its block's name, the CSV's `object` column (empty for a
    /// row whose block the table does not know).
    pub fn object_of(&self, row: &VertexRow) -> &str {
        self.objects
            .get(row.block as usize)
            .map_or("", String::as_str)
    }

    /// The faces adjacent to a row's vertex.
    pub fn faces_of(&self, row: &VertexRow) -> &[FaceRef] {
        &self.faces[row.faces.start as usize..row.faces.end as usize]
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the scene has no vertices.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}
