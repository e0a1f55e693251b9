//! Scenes: models (meshes stored once) placed by instances (a similarity transform and an
//! optional material override, `docs/MATH.md` "Instances").

use super::material::{Material, Rgb, add_power};
use super::trimesh::{Aabb, Mesh};
use crate::error::{Error, Result, Source};
use glam::{DVec3, Quat, Vec3};
use std::sync::Arc;

/// A similarity transform x ↦ s R x + t: rotation, uniform scale s > 0, translation.
/// Non-uniform scale and mirroring are refused at construction (`docs/MATH.md` "Instances"), so
/// areas scale by s² and normals only rotate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    rotation: Quat,
    scale: f32,
    translation: Vec3,
}

impl Default for Similarity {
    fn default() -> Self {
        Similarity::IDENTITY
    }
}

impl Similarity {
    /// The identity.
    pub const IDENTITY: Similarity = Similarity {
        rotation: Quat::IDENTITY,
        scale: 1.0,
        translation: Vec3::ZERO,
    };

    /// A similarity from its parts. `scale` must be finite and > 0 (zero or negative scale
    /// would collapse or mirror the model); `rotation` is normalised.
    pub fn new(rotation: Quat, scale: f32, translation: Vec3) -> std::result::Result<Self, String> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(format!(
                "scale {scale} is not allowed: instances take a uniform scale > 0 \
                 (mirroring and collapsing are refused)"
            ));
        }
        if !rotation.is_finite() || rotation.length_squared() == 0.0 || !translation.is_finite() {
            return Err("the transform has a non-finite component".to_string());
        }
        Ok(Similarity {
            rotation: rotation.normalize(),
            scale,
            translation,
        })
    }

    /// Rotation about X, then Y, then Z by the given angles in degrees (the TOML convention
    /// of `docs/CLI.md`).
    pub fn rotation_xyz_degrees(deg: [f32; 3]) -> Quat {
        let [x, y, z] = deg.map(f32::to_radians);
        Quat::from_rotation_z(z) * Quat::from_rotation_y(y) * Quat::from_rotation_x(x)
    }

    /// The rotation part.
    pub fn rotation(&self) -> Quat {
        self.rotation
    }

    /// The uniform scale factor.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The translation.
    pub fn translation(&self) -> Vec3 {
        self.translation
    }

    /// Maps a point.
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.rotation * (self.scale * p) + self.translation
    }

    /// Maps a direction or normal (rotation only: the scale is uniform).
    pub fn direction(&self, d: Vec3) -> Vec3 {
        self.rotation * d
    }

    /// The factor by which areas grow: s².
    pub fn area_factor(&self) -> f64 {
        f64::from(self.scale) * f64::from(self.scale)
    }

    /// The composition `self ∘ inner` (apply `inner` first).
    pub fn then_after(&self, inner: &Similarity) -> Similarity {
        Similarity {
            rotation: (self.rotation * inner.rotation).normalize(),
            scale: self.scale * inner.scale,
            translation: self.point(inner.translation),
        }
    }
}

/// A model: one mesh, loaded once however many instances use it. A model is one mesh file,
/// one `o`/`g` object of an OBJ, or one part of a built-in scene; its face cluster hierarchy
/// is built once per model.
#[derive(Clone, Debug)]
pub struct Model {
    /// The mesh (shared, never copied per instance).
    pub mesh: Arc<Mesh>,
    /// Where it came from: a file path or a built-in name.
    pub source: Source,
    /// For each of the mesh's vertices, its index in the source's vertex list (OBJ `v`
    /// lines, PLY vertices); `None` when they are the same.
    pub source_vertices: Option<Vec<u32>>,
}

impl Model {
    /// The source index of local vertex `v`.
    pub fn source_vertex(&self, v: usize) -> u32 {
        match &self.source_vertices {
            Some(map) => map[v],
            None => v as u32,
        }
    }
}

/// One placed copy of a model.
#[derive(Clone, Debug)]
pub struct Instance {
    /// A name for messages and statistics.
    pub name: String,
    /// Index into [`Scene::models`].
    pub model: u32,
    /// Model space to world space.
    pub transform: Similarity,
    /// When set, replaces every material of the model.
    pub material_override: Option<Material>,
    /// The output block (`docs/CLI.md` CSV order) this instance's vertices belong to.
    pub block: u32,
}

/// A block of output rows: one source file's vertex list, placed once. The CSV of
/// `docs/CLI.md` writes blocks in order, each vertex of the source in file order; vertices that no face
/// uses get their position and zeros.
#[derive(Clone, Debug)]
pub struct VertexBlock {
    /// The object these rows belong to, the CSV's `object` column: the name of the TOML
    /// object or light, the glTF node, the built-in part, or the file stem of a one-file
    /// scene; unique within a loaded scene ([`Scene::name_objects`]).
    pub name: String,
    /// The source (file or built-in part).
    pub source: Source,
    /// Number of vertices in the source's vertex list.
    pub vertex_count: u32,
    /// The vertices no instance uses: source index and world position.
    pub unused: Vec<(u32, Vec3)>,
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// The point looked at.
    pub at: Vec3,
    /// The up direction.
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
}

