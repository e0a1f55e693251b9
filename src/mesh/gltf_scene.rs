//! glTF 2.0 scenes (`.gltf` with its buffers, `.glb`), as Blender exports them
//! (`docs/CLI.md` "glTF scenes"): the default scene's node tree, its transforms composed;
//! each triangle primitive of a mesh one model, shared by every node that places the mesh;
//! each placement an instance and an output block named after its node. A material's
//! `baseColorFactor` (times `COLOR_0`) is the reflectance, `emissiveFactor` times
//! `KHR_materials_emissive_strength` the emittance in W/m²; a perspective camera node is
//! the camera. Textures and the other features a radiosity solve has no use for are
//! ignored with one warning per kind; transforms other than similarities are refused.
//!
//! The document, its validation and the GLB container are the `gltf` crate's; buffers and
//! accessors are read here, every offset and count checked against the bytes there are.

use super::material::{MAX_VERTEX_REFLECTANCE, Material, Rgb};
use super::scene::{Camera, Model, Scene, Similarity};
use super::trimesh::{Mesh, MeshParts};
use super::{LoadedFile, place_file, unused_vertices};
use crate::error::{Error, Result, Source};
use glam::{Mat3, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use gltf::scene::Transform;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The deepest node tree read (a deeper one, or a node reached twice, is refused).
const MAX_NODE_DEPTH: usize = 256;

/// Relative tolerance of the similarity test on a node's transform: the columns of its
/// linear part must have equal lengths and be orthogonal to this fraction of the scale
/// (f32 matrices that Blender writes for a rotation and a uniform scale pass by far).
const SIMILARITY_TOLERANCE: f32 = 1e-5;

/// Reads a glTF scene: a `.glb` file, or a `.gltf` file whose buffers are embedded
/// (`data:` URIs, base64) or files relative to its folder.
pub fn read_gltf_scene(path: &Path) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_gltf_scene(&Source::path(path), &bytes, Some(dir))
}

/// Parses the bytes of a `.gltf` or `.glb` file; `source` names it in errors and warnings.
/// External buffer files are read from `dir`; with `None` they are refused (the fuzz
/// target reads no files).
pub fn parse_gltf_scene(source: &Source, bytes: &[u8], dir: Option<&Path>) -> Result<Scene> {
    let gltf =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| document_error(source, e))?;
    validate(source, gltf.document.as_json())?;
    let mut reader = Reader {
        source,
        blob: gltf.blob.as_deref(),
        dir,
        buffers: BTreeMap::new(),
        scene: Scene::default(),
        models: BTreeMap::new(),
        meshes_seen: BTreeSet::new(),
        materials_seen: BTreeSet::new(),
        ignored: Ignored::default(),
        camera_node: None,
    };
    let roots: Vec<gltf::Node<'_>> = match gltf.document.default_scene() {
        Some(s) => s.nodes().collect(),
        None => match gltf.document.scenes().next() {
            Some(s) => s.nodes().collect(),
            None => return Err(Error::invalid(source, "the file has no scene")),
        },
    };
    reader.ignored.scenes = gltf.document.scenes().count().saturating_sub(1);
    let mut visited = vec![false; gltf.document.nodes().count()];
    let mut stack: Vec<(gltf::Node<'_>, Option<Similarity>, usize)> =
        roots.into_iter().rev().map(|n| (n, None, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        let what = node_label(&node);
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(Error::invalid(
                source,
                format!("{what} is reached twice: the node hierarchy must be a tree"),
            ));
        }
        if depth >= MAX_NODE_DEPTH {
            return Err(Error::invalid(
                source,
                format!("{what} is nested deeper than {MAX_NODE_DEPTH} nodes"),
            ));
        }
        let local =
            node_similarity(&node).map_err(|m| Error::invalid(source, format!("{what}: {m}")))?;
        let world = match parent {
            // Checked again: a product of tiny or huge scales may leave the f32 range.
            Some(p) => {
                let w = p.then_after(&local);
                Similarity::new(w.rotation(), w.scale(), w.translation()).map_err(|m| {
                    Error::invalid(source, format!("{what}: with its parents' transforms, {m}"))
                })?
            }
            None => local,
        };
        reader.add_node(&node, world)?;
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, Some(world), depth + 1));
        }
    }
    reader.ignored.count_document(&gltf.document);
    let Reader {
        mut scene, ignored, ..
    } = reader;
    if scene.instances.is_empty() {
        return Err(Error::invalid(
            source,
            "the scene places no triangle mesh (no node of its tree has a mesh with a \
             TRIANGLES primitive)",
        ));
    }
    scene.warnings.extend(ignored.warnings(source));
    Ok(scene)
}

