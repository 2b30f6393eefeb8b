//! The wgpu renderer shared by the page (WebGPU or WebGL2) and the CLI (any native adapter).
//! It owns pipelines and buffers; callers hand it plain vertex data and a target view.

use super::scene::{ColorVertex, Fit, TexVertex};
use super::DRAW_WGSL;
use bytemuck::{Pod, Zeroable};
use image::RgbaImage;
use std::sync::Arc;

/// A GPU buffer that is written in place and only replaced when the data outgrows it, so a frame
/// of posing uploads positions without creating anything. Buffers are never created mapped: a
/// mapped creation throws on a lost WebGPU device, and wgpu would turn that into a panic.
struct GrowBuffer {
    buffer: Option<wgpu::Buffer>,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl GrowBuffer {
    fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        GrowBuffer {
            buffer: None,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            label,
        }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let need = (bytes.len() as u64).max(16).next_multiple_of(4);
        if self.buffer.as_ref().is_none_or(|b| b.size() < need) {
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: need.next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            }));
        }
        if let Some(b) = &self.buffer {
            // Writes must be a multiple of 4 bytes; every vertex and index type here is.
            queue.write_buffer(b, 0, bytes);
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no graphics adapter is available: {0}")]
    NoAdapter(String),
    #[error("the graphics device could not be created: {0}")]
    Device(String),
    #[error("cannot draw to the canvas: {0}")]
    Surface(String),
    #[error("cannot read the rendered image back: {0}")]
    Readback(String),
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    xform: [f32; 4],
    tint: [f32; 4],
}

/// Background of the view (premultiplied, opaque).
pub const CLEAR: wgpu::Color = wgpu::Color {
    r: 0.93,
    g: 0.94,
    b: 0.96,
    a: 1.0,
};

/// A picture on its way to the GPU, a band of rows at a time (straight alpha, at the size sent).
struct Upload {
    texture: wgpu::Texture,
    data: Arc<RgbaImage>,
    next_row: u32,
}

/// `rgba` with premultiplied alpha, written into `scratch` — or `rgba` itself when it is opaque
/// (every photo is its own premultiplied form).
fn premultiplied<'a>(rgba: &'a [u8], scratch: &'a mut Vec<u8>) -> &'a [u8] {
    if rgba.chunks_exact(4).all(|p| p[3] == 255) {
        return rgba;
    }
    scratch.clear();
    scratch.extend_from_slice(rgba);
    for p in scratch.chunks_exact_mut(4) {
        let a = u16::from(p[3]);
        for c in &mut p[..3] {
            *c = ((u16::from(*c) * a + 127) / 255) as u8;
        }
    }
    scratch
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    format: wgpu::TextureFormat,
    /// What the target is cleared to (premultiplied): the view's grey, or an export's colour
    /// or transparency.
    clear: wgpu::Color,
    mesh_pipeline: wgpu::RenderPipeline,
    flat_pipeline: wgpu::RenderPipeline,
    texture_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    /// Uniforms for the mesh (opacity 1) and the faded backdrop.
    mesh_uniforms: wgpu::Buffer,
    backdrop_uniforms: wgpu::Buffer,
    mesh_group: wgpu::BindGroup,
    backdrop_group: wgpu::BindGroup,
    texture_group: Option<wgpu::BindGroup>,
    /// A picture still being sent to the GPU, and the band of it being premultiplied.
    upload: Option<Upload>,
    band: Vec<u8>,
    vertices: GrowBuffer,
    indices: GrowBuffer,
    index_count: u32,
    backdrop: wgpu::Buffer,
    overlay: GrowBuffer,
    overlay_count: u32,
    /// Flat triangles drawn behind the character (onion skins), after the backdrop.
    underlay: GrowBuffer,
    underlay_count: u32,
    /// Overlay colours converted for an sRGB target, reused between frames.
    converted: Vec<ColorVertex>,
}

const BACKDROP_OPACITY: f32 = 0.3;

