//! The GPU renderer (feature `gpu`): report §3.5's display — b = e + ρ max(0, n·E(x)) from
//! the vector irradiance map, per fragment — with wgpu and WGSL, offscreen. The map goes up
//! as [`gpu_scene`](super::gpu_scene) lays it out (pieces with their leaves' domain
//! coordinates; per leaf a cubic polynomial in monomials), so one shader serves every basis
//! pair. It renders into a 32-bit float target and reads it back as an [`Image`] of linear
//! b, so exposure, sRGB and the file formats are the software renderer's.
//!
//! No GPU is needed: wgpu runs on Mesa's lavapipe (Vulkan) or llvmpipe (GL through EGL).

use super::{HARMONIC_SLOTS, Image, LEAF_SLOTS, gpu_scene};
use crate::error::{Error, Result};
use crate::mesh::{Camera, Rgb, Scene};
use crate::solution::IrradianceMap;
use glam::{Mat4, Vec3, Vec4};
use std::time::Instant;
use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("shader.wgsl");

/// An IEEE half float as f32 (the Rgba16Float target's texels).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = i32::from((h >> 10) & 0x1f);
    let mantissa = f32::from(h & 0x3ff);
    sign * match exponent {
        0 => mantissa * 2f32.powi(-24),
        31 if mantissa == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        e => (1.0 + mantissa / 1024.0) * 2f32.powi(e - 15),
    }
}

fn gpu_error(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Option(format!("gpu renderer: {what}: {e}"))
}

/// An adapter and its device, made once and reused for many images.
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    adapter: String,
    /// Rgba32Float where the adapter renders to it, else Rgba16Float (GL's llvmpipe).
    format: wgpu::TextureFormat,
}

/// What a render took.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpuTimings {
    /// Building the upload on the CPU (pieces, polynomials).
    pub prepare_seconds: f64,
    /// Upload, draw and read back.
    pub gpu_seconds: f64,
    /// Pieces drawn.
    pub pieces: usize,
}

impl GpuRenderer {
    /// Opens the first adapter wgpu finds (Vulkan, else GL), software ones included.
    pub fn new() -> Result<GpuRenderer> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN | wgpu::Backends::GL,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| gpu_error("no adapter (Vulkan or GL)", e))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hofcr"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| gpu_error("device", e))?;
        let float32 = adapter
            .get_texture_format_features(wgpu::TextureFormat::Rgba32Float)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT);
        let format = if float32 {
            wgpu::TextureFormat::Rgba32Float
        } else {
            wgpu::TextureFormat::Rgba16Float
        };
        // Validation errors come back as a `Result` here, not as wgpu's default panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("hofcr shading"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("hofcr map"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                // The leaves' vector polynomials, then their harmonics.
                fragment_storage(1),
                fragment_storage(2),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("hofcr"),
            bind_group_layouts: &[Some(&layout)],
            ..Default::default()
        });
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Uint32, 6 => Uint32, 2 => Float32x3, 3 => Float32x2, 4 => Float32x3, 5 => Float32x3
        ];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("hofcr"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<super::GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_error("the shading pipeline", e));
        }
        Ok(GpuRenderer {
            device,
            queue,
            pipeline,
            layout,
            adapter: format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type),
            format,
        })
    }

    /// The adapter in use, for logs.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// Renders `map` on `scene` through `camera` at `width` × `height` (the software
    /// renderer's conventions: the same camera frame and field of view, row 0 at the top,
    /// linear b per pixel, `covered` where a surface is seen).
    pub fn render(
        &self,
        scene: &Scene,
        map: &IrradianceMap,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<(Image, GpuTimings)> {
        let limit = self.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > limit || height > limit {
            return Err(Error::Option(format!(
                "image size {width} × {height}: the GPU renders 1 to {limit} pixels a side"
            )));
        }
        let view_proj = view_projection(scene, camera, width, height)?;
        let t = Instant::now();
        let upload = gpu_scene(scene, map)?;
        let prepare_seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let device = &self.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let pixel_bytes = self.format.block_copy_size(None).unwrap_or(16);
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("pieces"),
            contents: bytemuck::cast_slice(&upload.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let leaves = storage_buffer(device, "leaves", &upload.leaf_polynomials, LEAF_SLOTS);
        let harmonics = storage_buffer(device, "harmonics", &upload.leaf_harmonics, HARMONIC_SLOTS);
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("camera"),
            contents: bytemuck::cast_slice(&view_proj.to_cols_array()),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("map"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: leaves.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: harmonics.as_entire_binding(),
                },
            ],
        });
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("b"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let depth = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let target_view = target.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        let row = (width * pixel_bytes).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shade"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        // Alpha 0: not covered.
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.draw(0..upload.vertices.len() as u32, 0..1);
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(height),
                },
            },
            size,
        );
        self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(memory.pop()) {
            return Err(gpu_error("out of GPU memory", e));
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_error("drawing", e));
        }
        let slice = readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver waits below; a send can only fail if it is gone.
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_error("waiting for the frame", e))?;
        rx.recv()
            .map_err(|e| gpu_error("reading back", e))?
            .map_err(|e| gpu_error("reading back", e))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| gpu_error("reading back", e))?;
        let mut pixels = Vec::with_capacity((width * height) as usize);
        let mut covered = Vec::with_capacity((width * height) as usize);
        for y in 0..height as usize {
            let line = &data[y * row as usize..][..(width * pixel_bytes) as usize];
            // The mapped bytes need not be aligned: read the channels one by one.
            let half = pixel_bytes == 8;
            let value = |b: &[u8], c: usize| {
                if half {
                    f16_to_f32(u16::from_le_bytes([b[2 * c], b[2 * c + 1]]))
                } else {
                    f32::from_le_bytes([b[4 * c], b[4 * c + 1], b[4 * c + 2], b[4 * c + 3]])
                }
            };
            for p in line.chunks_exact(pixel_bytes as usize) {
                pixels.push(Rgb([value(p, 0), value(p, 1), value(p, 2)]));
                covered.push(value(p, 3) > 0.5);
            }
        }
        drop(data);
        readback.unmap();
        Ok((
            Image {
                width,
                height,
                pixels,
                covered,
            },
            GpuTimings {
                prepare_seconds,
                gpu_seconds: t.elapsed().as_secs_f64(),
                pieces: upload.vertices.len() / 3,
            },
        ))
    }
}

