//! Turning a [`Scene`] into GPU-ready arrays: line-segment instances, mesh triangles and
//! overlay triangles. Pure CPU code, tested without a GPU.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::colormap::ColorMap;
use crate::font;
use crate::scene::{MarkerShape, Path, PathColors, Scene, srgb_rgba};

/// One thick line segment (an instance of six vertices).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineInstance {
    /// Start, metres.
    pub p0: [f32; 3],
    /// End, metres.
    pub p1: [f32; 3],
    /// Colour at the start (linear RGBA).
    pub c0: [f32; 4],
    /// Colour at the end.
    pub c1: [f32; 4],
    /// Width, pixels.
    pub width_px: f32,
}

/// A mesh vertex.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position, metres.
    pub pos: [f32; 3],
    /// Normal.
    pub normal: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// An overlay vertex in pixels (origin top left).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct OverlayVertex {
    /// Position, pixels.
    pub pos_px: [f32; 2],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// Everything to upload for one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Geometry {
    /// Line segments (paths, boxes, grid, segments, axes).
    pub lines: Vec<LineInstance>,
    /// Triangles (cylinders, markers).
    pub mesh: Vec<MeshVertex>,
    /// Pixel-space triangles (legend).
    pub overlay: Vec<OverlayVertex>,
}

/// Catmull-Rom resampling with `sub` segments per input segment; scalars interpolate linearly.
pub fn smooth(points: &[Vec3], values: &[f32], sub: usize) -> (Vec<Vec3>, Vec<f32>) {
    if points.len() < 3 || sub < 2 {
        return (points.to_vec(), values.to_vec());
    }
    let n = points.len();
    let mut out_p = Vec::with_capacity((n - 1) * sub + 1);
    let mut out_v = Vec::with_capacity((n - 1) * sub + 1);
    for i in 0..n - 1 {
        let p0 = points[i.saturating_sub(1)];
        let p1 = points[i];
        let p2 = points[i + 1];
        let p3 = points[(i + 2).min(n - 1)];
        for k in 0..sub {
            let t = k as f32 / sub as f32;
            let (t2, t3) = (t * t, t * t * t);
            let p = 0.5
                * (2.0 * p1
                    + (p2 - p0) * t
                    + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
                    + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3);
            out_p.push(p);
            if let (Some(a), Some(b)) = (values.get(i), values.get(i + 1)) {
                out_v.push(a + (b - a) * t);
            }
        }
    }
    out_p.push(points[n - 1]);
    if let Some(v) = values.last() {
        out_v.push(*v);
    }
    (out_p, out_v)
}

fn push_path(out: &mut Vec<LineInstance>, path: &Path) {
    let finite: Vec<usize> = (0..path.points.len())
        .filter(|&i| path.points[i].is_finite())
        .collect();
    let pts: Vec<Vec3> = finite.iter().map(|&i| path.points[i]).collect();
    let (pts, colors): (Vec<Vec3>, Vec<[f32; 4]>) = match &path.colors {
        PathColors::Scalar { values, map } => {
            let vals: Vec<f32> = finite
                .iter()
                .map(|&i| values.get(i).copied().unwrap_or(f32::NAN))
                .collect();
            let (p, v) = if path.smooth {
                smooth(&pts, &vals, 4)
            } else {
                (pts, vals)
            };
            let c = v.iter().map(|t| map.linear_rgba(*t)).collect();
            (p, c)
        }
        PathColors::Solid(c) => {
            let p = if path.smooth { smooth(&pts, &[], 4).0 } else { pts };
            let n = p.len();
            (p, vec![*c; n])
        }
    };
    for i in 1..pts.len() {
        out.push(LineInstance {
            p0: pts[i - 1].to_array(),
            p1: pts[i].to_array(),
            c0: colors[i - 1],
            c1: colors[i],
            width_px: path.width_px,
        });
    }
}

fn line(out: &mut Vec<LineInstance>, a: Vec3, b: Vec3, color: [f32; 4], width_px: f32) {
    out.push(LineInstance {
        p0: a.to_array(),
        p1: b.to_array(),
        c0: color,
        c1: color,
        width_px,
    });
}

