//! The renderer: long-lived pipelines, draw data kept across frames (buffers rewritten, not
//! re-created), drawing into any texture view
//! (a window's surface, an egui paint callback's pass or an offscreen texture).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::camera::OrbitCamera;
use crate::geometry::{self, LineInstance, MeshVertex, OverlayVertex};
use crate::scene::Scene;

/// The WGSL source of every pipeline.
pub const SCENE_WGSL: &str = include_str!("../shaders/scene.wgsl");

/// Depth buffer format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    viewport_px: [f32; 4],
    light_dir: [f32; 4],
}

/// Pipelines for one colour format and sample count.
#[derive(Debug)]
pub struct Renderer {
    line: wgpu::RenderPipeline,
    mesh: wgpu::RenderPipeline,
    overlay: wgpu::RenderPipeline,
    globals_layout: wgpu::BindGroupLayout,
    color_format: wgpu::TextureFormat,
    sample_count: u32,
}

/// A vertex buffer that lives across frames: rewritten with `Queue::write_buffer`, grown
/// (to the next power of two) only when the data no longer fits.
#[derive(Debug)]
struct VertexBuffer {
    label: &'static str,
    buffer: Option<wgpu::Buffer>,
    count: u32,
}

impl VertexBuffer {
    const fn new(label: &'static str) -> Self {
        Self {
            label,
            buffer: None,
            count: 0,
        }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8], count: usize) {
        self.count = count as u32;
        if bytes.is_empty() {
            return;
        }
        let needed = bytes.len() as u64;
        if self.buffer.as_ref().is_none_or(|b| b.size() < needed) {
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: needed.next_power_of_two().max(4096),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let Some(b) = &self.buffer {
            queue.write_buffer(b, 0, bytes);
        }
    }

    /// The buffer and its element count, when there is something to draw.
    fn drawable(&self) -> Option<(&wgpu::Buffer, u32)> {
        self.buffer
            .as_ref()
            .filter(|_| self.count > 0)
            .map(|b| (b, self.count))
    }

    /// Bytes allocated on the GPU.
    fn capacity_bytes(&self) -> u64 {
        self.buffer.as_ref().map_or(0, wgpu::Buffer::size)
    }
}

/// The GPU-side draw data of one view, kept across frames: the camera uniform and the
/// tessellated scene. Upload a scene with [`Renderer::upload_scene`] when it (or the target
/// size) changes and the camera with [`Renderer::upload_camera`] every frame.
#[derive(Debug)]
pub struct FrameData {
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    lines: VertexBuffer,
    mesh: VertexBuffer,
    overlay: VertexBuffer,
    /// Target size the scene was tessellated for (lines and legend are in pixels).
    scene_size_px: Option<(u32, u32)>,
    /// Clear colour of the frame (linear).
    pub clear: wgpu::Color,
}

impl FrameData {
    /// The target size the uploaded scene was tessellated for (`None` before the first upload).
    pub fn scene_size_px(&self) -> Option<(u32, u32)> {
        self.scene_size_px
    }

    /// GPU bytes held by the vertex buffers (they grow, they are not re-created per frame).
    pub fn vertex_capacity_bytes(&self) -> u64 {
        self.lines.capacity_bytes() + self.mesh.capacity_bytes() + self.overlay.capacity_bytes()
    }
}

