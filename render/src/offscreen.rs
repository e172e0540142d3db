//! Offscreen targets and readback to RGBA images.

use crate::RenderError;
use crate::camera::OrbitCamera;
use crate::context::RenderContext;
use crate::renderer::{DEPTH_FORMAT, FrameData, Renderer};
use crate::scene::Scene;

/// The colour format of offscreen images: 8-bit RGBA, sRGB-encoded.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// An RGBA8 image, rows top to bottom, no padding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }
}

/// Bytes per row of a readback buffer: `width * 4` rounded up to wgpu's copy alignment (256).
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// Drop the row padding of a readback buffer.
pub fn unpad_rows(padded: &[u8], width: u32, height: u32, padded_bpr: u32) -> Vec<u8> {
    let row = (width * 4) as usize;
    let mut out = Vec::with_capacity(row * height as usize);
    for y in 0..height as usize {
        let start = y * padded_bpr as usize;
        out.extend_from_slice(&padded[start..start + row]);
    }
    out
}

/// The format of the texture a display (egui) samples: the same bytes as
/// [`OFFSCREEN_FORMAT`] (sRGB-encoded), read without decoding, as egui expects.
pub const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Colour (optionally multisampled), resolve and depth textures plus a readback buffer.
///
/// The single-sample texture (the resolve target, or the colour target without MSAA) is an
/// [`DISPLAY_FORMAT`] texture that is rendered through an [`OFFSCREEN_FORMAT`] view: the
/// pipelines write sRGB-encoded bytes, a display samples them as they are
/// ([`OffscreenTarget::display_view`]) and [`OffscreenTarget::read_image`] copies them out.
#[derive(Debug)]
pub struct OffscreenTarget {
    width: u32,
    height: u32,
    sample_count: u32,
    /// The single-sample texture (resolve target with MSAA).
    output: wgpu::Texture,
    output_srgb_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    /// Draw data of the [`OffscreenTarget::render`] convenience.
    frame: Option<FrameData>,
}

impl OffscreenTarget {
    /// Targets of `width x height` for `sample_count` samples.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        sample_count: u32,
    ) -> Result<Self, RenderError> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::Size { width, height, max });
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let tex = |label: &str, format, samples, usage, view_formats: &[wgpu::TextureFormat]| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats,
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let output = tex(
            "offscreen output",
            DISPLAY_FORMAT,
            1,
            attach | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING,
            &[OFFSCREEN_FORMAT],
        );
        let msaa =
            (sample_count > 1).then(|| tex("offscreen msaa", OFFSCREEN_FORMAT, sample_count, attach, &[]));
        let depth = tex("offscreen depth", DEPTH_FORMAT, sample_count, attach, &[]);
        let output_srgb_view = output.create_view(&wgpu::TextureViewDescriptor {
            format: Some(OFFSCREEN_FORMAT),
            ..Default::default()
        });
        let msaa_view = msaa.as_ref().map(|t| t.create_view(&Default::default()));
        let depth_view = depth.create_view(&Default::default());
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_bytes_per_row(width)) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            width,
            height,
            sample_count,
            output,
            output_srgb_view,
            msaa_view,
            depth_view,
            readback,
            frame: None,
        })
    }

    /// Width and height, pixels.
    pub fn size_px(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// MSAA sample count.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// A view of the finished image for a display to sample ([`DISPLAY_FORMAT`]).
    pub fn display_view(&self) -> wgpu::TextureView {
        self.output.create_view(&wgpu::TextureViewDescriptor {
            format: Some(DISPLAY_FORMAT),
            ..Default::default()
        })
    }

    /// Record and submit the draws of `frame` (uploaded by `renderer`, which must have been
    /// built for [`OFFSCREEN_FORMAT`] and this target's sample count).
    pub fn draw(&self, device: &wgpu::Device, queue: &wgpu::Queue, renderer: &Renderer, frame: &FrameData) {
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen draw"),
        });
        self.encode_pass(&mut enc, renderer, frame);
        queue.submit([enc.finish()]);
    }

    fn encode_pass(&self, enc: &mut wgpu::CommandEncoder, renderer: &Renderer, frame: &FrameData) {
        let (view, resolve) = match &self.msaa_view {
            Some(m) => (m, Some(&self.output_srgb_view)),
            None => (&self.output_srgb_view, None),
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("offscreen"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(frame.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        renderer.paint(&mut pass, frame);
    }

    /// Copy the finished image back to the CPU (waits for the GPU).
    pub fn read_image(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Image, RenderError> {
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen readback"),
        });
        let bpr = padded_bytes_per_row(self.width);
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.output,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(bpr),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            // The receiver waits below; a send error means it is gone and nothing is lost.
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let rgba = {
            let view = self
                .readback
                .get_mapped_range(..)
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            unpad_rows(&view, self.width, self.height, bpr)
        };
        self.readback.unmap();
        Ok(Image {
            width: self.width,
            height: self.height,
            rgba,
        })
    }

    /// Draw a frame of `scene` and read it back (the scene is uploaded on every call; a view
    /// that redraws one scene keeps its own [`FrameData`] and uses [`OffscreenTarget::draw`]).
    pub fn render(
        &mut self,
        ctx: &RenderContext,
        renderer: &Renderer,
        scene: &Scene,
        camera: &OrbitCamera,
        t_secs: f32,
    ) -> Result<Image, RenderError> {
        let frame = self
            .frame
            .get_or_insert_with(|| renderer.create_frame_data(&ctx.device));
        renderer.upload_scene(&ctx.device, &ctx.queue, frame, scene, self.width, self.height);
        renderer.upload_camera(&ctx.queue, frame, camera, t_secs, self.width, self.height);
        let frame = self
            .frame
            .as_ref()
            .ok_or_else(|| RenderError::Readback("no draw data".into()))?;
        self.draw(&ctx.device, &ctx.queue, renderer, frame);
        self.read_image(&ctx.device, &ctx.queue)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_padding_is_aligned_and_removed() {
        assert_eq!(padded_bytes_per_row(64), 256);
        assert_eq!(padded_bytes_per_row(65), 512);
        assert_eq!(padded_bytes_per_row(33), 256);
        let (w, h) = (33u32, 3u32);
        let bpr = padded_bytes_per_row(w);
        let mut padded = vec![0xEEu8; (bpr * h) as usize];
        for y in 0..h {
            for x in 0..w * 4 {
                padded[(y * bpr + x) as usize] = (y * 7 + x) as u8;
            }
        }
        let out = unpad_rows(&padded, w, h, bpr);
        assert_eq!(out.len(), (w * h * 4) as usize);
        assert!(!out.contains(&0xEE));
        assert_eq!(out[(w * 4) as usize], 7);
    }
}