/// A scene: models, their instances, the output blocks, an optional camera and the
/// warnings raised while loading it.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// What was loaded (path or `builtin:NAME`), for messages.
    pub name: String,
    /// Models, each stored once.
    pub models: Vec<Model>,
    /// Instances in scene order.
    pub instances: Vec<Instance>,
    /// Output blocks in scene order.
    pub blocks: Vec<VertexBlock>,
    /// The scene's camera, if it has one.
    pub camera: Option<Camera>,
    /// Warnings raised while loading (no MTL, clamped colours, dropped triangles, no
    /// emitter, ...).
    pub warnings: Vec<String>,
}

impl Scene {
    /// Adds a model and returns its index.
    pub fn add_model(&mut self, model: Model) -> u32 {
        self.models.push(model);
        (self.models.len() - 1) as u32
    }

    /// The model an instance places.
    pub fn model_of(&self, instance: &Instance) -> &Model {
        &self.models[instance.model as usize]
    }

    /// The material of triangle `t` of an instance (the override if there is one).
    pub fn material<'a>(&'a self, instance: &'a Instance, t: usize) -> &'a Material {
        match &instance.material_override {
            Some(m) => m,
            None => self.model_of(instance).mesh.material_of(t),
        }
    }

    /// The reflectance at point (u, v) of triangle `t` of an instance, in the affine map
    /// p0 + u (p1 − p0) + v (p2 − p0): the override's, else the vertex colours interpolated
    /// where the mesh has them, else the triangle's material.
    pub fn reflectance_at(&self, instance: &Instance, t: usize, [u, v]: [f64; 2]) -> Rgb {
        let mesh = &self.model_of(instance).mesh;
        match (&instance.material_override, mesh.vertex_reflectance()) {
            (None, Some(vr)) => {
                let tri = mesh.triangles()[t];
                let w = [1.0 - u - v, u, v];
                let mut r = [0.0f64; 3];
                for (k, &vi) in tri.iter().enumerate() {
                    for (rc, c) in r.iter_mut().zip(vr[vi as usize].0) {
                        *rc += w[k] * f64::from(c);
                    }
                }
                Rgb(r.map(|c| c as f32))
            }
            _ => self.material(instance, t).reflectance,
        }
    }

    /// Total number of placed triangles.
    pub fn triangle_count(&self) -> usize {
        self.instances
            .iter()
            .map(|i| self.model_of(i).mesh.triangle_count())
            .sum()
    }

    /// Total number of placed vertices (unused ones included, per instance).
    pub fn vertex_count(&self) -> usize {
        self.instances
            .iter()
            .map(|i| self.model_of(i).mesh.vertex_count())
            .sum()
    }

    /// Degenerate triangles dropped while loading, summed over models.
    pub fn degenerate_dropped(&self) -> usize {
        self.models
            .iter()
            .map(|m| m.mesh.degenerate_dropped())
            .sum()
    }

    /// Number of distinct materials in use (overrides included).
    pub fn material_count(&self) -> usize {
        let mut all: Vec<&Material> = Vec::new();
        for inst in &self.instances {
            match &inst.material_override {
                Some(m) => all.push(m),
                None => all.extend(self.model_of(inst).mesh.materials()),
            }
        }
        let mut distinct: Vec<&Material> = Vec::new();
        for m in all {
            if !distinct.contains(&m) {
                distinct.push(m);
            }
        }
        distinct.len()
    }

    /// The instances that emit light, and their emitting triangles.
    pub fn emitters(&self) -> (usize, usize) {
        let mut objects = 0;
        let mut triangles = 0;
        for inst in &self.instances {
            let mesh = &self.model_of(inst).mesh;
            let n = (0..mesh.triangle_count())
                .filter(|&t| self.material(inst, t).is_emitter())
                .count();
            if n > 0 {
                objects += 1;
                triangles += n;
            }
        }
        (objects, triangles)
    }

    /// Total emitted power Σ A e per channel (W), with instance scales applied.
    pub fn emitted_power(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        for inst in &self.instances {
            let mesh = &self.model_of(inst).mesh;
            let k = inst.transform.area_factor();
            let own = match &inst.material_override {
                Some(m) => {
                    let mut q = [0.0; 3];
                    add_power(&mut q, mesh.total_area(), m.emittance);
                    q
                }
                None => mesh.emitted_power(),
            };
            for (pc, oc) in p.iter_mut().zip(own) {
                *pc += k * oc;
            }
        }
        p
    }