/// The state of one read: the document, its loaded buffers, the scene being built.
struct Reader<'a> {
    source: &'a Source,
    blob: Option<&'a [u8]>,
    dir: Option<&'a Path>,
    /// The buffers read from `data:` URIs and files, by URI.
    buffers: BTreeMap<String, Vec<u8>>,
    scene: Scene,
    /// Per (mesh, primitive): the model and what its output block needs.
    models: BTreeMap<(usize, usize), LoadedFile>,
    /// The meshes and materials met so far (each counted once in the warnings).
    meshes_seen: BTreeSet<usize>,
    materials_seen: BTreeSet<usize>,
    ignored: Ignored,
    /// The node whose camera the scene took.
    camera_node: Option<String>,
}

/// What was read but is not used, counted for one warning line per kind.
#[derive(Default)]
struct Ignored {
    textured_materials: usize,
    double_sided: usize,
    clamped_materials: usize,
    clamped_colours: usize,
    no_material: usize,
    not_triangles: usize,
    morph_targets: usize,
    skins: usize,
    animations: usize,
    orthographic: usize,
    extra_cameras: usize,
    scenes: usize,
    extensions: Vec<String>,
}

impl Ignored {
    fn count_document(&mut self, doc: &gltf::Document) {
        self.skins = doc.skins().count();
        self.animations = doc.animations().count();
        self.extensions = doc
            .extensions_used()
            .filter(|e| *e != "KHR_materials_emissive_strength")
            .map(str::to_string)
            .collect();
    }

    /// One line per kind, prefixed with the file.
    fn warnings(&self, source: &Source) -> Vec<String> {
        let plural = |n: usize| if n == 1 { "" } else { "s" };
        let mut w = Vec::new();
        let mut say = |n: usize, text: String| {
            if n > 0 {
                w.push(format!("{source}: {text}"));
            }
        };
        let n = self.textured_materials;
        say(
            n,
            format!("textures are ignored ({n} material{} use them)", plural(n)),
        );
        let n = self.double_sided;
        say(
            n,
            format!(
                "double-sided materials are read as one-sided: surfaces reflect and emit on \
                 their front (counter-clockwise) side ({n} material{})",
                plural(n)
            ),
        );
        let n = self.clamped_materials;
        say(
            n,
            format!(
                "{n} base colour{} brighter than reflectance {MAX_VERTEX_REFLECTANCE} clamped \
                 (a reflectance near 1 makes the solution diverge)",
                plural(n)
            ),
        );
        let n = self.clamped_colours;
        say(
            n,
            format!(
                "{n} vertex colour{} brighter than reflectance {MAX_VERTEX_REFLECTANCE} clamped \
                 (a reflectance near 1 makes the solution diverge)",
                plural(n)
            ),
        );
        let n = self.no_material;
        say(
            n,
            format!(
                "{n} primitive{} without a material: reflectance grey {}, or COLOR_0 where \
                 there is one",
                plural(n),
                super::DEFAULT_REFLECTANCE
            ),
        );
        let n = self.not_triangles;
        say(
            n,
            format!(
                "{n} primitive{} that are not TRIANGLES (points, lines, strips, fans) are skipped",
                plural(n)
            ),
        );
        let n = self.morph_targets;
        say(
            n,
            format!("morph targets are ignored ({n} primitive{})", plural(n)),
        );
        let n = self.skins;
        say(n, format!("skins are ignored ({n})"));
        let n = self.animations;
        say(n, format!("animations are ignored ({n})"));
        let n = self.orthographic;
        say(n, format!("orthographic cameras are ignored ({n})"));
        let n = self.extra_cameras;
        say(
            n,
            format!("{n} more camera{} ignored: the first is used", plural(n)),
        );
        let n = self.scenes;
        say(
            n,
            format!("{n} scene{} other than the default ignored", plural(n)),
        );
        let n = self.extensions.len();
        let lights = if self.extensions.iter().any(|e| e == "KHR_lights_punctual") {
            " (point, spot and sun lights do not light the scene: only emissive surfaces emit)"
        } else {
            ""
        };
        say(
            n,
            format!("extensions ignored: {}{lights}", self.extensions.join(", ")),
        );
        w
    }
}

