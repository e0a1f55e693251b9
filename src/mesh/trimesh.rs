//! The indexed triangle mesh: f32 positions, u32 triangles, a material per triangle and
//! optional per-vertex reflectance.

use super::material::{Material, Rgb, add_power};
use crate::error::{Error, Result, Source};
use crate::storage::Table;
use glam::{DVec3, Vec3};

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest corner.
    pub min: Vec3,
    /// The largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +∞, max = −∞), the identity of [`Aabb::grow`].
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// The box grown to contain `p`.
    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box containing both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// True when no point was added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// max − min (zero for an empty box).
    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f32 {
        self.extent().length()
    }

    /// The centre point.
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
}

/// Triangles smaller than this fraction of the squared bounding-box diagonal of their model
/// are degenerate and dropped (the same "near zero" threshold as `shared/data/README.md`):
/// relative, so a 1 mm model keeps its triangles.
pub const DEGENERATE_RELATIVE_AREA: f64 = 1e-12;

/// The raw parts of a mesh as a loader produces them, before validation.
#[derive(Clone, Debug, Default)]
pub struct MeshParts {
    /// A name for messages (object name, file stem or built-in part).
    pub name: String,
    /// Vertex positions (metres).
    pub positions: Vec<Vec3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, an index into `materials`.
    pub triangle_materials: Vec<u32>,
    /// The material table.
    pub materials: Vec<Material>,
    /// Optional per-vertex reflectance (linear RGB), overriding the material's reflectance
    /// at the vertices.
    pub vertex_reflectance: Option<Vec<Rgb>>,
}

/// A validated indexed triangle mesh.
///
/// Invariants (checked by [`Mesh::new`], relied on everywhere else): at least one
/// triangle; every index in range; every position finite; every triangle's area above the
/// degenerate threshold; every material valid and every material index in range; vertex
/// reflectance, when present, one entry per vertex and in [0, 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    name: String,
    positions: Table<Vec3>,
    triangles: Table<[u32; 3]>,
    triangle_materials: Table<u32>,
    materials: Vec<Material>,
    vertex_reflectance: Option<Table<Rgb>>,
    degenerate_dropped: usize,
}

/// The stored parts of a mesh that was validated when it was written: a `.hfc` model file
/// ([`crate::cluster::read_hfc`]), whose reader checks the invariants of [`Mesh`] that an
/// index or a value could break before calling [`Mesh::from_stored`].
pub(crate) struct StoredMesh {
    pub name: String,
    pub positions: Table<Vec3>,
    pub triangles: Table<[u32; 3]>,
    pub triangle_materials: Table<u32>,
    pub materials: Vec<Material>,
    pub vertex_reflectance: Option<Table<Rgb>>,
    pub degenerate_dropped: usize,
}