    /// Total placed surface area (m²).
    pub fn total_area(&self) -> f64 {
        self.instances
            .iter()
            .map(|i| self.model_of(i).mesh.total_area() * i.transform.area_factor())
            .sum()
    }

    /// The world-space bounding box of all placed triangles.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for inst in &self.instances {
            let mesh = &self.model_of(inst).mesh;
            let mut used = vec![false; mesh.vertex_count()];
            for tri in mesh.triangles() {
                for &v in tri {
                    used[v as usize] = true;
                }
            }
            for (p, _) in mesh.positions().iter().zip(&used).filter(|(_, u)| **u) {
                b = b.grow(inst.transform.point(*p));
            }
        }
        b
    }

    /// The largest reflectance channel of any material in use (for the energy bound
    /// emitted/(1 − ρ_max) of `docs/VALIDATION.md`).
    pub fn max_reflectance(&self) -> f32 {
        let mut r = 0.0f32;
        for inst in &self.instances {
            let mesh = &self.model_of(inst).mesh;
            match &inst.material_override {
                Some(m) => r = r.max(m.reflectance.max_channel()),
                None => {
                    for m in mesh.materials() {
                        r = r.max(m.reflectance.max_channel());
                    }
                    if let Some(vr) = mesh.vertex_reflectance() {
                        r = vr.iter().fold(r, |r, c| r.max(c.max_channel()));
                    }
                }
            }
        }
        r
    }

    /// Makes the blocks' names unique, the convention of the CSV's `object` column
    /// (`docs/CLI.md`): a name no other block has stays as it is; the blocks that share a
    /// name are numbered in output order, `NAME#1`, `NAME#2`, … (a number whose `NAME#k`
    /// another block already has as its own name is skipped); an empty name is `object`.
    pub fn name_objects(&mut self) {
        for b in &mut self.blocks {
            if b.name.is_empty() {
                b.name = "object".to_string();
            }
        }
        let mut count: std::collections::HashMap<String, usize> = Default::default();
        for b in &self.blocks {
            *count.entry(b.name.clone()).or_default() += 1;
        }
        let mut taken: std::collections::HashSet<String> = count.keys().cloned().collect();
        let mut next: std::collections::HashMap<String, usize> = Default::default();
        for b in &mut self.blocks {
            if count[&b.name] < 2 {
                continue;
            }
            let k = next.entry(b.name.clone()).or_insert(0);
            let unique = loop {
                *k += 1;
                let candidate = format!("{}#{k}", b.name);
                if !taken.contains(&candidate) {
                    break candidate;
                }
            };
            taken.insert(unique.clone());
            b.name = unique;
        }
    }

    /// Adds the "no emitter" warning when nothing emits (a warning, and later an all-dark
    /// result, not an error).
    pub fn check_emitters(&mut self) {
        if self.emitters().0 == 0 {
            self.warnings.push(format!(
                "{}: the scene has no emitter: the result will be dark",
                self.name
            ));
        }
    }

    /// Adds a warning for each model that dropped degenerate triangles.
    pub fn warn_degenerate(&mut self) {
        for m in &self.models {
            let n = m.mesh.degenerate_dropped();
            if n > 0 {
                let obj = if m.mesh.name().is_empty() {
                    String::new()
                } else {
                    format!(" (object '{}')", m.mesh.name())
                };
                self.warnings.push(format!(
                    "{}{obj}: dropped {n} degenerate triangle{} (area below {:e} of the \
                     squared bounding-box diagonal)",
                    m.source,
                    if n == 1 { "" } else { "s" },
                    super::trimesh::DEGENERATE_RELATIVE_AREA
                ));
            }
        }
    }

    /// The area vector of an instance's triangle in world space (f64): length = placed
    /// area, direction = the front normal.
    pub fn world_area_vector(&self, instance: &Instance, t: usize) -> DVec3 {
        let mesh = &self.model_of(instance).mesh;
        let a = mesh.area_vector(t);
        let q = instance.transform.rotation().as_dquat();
        q * a * instance.transform.area_factor()
    }

    /// The uniform scale factor of a per-axis `scale`, or an error naming `what` when the
    /// scale is non-uniform, mirroring (negative) or collapsing (zero).
    pub fn uniform_scale(source: &Source, what: &str, scale: [f32; 3]) -> Result<f32> {
        let [x, y, z] = scale;
        if x != y || y != z {
            return Err(Error::invalid(
                source,
                format!(
                    "{what}: non-uniform scale [{x}, {y}, {z}] is not allowed \
                     (instances take a similarity transform)"
                ),
            ));
        }
        if !(x.is_finite() && x > 0.0) {
            return Err(Error::invalid(
                source,
                format!(
                    "{what}: scale {x} is not allowed (mirroring or collapsing; use a scale > 0)"
                ),
            ));
        }
        Ok(x)
    }
}