impl Renderer {
    /// Build the pipelines.
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SCENE_WGSL.into()),
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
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
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4, 4 => Float32];
        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];
        let overlay_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];
        let make = |label: &str,
                    vs: &str,
                    fs: &str,
                    array_stride: usize,
                    step_mode: wgpu::VertexStepMode,
                    attributes: &[wgpu::VertexAttribute],
                    depth: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: array_stride as u64,
                        step_mode,
                        attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth),
                    depth_compare: Some(if depth {
                        wgpu::CompareFunction::LessEqual
                    } else {
                        wgpu::CompareFunction::Always
                    }),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let line = make(
            "lines",
            "vs_line",
            "fs_flat",
            size_of::<LineInstance>(),
            wgpu::VertexStepMode::Instance,
            &line_attrs,
            true,
        );
        let mesh = make(
            "mesh",
            "vs_mesh",
            "fs_mesh",
            size_of::<MeshVertex>(),
            wgpu::VertexStepMode::Vertex,
            &mesh_attrs,
            true,
        );
        let overlay = make(
            "overlay",
            "vs_overlay",
            "fs_flat",
            size_of::<OverlayVertex>(),
            wgpu::VertexStepMode::Vertex,
            &overlay_attrs,
            false,
        );
        Self {
            line,
            mesh,
            overlay,
            globals_layout,
            color_format,
            sample_count,
        }
    }

    /// Colour format the pipelines draw into.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    /// MSAA sample count.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// Long-lived draw data for one view (empty until a scene is uploaded).
    pub fn create_frame_data(&self, device: &wgpu::Device) -> FrameData {
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &self.globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        FrameData {
            globals,
            bind_group,
            lines: VertexBuffer::new("lines"),
            mesh: VertexBuffer::new("mesh"),
            overlay: VertexBuffer::new("overlay"),
            scene_size_px: None,
            clear: wgpu::Color::WHITE,
        }
    }

    /// Tessellate `scene` for a target of `width_px x height_px` and write it into `frame`'s
    /// buffers (growing them only when it no longer fits).
    pub fn upload_scene(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &mut FrameData,
        scene: &Scene,
        width_px: u32,
        height_px: u32,
    ) {
        let geom = geometry::build(scene, width_px, height_px);
        frame
            .lines
            .write(device, queue, bytemuck::cast_slice(&geom.lines), geom.lines.len());
        frame
            .mesh
            .write(device, queue, bytemuck::cast_slice(&geom.mesh), geom.mesh.len());
        frame.overlay.write(
            device,
            queue,
            bytemuck::cast_slice(&geom.overlay),
            geom.overlay.len(),
        );
        frame.scene_size_px = Some((width_px, height_px));
        let bg = crate::scene::srgb_rgba(scene.background_srgb, 1.0);
        frame.clear = wgpu::Color {
            r: f64::from(bg[0]),
            g: f64::from(bg[1]),
            b: f64::from(bg[2]),
            a: 1.0,
        };
    }

    /// Write the camera of time `t_secs` for a target of the given size into `frame`.
    pub fn upload_camera(
        &self,
        queue: &wgpu::Queue,
        frame: &FrameData,
        camera: &OrbitCamera,
        t_secs: f32,
        width_px: u32,
        height_px: u32,
    ) {
        let aspect = width_px as f32 / height_px.max(1) as f32;
        let eye = camera.eye_at(t_secs);
        let light = (eye - camera.target).normalize_or_zero() + Vec3::new(0.0, 0.0, 0.6);
        let globals = Globals {
            view_proj: camera.view_proj(aspect, t_secs).to_cols_array_2d(),
            viewport_px: [width_px as f32, height_px as f32, 0.0, 0.0],
            light_dir: light.normalize_or_zero().extend(0.0).to_array(),
        };
        queue.write_buffer(&frame.globals, 0, bytemuck::bytes_of(&globals));
    }

    /// Record the draws of a prepared frame into a render pass (which must have a
    /// [`DEPTH_FORMAT`] depth attachment and this renderer's colour format and sample count).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, frame: &FrameData) {
        pass.set_bind_group(0, &frame.bind_group, &[]);
        if let Some((buf, n)) = frame.mesh.drawable() {
            pass.set_pipeline(&self.mesh);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..n, 0..1);
        }
        if let Some((buf, n)) = frame.lines.drawable() {
            pass.set_pipeline(&self.line);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..6, 0..n);
        }
        if let Some((buf, n)) = frame.overlay.drawable() {
            pass.set_pipeline(&self.overlay);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..n, 0..1);
        }
    }
}