/// The camera of the software renderer as a clip-space matrix: view axes f = at − eye,
/// r = f × up, u = r × f; x_ndc = (x·r) / (z tan(fov/2) aspect), y_ndc = (x·u) / (z tan),
/// reversed depth in [0, 1] between a near plane at 1e-5 of the scene's diagonal (the
/// software renderer's) and a far plane beyond the whole scene.
fn view_projection(scene: &Scene, camera: &Camera, width: u32, height: u32) -> Result<Mat4> {
    let f = (camera.at - camera.eye).normalize_or_zero();
    let r = f.cross(camera.up).normalize_or_zero();
    if f == Vec3::ZERO || r == Vec3::ZERO || !(camera.fov_deg > 0.0 && camera.fov_deg < 180.0) {
        return Err(Error::Option(
            "camera: eye and target must differ, up must not be parallel to the view, fov in (0, 180)".into(),
        ));
    }
    let u = r.cross(f);
    let b = scene.bounds();
    let diag = b.diagonal().max(1e-9);
    let near = 1e-5 * diag;
    let far = (b.center() - camera.eye).length() + 2.0 * diag;
    let tan = (camera.fov_deg.to_radians() / 2.0).tan();
    let aspect = width as f32 / height as f32;
    // Rows: clip = (x_c / (tan aspect), y_c / tan, far (z_c − near) / (far − near), z_c).
    let view = Mat4::from_cols(
        Vec4::new(r.x, u.x, f.x, 0.0),
        Vec4::new(r.y, u.y, f.y, 0.0),
        Vec4::new(r.z, u.z, f.z, 0.0),
        Vec4::new(
            -r.dot(camera.eye),
            -u.dot(camera.eye),
            -f.dot(camera.eye),
            1.0,
        ),
    );
    // Reversed depth, z_ndc = A + B / z_c: 1 at the near plane, 0 at the far one. With a
    // float depth buffer its precision is nearly uniform in relative terms, so a light a
    // millimetre below a ceiling metres away does not fight with it.
    let a = -near / (far - near);
    let b = near * far / (far - near);
    let proj = Mat4::from_cols(
        Vec4::new(1.0 / (tan * aspect), 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0 / tan, 0.0, 0.0),
        Vec4::new(0.0, 0.0, a, 1.0),
        Vec4::new(0.0, 0.0, b, 0.0),
    );
    Ok(proj * view)
}

/// A read-only storage buffer the fragment shader reads at `binding`.
/// A storage buffer holding `data`, or one zero block of `slots` vec4s when it is empty (a
/// binding may not be empty).
fn storage_buffer(
    device: &wgpu::Device,
    label: &str,
    data: &[[f32; 4]],
    slots: usize,
) -> wgpu::Buffer {
    let zero = vec![[0.0f32; 4]; if data.is_empty() { slots } else { 0 }];
    let contents = if data.is_empty() { &zero[..] } else { data };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::STORAGE,
    })
}

fn fragment_storage(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

#[cfg(test)]
mod tests {
    use super::f16_to_f32;

    #[test]
    fn half_floats_decode() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x7bff), 65504.0);
        assert_eq!(f16_to_f32(0x0001), 2f32.powi(-24));
        assert_eq!(f16_to_f32(0x0000), 0.0);
        assert!(f16_to_f32(0x7c00).is_infinite());
    }
}