fn vertex_layout<'a>(
    stride: usize,
    attrs: &'a [wgpu::VertexAttribute],
) -> wgpu::VertexBufferLayout<'a> {
    wgpu::VertexBufferLayout {
        array_stride: stride as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: attrs,
    }
}

impl Renderer {
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, format: wgpu::TextureFormat) -> Self {
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("draw.wgsl"),
            source: wgpu::ShaderSource::Wgsl(DRAW_WGSL.into()),
        });
        let target = [Some(wgpu::ColorTargetState {
            format,
            blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let pipeline = |label: &str,
                        entry: (&str, &str),
                        groups: &[Option<&wgpu::BindGroupLayout>],
                        buffer: wgpu::VertexBufferLayout<'_>| {
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(entry.0),
                    compilation_options: Default::default(),
                    buffers: &[Some(buffer)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry.1),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let tex_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2];
        let col_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];
        let mesh_pipeline = pipeline(
            "mesh",
            ("vs_mesh", "fs_mesh"),
            &[Some(&uniform_layout), Some(&texture_layout)],
            vertex_layout(std::mem::size_of::<TexVertex>(), &tex_attrs),
        );
        let flat_pipeline = pipeline(
            "flat",
            ("vs_flat", "fs_flat"),
            &[Some(&uniform_layout)],
            vertex_layout(std::mem::size_of::<ColorVertex>(), &col_attrs),
        );
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let uniforms = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<Uniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let mesh_uniforms = uniforms("mesh uniforms");
        let backdrop_uniforms = uniforms("backdrop uniforms");
        let group = |buf: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &uniform_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buf.as_entire_binding(),
                }],
            })
        };
        let mesh_group = group(&mesh_uniforms);
        let backdrop_group = group(&backdrop_uniforms);
        let backdrop = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("backdrop"),
            size: (6 * std::mem::size_of::<TexVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Renderer {
            device,
            queue,
            format,
            clear: CLEAR,
            mesh_pipeline,
            flat_pipeline,
            texture_layout,
            sampler,
            mesh_uniforms,
            backdrop_uniforms,
            mesh_group,
            backdrop_group,
            texture_group: None,
            upload: None,
            band: Vec::new(),
            vertices: GrowBuffer::new("mesh vertices", wgpu::BufferUsages::VERTEX),
            indices: GrowBuffer::new("mesh indices", wgpu::BufferUsages::INDEX),
            index_count: 0,
            backdrop,
            overlay: GrowBuffer::new("overlay", wgpu::BufferUsages::VERTEX),
            overlay_count: 0,
            underlay: GrowBuffer::new("underlay", wgpu::BufferUsages::VERTEX),
            underlay_count: 0,
            converted: Vec::new(),
        }
    }

    /// The background frames are drawn on: an opaque colour, or transparent with `None`.
    pub fn set_background(&mut self, rgb: Option<[u8; 3]>) {
        let c = |v: u8| f64::from(v) / 255.0;
        self.clear = match rgb {
            Some([r, g, b]) => wgpu::Color {
                r: c(r),
                g: c(g),
                b: c(b),
                a: 1.0,
            },
            None => wgpu::Color::TRANSPARENT,
        };
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Uploads the picture (straight alpha) as a premultiplied texture, shrunk if the device
    /// cannot hold it at full size.
    pub fn set_image(&mut self, img: &RgbaImage) {
        self.set_shared_image(Arc::new(img.clone()));
    }

    /// [`Renderer::set_image`] for a picture the caller shares (no copy is made).
    pub fn set_shared_image(&mut self, img: Arc<RgbaImage>) {
        self.begin_image(img);
        while !self.upload_image(usize::MAX) {}
    }

    /// Starts uploading the picture as [`Renderer::set_image`] does, to be sent a band of rows
    /// at a time by [`Renderer::upload_image`]; until it is all there, the character is not
    /// drawn (the overlay is).
    pub fn begin_image(&mut self, img: Arc<RgbaImage>) {
        let max = self.device.limits().max_texture_dimension_2d.max(1);
        let data = if img.width() > max || img.height() > max {
            let s = max as f32 / img.width().max(img.height()) as f32;
            let (w, h) = (
                ((img.width() as f32 * s) as u32).max(1),
                ((img.height() as f32 * s) as u32).max(1),
            );
            Arc::new(image::imageops::resize(
                img.as_ref(),
                w,
                h,
                image::imageops::FilterType::Triangle,
            ))
        } else {
            img
        };
        // Sample in the target's encoding, so the bytes written out are the picture's bytes.
        let format = if self.format.is_srgb() {
            wgpu::TextureFormat::Rgba8UnormSrgb
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        };
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("picture"),
            size: wgpu::Extent3d {
                width: data.width(),
                height: data.height(),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        self.texture_group = None;
        self.upload = Some(Upload {
            texture,
            data,
            next_row: 0,
        });
    }

    /// Sends the next rows of the picture begun by [`Renderer::begin_image`], about `budget`
    /// bytes (at least one row); true once the whole picture is on the GPU (or none was begun).
    pub fn upload_image(&mut self, budget: usize) -> bool {
        let Some(up) = &mut self.upload else {
            return true;
        };
        let (w, h) = up.data.dimensions();
        let row_bytes = 4 * w as usize;
        let rows = ((budget / row_bytes.max(1)).max(1) as u32).min(h - up.next_row);
        let start = up.next_row as usize * row_bytes;
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &up.texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: up.next_row,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            },
            premultiplied(
                &up.data.as_raw()[start..start + rows as usize * row_bytes],
                &mut self.band,
            ),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row_bytes as u32),
                rows_per_image: Some(rows),
            },
            wgpu::Extent3d {
                width: w,
                height: rows,
                depth_or_array_layers: 1,
            },
        );
        up.next_row += rows;
        if up.next_row < h {
            return false;
        }
        let view = up
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        self.texture_group = Some(self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("picture"),
            layout: &self.texture_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        }));
        self.upload = None;
        true
    }

    /// The textured mesh and the image size it was built on (for the backdrop quad).
    pub fn set_mesh(&mut self, vertices: &[TexVertex], triangles: &[[u32; 3]], image: [u32; 2]) {
        let (w, h) = (image[0] as f32, image[1] as f32);
        let quad = [
            TexVertex {
                pos: [0.0, 0.0],
                uv: [0.0, 0.0],
            },
            TexVertex {
                pos: [w, 0.0],
                uv: [1.0, 0.0],
            },
            TexVertex {
                pos: [w, h],
                uv: [1.0, 1.0],
            },
            TexVertex {
                pos: [0.0, 0.0],
                uv: [0.0, 0.0],
            },
            TexVertex {
                pos: [w, h],
                uv: [1.0, 1.0],
            },
            TexVertex {
                pos: [0.0, h],
                uv: [0.0, 1.0],
            },
        ];
        self.queue
            .write_buffer(&self.backdrop, 0, bytemuck::cast_slice(&quad));
        self.set_triangles(triangles);
        self.set_vertices(vertices);
    }

    /// The mesh's vertices (positions and texture coordinates), written in place: while posing
    /// only this changes.
    pub fn set_vertices(&mut self, vertices: &[TexVertex]) {
        if !vertices.is_empty() {
            self.vertices
                .write(&self.device, &self.queue, bytemuck::cast_slice(vertices));
        }
    }

    /// The mesh's triangles in drawing order (back to front).
    pub fn set_triangles(&mut self, triangles: &[[u32; 3]]) {
        self.index_count = (triangles.len() * 3) as u32;
        if !triangles.is_empty() {
            self.indices
                .write(&self.device, &self.queue, bytemuck::cast_slice(triangles));
        }
    }

    /// Overlay triangles; colours are premultiplied sRGB and converted here if the target is linear.
    pub fn set_overlay(&mut self, vertices: &[ColorVertex]) {
        self.overlay_count = vertices.len() as u32;
        write_flat(
            &self.device,
            &self.queue,
            &mut self.overlay,
            &mut self.converted,
            self.format.is_srgb(),
            vertices,
        );
    }

    /// Flat triangles drawn under the character (and over the backdrop).
    pub fn set_underlay(&mut self, vertices: &[ColorVertex]) {
        self.underlay_count = vertices.len() as u32;
        write_flat(
            &self.device,
            &self.queue,
            &mut self.underlay,
            &mut self.converted,
            self.format.is_srgb(),
            vertices,
        );
    }

    /// Draws backdrop (optional), underlay, textured mesh (optional) and overlay into `view`.
    pub fn render(&self, view: &wgpu::TextureView, fit: &Fit, textured: bool, backdrop: bool) {
        let xform = fit.clip_xform();
        let u = |opacity: f32| Uniforms {
            xform,
            tint: [opacity, 0.0, 0.0, 0.0],
        };
        self.queue
            .write_buffer(&self.mesh_uniforms, 0, bytemuck::bytes_of(&u(1.0)));
        self.queue.write_buffer(
            &self.backdrop_uniforms,
            0,
            bytemuck::bytes_of(&u(BACKDROP_OPACITY)),
        );
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(self.clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some(tex) = &self.texture_group {
                pass.set_pipeline(&self.mesh_pipeline);
                pass.set_bind_group(1, tex, &[]);
                if backdrop {
                    pass.set_bind_group(0, &self.backdrop_group, &[]);
                    pass.set_vertex_buffer(0, self.backdrop.slice(..));
                    pass.draw(0..6, 0..1);
                }
                if let (Some(vb), n @ 1..) = (&self.underlay.buffer, self.underlay_count) {
                    pass.set_pipeline(&self.flat_pipeline);
                    pass.set_bind_group(0, &self.mesh_group, &[]);
                    pass.set_vertex_buffer(0, vb.slice(..));
                    pass.draw(0..n, 0..1);
                    pass.set_pipeline(&self.mesh_pipeline);
                    pass.set_bind_group(1, tex, &[]);
                }
                if let (true, Some(vb), Some(ib)) =
                    (textured, &self.vertices.buffer, &self.indices.buffer)
                {
                    if self.index_count > 0 {
                        pass.set_bind_group(0, &self.mesh_group, &[]);
                        pass.set_vertex_buffer(0, vb.slice(..));
                        pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..self.index_count, 0, 0..1);
                    }
                }
            }
            if let (Some(vb), n @ 1..) = (&self.overlay.buffer, self.overlay_count) {
                pass.set_pipeline(&self.flat_pipeline);
                pass.set_bind_group(0, &self.mesh_group, &[]);
                pass.set_vertex_buffer(0, vb.slice(..));
                pass.draw(0..n, 0..1);
            }
        }
        self.queue.submit(Some(encoder.finish()));
    }
}

fn to_linear(c: [f32; 4]) -> [f32; 4] {
    // Un-premultiply, decode sRGB, premultiply again.
    let a = c[3];
    if a <= 0.0 {
        return [0.0; 4];
    }
    let dec = |v: f32| {
        let v = (v / a).clamp(0.0, 1.0);
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    [dec(c[0]) * a, dec(c[1]) * a, dec(c[2]) * a, a]
}

/// Uploads flat vertices into `buffer`, converting their colours for an sRGB target (whose
/// blending works in linear light) through the `scratch` list.
fn write_flat(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &mut GrowBuffer,
    scratch: &mut Vec<ColorVertex>,
    srgb: bool,
    vertices: &[ColorVertex],
) {
    if vertices.is_empty() {
        return;
    }
    if srgb {
        scratch.clear();
        scratch.extend(vertices.iter().map(|v| ColorVertex {
            pos: v.pos,
            colour: to_linear(v.colour),
        }));
        buffer.write(device, queue, bytemuck::cast_slice(scratch));
    } else {
        buffer.write(device, queue, bytemuck::cast_slice(vertices));
    }
}