impl Mesh {
    /// Validates `parts` (see the type's invariants), dropping degenerate triangles and
    /// counting them. `source` names the file in errors.
    pub fn new(source: &Source, parts: MeshParts) -> Result<Mesh> {
        let MeshParts {
            name,
            positions,
            triangles,
            triangle_materials,
            materials,
            vertex_reflectance,
        } = parts;
        let label = if name.is_empty() {
            String::new()
        } else {
            format!("object '{name}': ")
        };
        if triangles.is_empty() {
            return Err(Error::invalid(
                source,
                format!("{label}the mesh has no faces"),
            ));
        }
        if triangle_materials.len() != triangles.len() {
            return Err(Error::invalid(
                source,
                format!(
                    "{label}{} material indices for {} triangles",
                    triangle_materials.len(),
                    triangles.len()
                ),
            ));
        }
        for (i, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(Error::invalid(
                    source,
                    format!("{label}vertex {i} has a non-finite coordinate ({p})"),
                ));
            }
        }
        let n = positions.len() as u64;
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&v| u64::from(v) >= n) {
                return Err(Error::invalid(
                    source,
                    format!("{label}face {t} uses vertex {bad}, but there are only {n} vertices"),
                ));
            }
        }
        for m in &materials {
            m.validate(source)?;
        }
        if let Some(&bad) = triangle_materials
            .iter()
            .find(|&&m| m as usize >= materials.len())
        {
            return Err(Error::invalid(
                source,
                format!("{label}material index {bad} out of range"),
            ));
        }
        if let Some(vr) = &vertex_reflectance {
            if vr.len() != positions.len() {
                return Err(Error::invalid(
                    source,
                    format!(
                        "{label}{} vertex colours for {} vertices",
                        vr.len(),
                        positions.len()
                    ),
                ));
            }
            if let Some((i, c)) = vr
                .iter()
                .enumerate()
                .find(|(_, c)| !c.0.iter().all(|v| (0.0..1.0).contains(v)))
            {
                return Err(Error::invalid(
                    source,
                    format!("{label}vertex {i} reflectance {:?} is outside [0, 1)", c.0),
                ));
            }
        }

        // Degenerate triangles: relative to the model's own bounding box.
        let bounds = triangles
            .iter()
            .flatten()
            .fold(Aabb::EMPTY, |b, &v| b.grow(positions[v as usize]));
        let d = f64::from(bounds.diagonal());
        let min_area = DEGENERATE_RELATIVE_AREA * d * d;
        let mut kept_tris = Vec::with_capacity(triangles.len());
        let mut kept_mats = Vec::with_capacity(triangles.len());
        for (tri, &m) in triangles.iter().zip(&triangle_materials) {
            let repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2];
            if !repeated && area_f64(&positions, tri) > min_area {
                kept_tris.push(*tri);
                kept_mats.push(m);
            }
        }
        let degenerate_dropped = triangles.len() - kept_tris.len();
        if kept_tris.is_empty() {
            return Err(Error::invalid(
                source,
                format!(
                    "{label}all {} faces are degenerate (zero area)",
                    triangles.len()
                ),
            ));
        }
        Ok(Mesh {
            name,
            positions: positions.into(),
            triangles: kept_tris.into(),
            triangle_materials: kept_mats.into(),
            materials,
            vertex_reflectance: vertex_reflectance.map(Table::from_vec),
            degenerate_dropped,
        })
    }

    /// A mesh from stored tables, without the checks of [`Mesh::new`]: the caller has
    /// checked them (see [`StoredMesh`]).
    pub(crate) fn from_stored(s: StoredMesh) -> Mesh {
        Mesh {
            name: s.name,
            positions: s.positions,
            triangles: s.triangles,
            triangle_materials: s.triangle_materials,
            materials: s.materials,
            vertex_reflectance: s.vertex_reflectance,
            degenerate_dropped: s.degenerate_dropped,
        }
    }

    /// The position table itself (shared, not copied, by the cluster hierarchy).
    pub(crate) fn positions_table(&self) -> &Table<Vec3> {
        &self.positions
    }

    /// The vertex reflectance table itself, when there is one.
    pub(crate) fn vertex_reflectance_table(&self) -> Option<&Table<Rgb>> {
        self.vertex_reflectance.as_ref()
    }

    /// True when the mesh's tables borrow from a memory-mapped model file.
    pub fn is_mapped(&self) -> bool {
        self.positions.is_mapped()
    }

    /// The mesh's name (object name, file stem or built-in part).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Vertex positions, in the order of the source (unused vertices included).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles (counter-clockwise seen from the front face).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Per-triangle material indices into [`Mesh::materials`].
    pub fn triangle_materials(&self) -> &[u32] {
        &self.triangle_materials
    }

    /// The material table.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Per-vertex reflectance, when the source had vertex colours.
    pub fn vertex_reflectance(&self) -> Option<&[Rgb]> {
        self.vertex_reflectance.as_deref()
    }

    /// How many degenerate triangles [`Mesh::new`] dropped.
    pub fn degenerate_dropped(&self) -> usize {
        self.degenerate_dropped
    }

    /// The material of triangle `t`.
    pub fn material_of(&self, t: usize) -> &Material {
        &self.materials[self.triangle_materials[t] as usize]
    }

    /// The three corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The area vector ½ (b − a) × (c − a) of triangle `t` (length = area, direction = the
    /// front normal), computed in f64.
    pub fn area_vector(&self, t: usize) -> DVec3 {
        area_vector_f64(&self.positions, &self.triangles[t])
    }

    /// The area of triangle `t` (m²).
    pub fn area(&self, t: usize) -> f64 {
        self.area_vector(t).length()
    }

    /// The unit front normal of triangle `t`.
    pub fn normal(&self, t: usize) -> Vec3 {
        self.area_vector(t).normalize().as_vec3()
    }

    /// The total surface area (m²), summed in f64 in triangle order.
    pub fn total_area(&self) -> f64 {
        (0..self.triangles.len()).map(|t| self.area(t)).sum()
    }

    /// The bounding box of the vertices that triangles use.
    pub fn bounds(&self) -> Aabb {
        self.triangles
            .iter()
            .flatten()
            .fold(Aabb::EMPTY, |b, &v| b.grow(self.positions[v as usize]))
    }

    /// Σ_t A_t e_t per channel (W): the power the mesh emits.
    pub fn emitted_power(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        for t in 0..self.triangles.len() {
            let e = self.material_of(t).emittance;
            if e.is_nonzero() {
                add_power(&mut p, self.area(t), e);
            }
        }
        p
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices (unused ones included).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
}

