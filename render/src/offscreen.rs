//! Offscreen targets and readback to RGBA images.

use crate::RenderError;
use crate::camera::OrbitCamera;
use crate::context::RenderContext;
use crate::renderer::{DEPTH_FORMAT, Renderer};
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

/// Colour (optionally multisampled), resolve and depth textures plus a readback buffer.
#[derive(Debug)]
pub struct OffscreenTarget {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    resolve: Option<wgpu::Texture>,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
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
        let tex = |label: &str, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let copy = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let (color, resolve) = if sample_count > 1 {
            (
                tex("color-msaa", OFFSCREEN_FORMAT, sample_count, attach),
                Some(tex("color", OFFSCREEN_FORMAT, 1, copy)),
            )
        } else {
            (tex("color", OFFSCREEN_FORMAT, 1, copy), None)
        };
        let depth = tex("depth", DEPTH_FORMAT, sample_count, attach);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_bytes_per_row(width)) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            width,
            height,
            color,
            resolve,
            depth,
            readback,
        })
    }

    /// Draw a frame of `scene` and read it back.
    pub fn render(
        &self,
        ctx: &RenderContext,
        renderer: &Renderer,
        scene: &Scene,
        camera: &OrbitCamera,
        t_secs: f32,
    ) -> Result<Image, RenderError> {
        let frame = renderer.prepare(&ctx.device, scene, camera, t_secs, self.width, self.height);
        let color_view = self.color.create_view(&Default::default());
        let resolve_view = self.resolve.as_ref().map(|t| t.create_view(&Default::default()));
        let depth_view = self.depth.create_view(&Default::default());
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("offscreen"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: resolve_view.as_ref(),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(frame.clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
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
            renderer.paint(&mut pass, &frame);
        }
        let bpr = padded_bytes_per_row(self.width);
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: self.resolve.as_ref().unwrap_or(&self.color),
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
        ctx.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            // The receiver waits below; a send error means it is gone and nothing is lost.
            let _ = tx.send(r);
        });
        ctx.device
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
