//! The FABCO feedback view: a wgpu renderer of 3-D paths coloured by a scalar (feasibility),
//! with the scene around them, an orbit camera that auto-rotates as a pure function of time,
//! and offscreen rendering with readback for export and headless snapshot tests.
//!
//! Knows nothing of robots: it draws polylines with scalars, boxes, cylinders and markers.

pub mod camera;
pub mod colormap;
pub mod compare;
pub mod context;
pub mod export;
pub mod font;
pub mod geometry;
pub mod offscreen;
pub mod reference;
pub mod renderer;
pub mod scene;

pub use camera::{Bounds, OrbitCamera};
pub use colormap::ColorMap;
pub use context::RenderContext;
pub use offscreen::{Image, OffscreenTarget};
pub use renderer::{FrameData, Renderer};
pub use scene::Scene;

/// Errors of the renderer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter at all.
    #[error("no graphics adapter: {0}")]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("cannot create a graphics device: {0}")]
    Device(String),
    /// A target size the device cannot hold.
    #[error("image size {width}x{height} not supported (1..={max} per side)")]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Device limit.
        max: u32,
    },
    /// Reading the image back failed.
    #[error("reading the image back failed: {0}")]
    Readback(String),
    /// Writing or reading an image file failed.
    #[error("image file: {0}")]
    Export(String),
}

/// Render one image of `scene` offscreen (a convenience over [`OffscreenTarget`]).
pub fn render_image(
    ctx: &RenderContext,
    scene: &Scene,
    camera: &OrbitCamera,
    t_secs: f32,
    width: u32,
    height: u32,
    sample_count: u32,
) -> Result<Image, RenderError> {
    let renderer = Renderer::new(&ctx.device, offscreen::OFFSCREEN_FORMAT, sample_count);
    OffscreenTarget::new(&ctx.device, width, height, sample_count)?
        .render(ctx, &renderer, scene, camera, t_secs)
}