fn area_vector_f64(positions: &[Vec3], tri: &[u32; 3]) -> DVec3 {
    let a = positions[tri[0] as usize].as_dvec3();
    let b = positions[tri[1] as usize].as_dvec3();
    let c = positions[tri[2] as usize].as_dvec3();
    0.5 * (b - a).cross(c - a)
}

fn area_f64(positions: &[Vec3], tri: &[u32; 3]) -> f64 {
    area_vector_f64(positions, tri).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> MeshParts {
        MeshParts {
            name: "t".into(),
            triangle_materials: vec![0; triangles.len()],
            positions,
            triangles,
            materials: vec![Material::default_grey()],
            vertex_reflectance: None,
        }
    }

    #[test]
    fn degenerate_triangles_are_relative_to_the_model_size() {
        // A 1 mm model keeps its triangles: the threshold is relative.
        let s = 1e-3;
        let p = vec![
            Vec3::ZERO,
            Vec3::new(s, 0.0, 0.0),
            Vec3::new(0.0, s, 0.0),
            Vec3::new(s, s, 0.0),
            Vec3::new(2.0 * s, 2.0 * s, 0.0),
        ];
        // Triangle 1 is collinear (zero area), triangle 2 repeats a vertex.
        let m = Mesh::new(
            &Source("m".into()),
            parts(p, vec![[0, 1, 2], [0, 3, 4], [1, 1, 2]]),
        )
        .unwrap();
        assert_eq!(m.triangle_count(), 1);
        assert_eq!(m.degenerate_dropped(), 2);
        assert!((m.total_area() - 0.5e-6).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_problem() {
        let src = Source("f.obj".into());
        let e = Mesh::new(&src, parts(vec![Vec3::ZERO; 3], vec![[0, 1, 5]])).unwrap_err();
        assert!(e.to_string().contains("f.obj") && e.to_string().contains("vertex 5"));
        let e = Mesh::new(&src, parts(vec![Vec3::ZERO; 3], vec![])).unwrap_err();
        assert!(e.to_string().contains("no faces"), "{e}");
        let e = Mesh::new(
            &src,
            parts(
                vec![Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)],
                vec![[0, 1, 2]],
            ),
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
        let e = Mesh::new(&src, parts(vec![Vec3::ZERO; 3], vec![[0, 1, 2]])).unwrap_err();
        assert!(e.to_string().contains("degenerate"), "{e}");
    }
}