/// "node 'NAME' (node I)" or "node I".
fn node_label(node: &gltf::Node<'_>) -> String {
    match node.name() {
        Some(n) if !n.is_empty() => format!("node '{n}' (node {})", node.index()),
        _ => format!("node {}", node.index()),
    }
}

/// The one-line error for a file the `gltf` crate refuses.
fn document_error(source: &Source, e: gltf::Error) -> Error {
    let text = match e {
        gltf::Error::Validation(list) => {
            let first = list
                .first()
                .map(|(path, err)| {
                    if matches!(err, gltf::json::validation::Error::Unsupported)
                        && path.as_str().starts_with("extensionsRequired")
                    {
                        format!(
                            "{path}: the file requires an extension this reader does not support"
                        )
                    } else {
                        format!("{path}: {err}")
                    }
                })
                .unwrap_or_default();
            let more = list.len().saturating_sub(1);
            if more > 0 {
                format!("not a valid glTF file: {first} (and {more} more)")
            } else {
                format!("not a valid glTF file: {first}")
            }
        }
        other => format!("not a glTF file: {}", other.to_string().replace('\n', " ")),
    };
    Error::invalid(source, text)
}

/// The `gltf` crate's validation of the document (every index in range, enums known,
/// required extensions supported), after the one check its validation assumes: a
/// primitive's POSITION accessor exists (gltf-json 1.4 indexes it unchecked, a panic).
fn validate(source: &Source, root: &gltf::json::Root) -> Result<()> {
    use gltf::json::validation::{Checked, Validate};
    let positions = Checked::Valid(gltf::json::mesh::Semantic::Positions);
    for (i, mesh) in root.meshes.iter().enumerate() {
        for (k, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&positions)
                && a.value() >= root.accessors.len()
            {
                return Err(Error::invalid(
                    source,
                    format!(
                        "not a valid glTF file: meshes[{i}].primitives[{k}].attributes.POSITION: \
                         accessor {} does not exist ({} accessors)",
                        a.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        errors.push((path(), error))
    });
    if errors.is_empty() {
        Ok(())
    } else {
        Err(document_error(source, gltf::Error::Validation(errors)))
    }
}

/// A node's local transform as a similarity, or why it is not one.
fn node_similarity(node: &gltf::Node<'_>) -> std::result::Result<Similarity, String> {
    let refuse = "instances take a similarity: rotation, uniform positive scale, translation";
    match node.transform() {
        Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let s = uniform(scale).ok_or_else(|| {
                let [x, y, z] = scale;
                format!("scale [{x}, {y}, {z}] is not allowed ({refuse}; mirroring and collapsing are refused)")
            })?;
            Similarity::new(Quat::from_array(rotation), s, Vec3::from(translation))
        }
        Transform::Matrix { matrix: m } => {
            if [m[0][3], m[1][3], m[2][3], m[3][3]] != [0.0, 0.0, 0.0, 1.0] {
                return Err(format!("a projective matrix is not allowed ({refuse})"));
            }
            let cols = [0, 1, 2].map(|c| Vec3::new(m[c][0], m[c][1], m[c][2]));
            let a = Mat3::from_cols(cols[0], cols[1], cols[2]);
            let det = a.determinant();
            let s = uniform(cols.map(Vec3::length)).filter(|_| det > 0.0);
            let orthogonal = s.is_some_and(|s| {
                let tol = SIMILARITY_TOLERANCE * s * s;
                cols[0].dot(cols[1]).abs() <= tol
                    && cols[1].dot(cols[2]).abs() <= tol
                    && cols[0].dot(cols[2]).abs() <= tol
            });
            let Some(s) = s.filter(|_| orthogonal) else {
                return Err(format!(
                    "the matrix has non-uniform scale, shear or mirroring ({refuse})"
                ));
            };
            let rotation = Quat::from_mat3(&(a * (1.0 / s)));
            Similarity::new(rotation, s, Vec3::new(m[3][0], m[3][1], m[3][2]))
        }
    }
}

/// The common value of three positive, finite scale factors equal to within
/// [`SIMILARITY_TOLERANCE`] (the first when exactly equal, else their mean).
fn uniform(s: [f32; 3]) -> Option<f32> {
    if !s.iter().all(|v| v.is_finite() && *v > 0.0) {
        return None;
    }
    let (lo, hi) = (s[0].min(s[1]).min(s[2]), s[0].max(s[1]).max(s[2]));
    if hi - lo > SIMILARITY_TOLERANCE * hi {
        return None;
    }
    Some(if lo == hi {
        s[0]
    } else {
        (s[0] + s[1] + s[2]) / 3.0
    })
}

impl Reader<'_> {
    /// Places the node's mesh (one instance per triangle primitive) and takes its camera.
    fn add_node(&mut self, node: &gltf::Node<'_>, world: Similarity) -> Result<()> {
        if let Some(cam) = node.camera() {
            self.add_camera(node, &cam, world)?;
        }
        let Some(mesh) = node.mesh() else {
            return Ok(());
        };
        let name = match (node.name(), mesh.name()) {
            (Some(n), _) if !n.is_empty() => n.to_string(),
            (_, Some(m)) if !m.is_empty() => m.to_string(),
            _ => format!("node{}", node.index()),
        };
        let triangles: Vec<gltf::Primitive<'_>> = mesh
            .primitives()
            .filter(|p| p.mode() == Mode::Triangles)
            .collect();
        let skipped = mesh.primitives().count() - triangles.len();
        if self.meshes_seen.insert(mesh.index()) {
            // Counted once per mesh, however many nodes place it.
            self.ignored.not_triangles += skipped;
            self.ignored.morph_targets += mesh
                .primitives()
                .filter(|p| p.morph_targets().next().is_some())
                .count();
        }
        for prim in &triangles {
            let key = (mesh.index(), prim.index());
            if !self.models.contains_key(&key) {
                let file = self.load_primitive(&mesh, prim)?;
                self.models.insert(key, file);
            }
            let block_name = if triangles.len() == 1 {
                name.clone()
            } else {
                format!("{name}/{}", prim.index())
            };
            if let Some(file) = self.models.get(&key) {
                place_file(&mut self.scene, file, world, None, &block_name);
            }
        }
        Ok(())
    }

    fn add_camera(
        &mut self,
        node: &gltf::Node<'_>,
        cam: &gltf::Camera<'_>,
        world: Similarity,
    ) -> Result<()> {
        let gltf::camera::Projection::Perspective(p) = cam.projection() else {
            self.ignored.orthographic += 1;
            return Ok(());
        };
        if self.camera_node.is_some() {
            self.ignored.extra_cameras += 1;
            return Ok(());
        }
        // A glTF camera looks down its local −Z, +Y up.
        let eye = world.point(Vec3::ZERO);
        let fov_deg = p.yfov().to_degrees();
        let camera = Camera {
            eye,
            at: eye + world.direction(Vec3::NEG_Z),
            up: world.direction(Vec3::Y),
            fov_deg,
        };
        if !(camera.at.is_finite() && camera.up.is_finite() && fov_deg > 0.0 && fov_deg < 180.0) {
            return Err(Error::invalid(
                self.source,
                format!(
                    "{}: the camera's yfov must be in (0, π) radians",
                    node_label(node)
                ),
            ));
        }
        self.scene.camera = Some(camera);
        self.camera_node = Some(node_label(node));
        Ok(())
    }

    /// Reads one triangle primitive as a model and adds it to the scene.
    fn load_primitive(
        &mut self,
        mesh: &gltf::Mesh<'_>,
        prim: &gltf::Primitive<'_>,
    ) -> Result<LoadedFile> {
        let mesh_name = mesh.name().unwrap_or("");
        let what = if mesh_name.is_empty() {
            format!("mesh {} primitive {}", mesh.index(), prim.index())
        } else {
            format!(
                "mesh '{mesh_name}' (mesh {}) primitive {}",
                mesh.index(),
                prim.index()
            )
        };
        let wrap = |m: String| Error::invalid(self.source, format!("{what}: {m}"));
        let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
            return Err(wrap("no POSITION attribute".into()));
        };
        if pos.data_type() != DataType::F32 || pos.dimensions() != Dimensions::Vec3 {
            return Err(wrap(
                "POSITION must be float VEC3 (quantized positions are not supported)".into(),
            ));
        }
        let positions: Vec<Vec3> = self
            .floats(&pos, "POSITION")?
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        let n = positions.len();
        let indices: Vec<u32> = match prim.indices() {
            Some(acc) => self.indices(&acc)?,
            None => (0..n as u32).collect(),
        };
        if !indices.len().is_multiple_of(3) {
            return Err(wrap(format!(
                "{} indices do not make whole triangles",
                indices.len()
            )));
        }
        let triangles: Vec<[u32; 3]> = indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();

        let gm = prim.material();
        let (material, clamped) = material_of(&gm);
        if gm.index().is_none() {
            self.ignored.no_material += 1;
        }
        // Counted once per material.
        if gm.index().is_some_and(|i| self.materials_seen.insert(i)) {
            let pbr = gm.pbr_metallic_roughness();
            if pbr.base_color_texture().is_some()
                || pbr.metallic_roughness_texture().is_some()
                || gm.emissive_texture().is_some()
                || gm.normal_texture().is_some()
                || gm.occlusion_texture().is_some()
            {
                self.ignored.textured_materials += 1;
            }
            if gm.double_sided() {
                self.ignored.double_sided += 1;
            }
            if clamped {
                self.ignored.clamped_materials += 1;
            }
        }
        let vertex_reflectance = match prim.get(&gltf::Semantic::Colors(0)) {
            None => None,
            Some(acc) => {
                let k = match acc.dimensions() {
                    Dimensions::Vec3 => 3,
                    Dimensions::Vec4 => 4,
                    _ => return Err(wrap("COLOR_0 must be VEC3 or VEC4".into())),
                };
                let values = self.floats(&acc, "COLOR_0")?;
                if values.len() / k != n {
                    return Err(wrap(format!(
                        "COLOR_0 has {} values for {n} vertices",
                        values.len() / k
                    )));
                }
                // glTF: the vertex colour multiplies the base colour (1 without a material).
                let base = if gm.index().is_some() {
                    gm.pbr_metallic_roughness().base_color_factor()
                } else {
                    [1.0; 4]
                };
                let mut out = Vec::with_capacity(n);
                for (i, c) in values.chunks_exact(k).enumerate() {
                    let rgb = [0, 1, 2].map(|j| c[j] * base[j]);
                    if !rgb.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)) {
                        return Err(wrap(format!(
                            "vertex {i}: COLOR_0 × base colour {rgb:?} is outside [0, 1]"
                        )));
                    }
                    if rgb.iter().any(|&v| v > MAX_VERTEX_REFLECTANCE) {
                        self.ignored.clamped_colours += 1;
                    }
                    out.push(Rgb(rgb.map(|v| v.min(MAX_VERTEX_REFLECTANCE))));
                }
                Some(out)
            }
        };
        let part_source = Source(format!("{} [{what}]", self.source));
        let parts = MeshParts {
            name: mesh_name.to_string(),
            positions,
            triangle_materials: vec![0; triangles.len()],
            triangles,
            materials: vec![material],
            vertex_reflectance,
        };
        let mesh = Mesh::new(&part_source, parts)?;
        let vertex_count = mesh.vertex_count() as u32;
        let unused = unused_vertices(&mesh);
        let m = self.scene.add_model(Model {
            mesh: Arc::new(mesh),
            source: part_source.clone(),
            source_vertices: None,
        });
        Ok(LoadedFile {
            models: vec![m],
            vertex_count,
            unused,
            source: part_source,
        })
    }

    /// A buffer's bytes: the GLB's BIN chunk, a `data:` URI or a file beside the scene.
    fn buffer(&mut self, buffer: &gltf::Buffer<'_>) -> Result<&[u8]> {
        let i = buffer.index();
        let uri = match buffer.source() {
            gltf::buffer::Source::Bin => None,
            gltf::buffer::Source::Uri(u) => Some(u),
        };
        // Cached by URI: buffers that name the same data hold it once.
        if let Some(u) = uri
            && !self.buffers.contains_key(u)
        {
            let data = self.uri_bytes(i, u)?;
            self.buffers.insert(u.to_string(), data);
        }
        let data: &[u8] = match uri {
            None => self.blob.ok_or_else(|| {
                Error::invalid(
                    self.source,
                    format!("buffer {i} refers to the GLB's binary chunk, which is missing"),
                )
            })?,
            Some(u) => self.buffers.get(u).map_or(&[][..], Vec::as_slice),
        };
        if data.len() < buffer.length() {
            return Err(Error::invalid(
                self.source,
                format!(
                    "buffer {i} holds {} bytes, but its byteLength is {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        Ok(data)
    }

    fn uri_bytes(&self, i: usize, uri: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((kind, payload)) = rest.split_once(',') else {
                return Err(Error::invalid(
                    self.source,
                    format!("buffer {i}: a data: URI without a comma"),
                ));
            };
            if !kind.ends_with(";base64") {
                return Err(Error::invalid(
                    self.source,
                    format!("buffer {i}: only base64 data: URIs are read"),
                ));
            }
            return decode_base64(payload).ok_or_else(|| {
                Error::invalid(
                    self.source,
                    format!("buffer {i}: the data: URI is not valid base64"),
                )
            });
        }
        if uri.contains("://") {
            return Err(Error::invalid(
                self.source,
                format!("buffer {i}: URI '{uri}' is not a file path relative to the scene"),
            ));
        }
        let Some(dir) = self.dir else {
            return Err(Error::invalid(
                self.source,
                format!("buffer {i}: external buffer '{uri}' is not read here"),
            ));
        };
        let path: PathBuf = dir.join(percent_decode(uri));
        std::fs::read(&path).map_err(|e| {
            Error::invalid(
                self.source,
                format!("buffer {i}: cannot read '{}': {e}", path.display()),
            )
        })
    }

    /// The bytes of an accessor's elements (`count` strided elements of `size` bytes),
    /// checked against its view and buffer: the data and the stride.
    fn elements(&mut self, acc: &gltf::Accessor<'_>, what: &str) -> Result<(Vec<u8>, usize)> {
        let source = self.source;
        let label = format!("accessor {} ({what})", acc.index());
        let fail = |m: String| Error::invalid(source, format!("{label}: {m}"));
        if acc.sparse().is_some() {
            return Err(fail("sparse accessors are not supported".into()));
        }
        let Some(view) = acc.view() else {
            return Err(fail(
                "no bufferView (an all-zero accessor) is not supported".into(),
            ));
        };
        let size = acc.size();
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(fail(format!(
                "byteStride {stride} is below the element size {size}"
            )));
        }
        let (offset, length, count) = (view.offset(), view.length(), acc.count());
        let data = self.buffer(&view.buffer())?;
        let end_of_view = offset.checked_add(length);
        if end_of_view.is_none_or(|e| e > data.len()) {
            return Err(Error::invalid(
                source,
                format!(
                    "bufferView {}: bytes {offset}..+{length} run past its buffer's {} bytes",
                    view.index(),
                    data.len()
                ),
            ));
        }
        let view_bytes = &data[offset..offset + length];
        let needed = match count {
            0 => Some(0),
            _ => (count - 1)
                .checked_mul(stride)
                .and_then(|b| b.checked_add(size))
                .and_then(|b| b.checked_add(acc.offset())),
        };
        if needed.is_none_or(|b| b > view_bytes.len()) {
            return Err(Error::invalid(
                source,
                format!(
                    "{label}: {count} elements at offset {} run past bufferView {}'s {} bytes",
                    acc.offset(),
                    view.index(),
                    view_bytes.len()
                ),
            ));
        }
        let mut out = Vec::with_capacity(count * size);
        for k in 0..count {
            let start = acc.offset() + k * stride;
            out.extend_from_slice(&view_bytes[start..start + size]);
        }
        Ok((out, size))
    }

    /// An accessor's values as f32, normalised integers mapped to [0, 1].
    fn floats(&mut self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<f32>> {
        let (bytes, _) = self.elements(acc, what)?;
        let normalized = acc.normalized();
        let values = match acc.data_type() {
            DataType::F32 => bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            DataType::U8 if normalized => bytes.iter().map(|&b| f32::from(b) / 255.0).collect(),
            DataType::U16 if normalized => bytes
                .chunks_exact(2)
                .map(|b| f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0)
                .collect(),
            _ => {
                return Err(Error::invalid(
                    self.source,
                    format!(
                        "accessor {} ({what}): must be float or normalised unsigned byte/short",
                        acc.index()
                    ),
                ));
            }
        };
        Ok(values)
    }

    /// An index accessor's values.
    fn indices(&mut self, acc: &gltf::Accessor<'_>) -> Result<Vec<u32>> {
        if acc.dimensions() != Dimensions::Scalar {
            return Err(Error::invalid(
                self.source,
                format!("accessor {} (indices): must be SCALAR", acc.index()),
            ));
        }
        let (bytes, _) = self.elements(acc, "indices")?;
        Ok(match acc.data_type() {
            DataType::U8 => bytes.iter().map(|&b| u32::from(b)).collect(),
            DataType::U16 => bytes
                .chunks_exact(2)
                .map(|b| u32::from(u16::from_le_bytes([b[0], b[1]])))
                .collect(),
            DataType::U32 => bytes
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            _ => {
                return Err(Error::invalid(
                    self.source,
                    format!(
                        "accessor {} (indices): must be unsigned byte, short or int",
                        acc.index()
                    ),
                ));
            }
        })
    }
}

/// A material's reflectance (`baseColorFactor` RGB, clamped to
/// [`MAX_VERTEX_REFLECTANCE`]; grey without a material) and emittance (`emissiveFactor` ×
/// `KHR_materials_emissive_strength`), and whether the reflectance was clamped.
fn material_of(m: &gltf::Material<'_>) -> (Material, bool) {
    let Some(index) = m.index() else {
        return (Material::default_grey(), false);
    };
    let [r, g, b, _] = m.pbr_metallic_roughness().base_color_factor();
    let base = [r, g, b];
    // Only values in (0.95, 1] are clamped; anything outside [0, 1] is refused by the
    // mesh's validation.
    let clamped = base.iter().any(|&v| v > MAX_VERTEX_REFLECTANCE && v <= 1.0);
    let reflectance = base.map(|v| {
        if v > MAX_VERTEX_REFLECTANCE && v <= 1.0 {
            MAX_VERTEX_REFLECTANCE
        } else {
            v
        }
    });
    let strength = m.emissive_strength().unwrap_or(1.0);
    let emittance = m.emissive_factor().map(|e| e * strength);
    let name = match m.name() {
        Some(n) if !n.is_empty() => n.to_string(),
        _ => format!("material {index}"),
    };
    (
        Material {
            name,
            reflectance: Rgb(reflectance),
            emittance: Rgb(emittance),
        },
        clamped,
    )
}

/// Decodes standard base64 (RFC 4648, `=` padding optional); None on any other character.
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let text = text.trim_end_matches('=');
    let mut out = Vec::with_capacity(text.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// A URI path with its `%XX` escapes decoded (others left as they are).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_percent_escapes_decode() {
        assert_eq!(decode_base64("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(decode_base64("aGVsbG8").unwrap(), b"hello");
        assert_eq!(decode_base64("").unwrap(), b"");
        assert!(decode_base64("a b").is_none());
        assert_eq!(percent_decode("my%20mesh.bin"), "my mesh.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%2"), "a%2");
    }

    #[test]
    fn similarities_pass_and_the_rest_is_refused() {
        assert_eq!(uniform([2.0, 2.0, 2.0]), Some(2.0));
        assert!(uniform([1.0, 1.0, 1.0 + 1e-7]).is_some());
        assert_eq!(uniform([1.0, 2.0, 1.0]), None);
        assert_eq!(uniform([-1.0, -1.0, -1.0]), None);
        assert_eq!(uniform([0.0, 0.0, 0.0]), None);
    }
}