fn tri(out: &mut Vec<MeshVertex>, a: Vec3, b: Vec3, c: Vec3, color: [f32; 4]) {
    let n = (b - a).cross(c - a).normalize_or_zero().to_array();
    for p in [a, b, c] {
        out.push(MeshVertex {
            pos: p.to_array(),
            normal: n,
            color,
        });
    }
}

fn rect(out: &mut Vec<OverlayVertex>, [x, y, w, h]: [f32; 4], top: [f32; 4], bottom: [f32; 4]) {
    let v = |px: f32, py: f32, c: [f32; 4]| OverlayVertex {
        pos_px: [px, py],
        color: c,
    };
    out.extend([
        v(x, y, top),
        v(x + w, y, top),
        v(x + w, y + h, bottom),
        v(x, y, top),
        v(x + w, y + h, bottom),
        v(x, y + h, bottom),
    ]);
}

/// The colour bar with its title and 0 / 0.5 / 1 labels, at the right edge of the image.
pub fn legend_overlay(
    out: &mut Vec<OverlayVertex>,
    title: &str,
    map: &ColorMap,
    width_px: u32,
    height_px: u32,
) {
    let (w, h) = (width_px as f32, height_px as f32);
    let scale = if h >= 480.0 { 2.0 } else { 1.0 };
    let margin = 10.0 * scale;
    let bar_w = 10.0 * scale;
    let text_h = font::height_px(scale);
    let label_w = font::text_width_px("0.5", scale);
    let bar_x = w - margin - label_w - 4.0 * scale - bar_w;
    let top = margin + text_h + 6.0 * scale;
    let bottom = h - margin - text_h * 0.5;
    let ink = srgb_rgba([40, 40, 40], 1.0);
    let title_x = (w - margin - font::text_width_px(title, scale)).max(0.0);
    for r in font::text_rects(title, title_x, margin, scale) {
        rect(out, r, ink, ink);
    }
    // Frame, then 32 gradient bands (the top is 1).
    rect(
        out,
        [bar_x - 1.0, top - 1.0, bar_w + 2.0, bottom - top + 2.0],
        ink,
        ink,
    );
    let bands = 32;
    let band_h = (bottom - top) / bands as f32;
    for i in 0..bands {
        let t_top = 1.0 - i as f32 / bands as f32;
        let t_bot = 1.0 - (i + 1) as f32 / bands as f32;
        rect(
            out,
            [bar_x, top + i as f32 * band_h, bar_w, band_h],
            map.linear_rgba(t_top),
            map.linear_rgba(t_bot),
        );
    }
    for (label, t) in [("1", 1.0_f32), ("0.5", 0.5), ("0", 0.0)] {
        let y = top + (1.0 - t) * (bottom - top) - text_h * 0.5;
        for r in font::text_rects(label, bar_x + bar_w + 4.0 * scale, y, scale) {
            rect(out, r, ink, ink);
        }
    }
}

