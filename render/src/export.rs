//! PNG and animated PNG (APNG) files.

use std::io::Write;
use std::path::Path;

use crate::RenderError;
use crate::offscreen::Image;

fn encoder<W: Write>(w: W, width: u32, height: u32) -> png::Encoder<'static, W> {
    let mut e = png::Encoder::new(w, width, height);
    e.set_color(png::ColorType::Rgba);
    e.set_depth(png::BitDepth::Eight);
    e.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    e
}

/// PNG bytes of an image.
pub fn png_bytes(img: &Image) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut w = encoder(&mut out, img.width, img.height)
            .write_header()
            .map_err(|e| RenderError::Export(e.to_string()))?;
        w.write_image_data(&img.rgba)
            .map_err(|e| RenderError::Export(e.to_string()))?;
    }
    Ok(out)
}

/// Write an image as PNG.
pub fn save_png(img: &Image, path: &Path) -> Result<(), RenderError> {
    let bytes = png_bytes(img)?;
    std::fs::write(path, bytes).map_err(|e| RenderError::Export(format!("{}: {e}", path.display())))
}

/// Write frames as an animated PNG that loops forever, `frame_secs` per frame.
pub fn save_apng(frames: &[Image], frame_secs: f32, path: &Path) -> Result<(), RenderError> {
    let first = frames
        .first()
        .ok_or_else(|| RenderError::Export("no frames".into()))?;
    if frames
        .iter()
        .any(|f| (f.width, f.height) != (first.width, first.height))
    {
        return Err(RenderError::Export("frames differ in size".into()));
    }
    let file =
        std::fs::File::create(path).map_err(|e| RenderError::Export(format!("{}: {e}", path.display())))?;
    let mut e = encoder(std::io::BufWriter::new(file), first.width, first.height);
    let err = |e: png::EncodingError| RenderError::Export(e.to_string());
    e.set_animated(frames.len() as u32, 0).map_err(err)?;
    let ms = (frame_secs * 1000.0).round().clamp(1.0, 65535.0) as u16;
    e.set_frame_delay(ms, 1000).map_err(err)?;
    let mut w = e.write_header().map_err(err)?;
    for f in frames {
        w.write_image_data(&f.rgba).map_err(err)?;
    }
    w.finish().map_err(err)
}

/// Decode a PNG file to RGBA8 (used by snapshot tests and to check exports).
pub fn load_png(path: &Path) -> Result<Image, RenderError> {
    let file =
        std::fs::File::open(path).map_err(|e| RenderError::Export(format!("{}: {e}", path.display())))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = dec.read_info().map_err(|e| RenderError::Export(e.to_string()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| RenderError::Export("image too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| RenderError::Export(e.to_string()))?;
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(RenderError::Export(format!(
            "{}: expected 8-bit RGBA, got {:?} {:?}",
            path.display(),
            info.color_type,
            info.bit_depth
        )));
    }
    buf.truncate(info.buffer_size());
    Ok(Image {
        width: info.width,
        height: info.height,
        rgba: buf,
    })
}