/// Tessellate a scene for an image of the given size.
pub fn build(scene: &Scene, width_px: u32, height_px: u32) -> Geometry {
    let mut g = Geometry::default();
    if let Some(grid) = &scene.grid {
        let color = srgb_rgba([205, 205, 200], 1.0);
        let n = (grid.half_extent_m / grid.spacing_m.max(1e-4)).floor() as i32;
        for i in -n..=n {
            let o = i as f32 * grid.spacing_m;
            let e = grid.half_extent_m;
            line(
                &mut g.lines,
                grid.centre + Vec3::new(o, -e, 0.0),
                grid.centre + Vec3::new(o, e, 0.0),
                color,
                1.0,
            );
            line(
                &mut g.lines,
                grid.centre + Vec3::new(-e, o, 0.0),
                grid.centre + Vec3::new(e, o, 0.0),
                color,
                1.0,
            );
        }
    }
    for b in &scene.boxes {
        let color = srgb_rgba([120, 120, 120], 1.0);
        let c = |i: u32| {
            Vec3::new(
                if i & 1 != 0 { b.max.x } else { b.min.x },
                if i & 2 != 0 { b.max.y } else { b.min.y },
                if i & 4 != 0 { b.max.z } else { b.min.z },
            )
        };
        for i in 0..8u32 {
            for bit in [1u32, 2, 4] {
                if i & bit == 0 {
                    line(&mut g.lines, c(i), c(i | bit), color, 1.5);
                }
            }
        }
    }
    for cyl in &scene.cylinders {
        let body = srgb_rgba([170, 190, 210], 1.0);
        let rim = srgb_rgba([60, 80, 110], 1.0);
        let n = 32;
        let at = |k: usize, z: f32| {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            cyl.base + Vec3::new(cyl.radius_m * a.cos(), cyl.radius_m * a.sin(), z)
        };
        for k in 0..n {
            let (a0, a1) = (at(k, 0.0), at(k + 1, 0.0));
            let (b0, b1) = (at(k, cyl.height_m), at(k + 1, cyl.height_m));
            tri(&mut g.mesh, a0, a1, b1, body);
            tri(&mut g.mesh, a0, b1, b0, body);
            tri(&mut g.mesh, cyl.base, a1, a0, body);
            line(&mut g.lines, b0, b1, rim, 2.0);
        }
    }
    for m in &scene.markers {
        let s = m.size_m * 0.5;
        match m.shape {
            MarkerShape::Start => {
                let color = srgb_rgba([250, 250, 250], 1.0);
                let v = [Vec3::X, Vec3::Y, Vec3::NEG_X, Vec3::NEG_Y];
                for k in 0..4 {
                    let (a, b) = (m.at + v[k] * s, m.at + v[(k + 1) % 4] * s);
                    tri(&mut g.mesh, a, b, m.at + Vec3::Z * s, color);
                    tri(&mut g.mesh, b, a, m.at - Vec3::Z * s, color);
                }
            }
            MarkerShape::End => {
                let color = srgb_rgba([30, 30, 30], 1.0);
                for axis in 0..3 {
                    for sign in [-1.0_f32, 1.0] {
                        let n = Vec3::from(std::array::from_fn::<f32, 3, _>(|k| {
                            if k == axis { sign } else { 0.0 }
                        }));
                        let (u, w) = (n.any_orthonormal_vector(), n.cross(n.any_orthonormal_vector()));
                        let c = m.at + n * s;
                        let q = [
                            c + (u + w) * s,
                            c + (u - w) * s,
                            c + (-u - w) * s,
                            c + (-u + w) * s,
                        ];
                        tri(&mut g.mesh, q[0], q[1], q[2], color);
                        tri(&mut g.mesh, q[0], q[2], q[3], color);
                    }
                }
            }
        }
    }
    for s in &scene.segments {
        line(&mut g.lines, s.from, s.to, s.color, s.width_px);
    }
    for a in &scene.axes {
        for (axis, srgb) in [
            (Vec3::X, [215, 50, 40]),
            (Vec3::Y, [40, 160, 60]),
            (Vec3::Z, [40, 80, 220]),
        ] {
            line(
                &mut g.lines,
                a.at,
                a.at + a.rotation * axis * a.length_m,
                srgb_rgba(srgb, 1.0),
                2.0,
            );
        }
    }
    // Overlay paths first, the primary path last so that it is on top where they cross.
    for p in scene.paths.iter().skip(1) {
        push_path(&mut g.lines, p);
    }
    if let Some(p) = scene.paths.first() {
        push_path(&mut g.lines, p);
    }
    if let Some(l) = &scene.legend {
        legend_overlay(&mut g.overlay, &l.title, &l.map, width_px, height_px);
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_passes_through_the_points() {
        let pts = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(2.0, 1.0, 0.5),
        ];
        let vals = vec![0.0, 0.25, 0.5, 1.0];
        let (p, v) = smooth(&pts, &vals, 4);
        assert_eq!(p.len(), 13);
        assert_eq!(v.len(), 13);
        for (i, q) in pts.iter().enumerate() {
            assert!((p[i * 4] - *q).length() < 1e-6);
            assert!((v[i * 4] - vals[i]).abs() < 1e-6);
        }
    }

    #[test]
    fn nan_points_are_skipped_not_drawn() {
        let mut s = Scene::new();
        s.paths.push(Path::primary(
            vec![Vec3::ZERO, Vec3::NAN, Vec3::X, Vec3::Y],
            vec![0.0, 0.5, 1.0, 1.0],
        ));
        let g = build(&s, 64, 48);
        assert!(
            g.lines
                .iter()
                .all(|l| l.p0.iter().chain(&l.p1).all(|v| v.is_finite()))
        );
        assert!(!g.lines.is_empty());
    }
}
