//! The reference scenes: fixed synthetic scenes whose images are the renderer's goldens
//! (`tests/snapshots/*.png`, drawn by lavapipe). The snapshot tests and the GPU check
//! (`fabco gpu-check`, which redraws them on another adapter and compares) draw the same ones.

use glam::{Quat, Vec3};

use crate::scene::{Axes, Cylinder, Grid, Legend, Marker, MarkerShape, Path, Segment, WireBox, srgb_rgba};
use crate::{Bounds, ColorMap, Image, OrbitCamera, RenderContext, RenderError, Scene, render_image};

/// Width of a reference image, pixels.
pub const REFERENCE_WIDTH_PX: u32 = 320;
/// Height of a reference image, pixels.
pub const REFERENCE_HEIGHT_PX: u32 = 240;

/// A fixed synthetic path: a rising spiral (metres), with the scalar ramping from 0 to 1 along it.
pub fn ramp_path() -> (Vec<Vec3>, Vec<f32>) {
    let n = 60;
    let pts = (0..n)
        .map(|i| {
            let t = i as f32 / (n - 1) as f32;
            let a = t * 5.0;
            Vec3::new(0.15 * a.cos() * (1.0 - 0.5 * t), 0.1 * a.sin(), -0.2 + 0.35 * t)
        })
        .collect();
    let vals = (0..n).map(|i| i as f32 / (n - 1) as f32).collect();
    (pts, vals)
}

/// The ramp path in a bench-like scene: workspace box, grid, vial, pipette, start and end
/// markers, axes every 15 points and the legend.
pub fn bench_scene() -> Scene {
    let (pts, vals) = ramp_path();
    let mut s = Scene::new();
    s.boxes.push(WireBox {
        min: Vec3::new(-0.25, -0.15, -0.225),
        max: Vec3::new(0.25, 0.15, 0.225),
    });
    s.grid = Some(Grid {
        centre: Vec3::new(0.0, 0.0, -0.225),
        half_extent_m: 0.3,
        spacing_m: 0.05,
    });
    s.cylinders.push(Cylinder {
        base: Vec3::new(0.12, 0.05, -0.225),
        radius_m: 0.01,
        height_m: 0.05,
    });
    let last = *pts.last().expect("the ramp has points");
    s.segments.push(Segment {
        from: last,
        to: last - Vec3::Z * 0.195,
        width_px: 3.0,
        color: srgb_rgba([90, 90, 100], 1.0),
    });
    s.markers.push(Marker {
        at: pts[0],
        shape: MarkerShape::Start,
        size_m: 0.02,
    });
    s.markers.push(Marker {
        at: last,
        shape: MarkerShape::End,
        size_m: 0.02,
    });
    for p in pts.iter().step_by(15) {
        s.axes.push(Axes {
            at: *p,
            rotation: Quat::IDENTITY,
            length_m: 0.03,
        });
    }
    s.paths.push(Path::primary(pts, vals));
    s.legend = Some(Legend {
        title: "FEASIBILITY W".into(),
        map: ColorMap::VIRIDIS,
    });
    s
}

/// [`bench_scene`] with two earlier demonstrations as muted overlay paths.
pub fn overlay_scene() -> Scene {
    let mut scene = bench_scene();
    let (pts, _) = ramp_path();
    let shifted = |dx: f32, dz: f32| {
        pts.iter()
            .map(|p| *p + Vec3::new(dx, 0.03, dz))
            .collect::<Vec<_>>()
    };
    scene
        .paths
        .push(Path::muted(shifted(0.04, -0.02), [230, 120, 40]));
    scene
        .paths
        .push(Path::muted(shifted(-0.05, 0.01), [120, 120, 120]));
    scene
}

/// The camera framing `s` at the reference size.
pub fn reference_camera(s: &Scene) -> OrbitCamera {
    let bounds = s.bounds().unwrap_or(Bounds {
        min: Vec3::splat(-0.1),
        max: Vec3::splat(0.1),
    });
    OrbitCamera::framing(&bounds, REFERENCE_WIDTH_PX as f32 / REFERENCE_HEIGHT_PX as f32)
}

/// One reference image: the golden's name, the scene and the time on the auto-rotation.
fn draw(ctx: &RenderContext, scene: &Scene, t_secs: f32) -> Result<Image, RenderError> {
    render_image(
        ctx,
        scene,
        &reference_camera(scene),
        t_secs,
        REFERENCE_WIDTH_PX,
        REFERENCE_HEIGHT_PX,
        1,
    )
}

/// Every reference image, by golden name: `ramp_path_t0`, `ramp_path_t3`, `overlay_paths` and
/// `empty_scene`.
pub fn reference_images(ctx: &RenderContext) -> Result<Vec<(&'static str, Image)>, RenderError> {
    let bench = bench_scene();
    Ok(vec![
        ("ramp_path_t0", draw(ctx, &bench, 0.0)?),
        ("ramp_path_t3", draw(ctx, &bench, 3.0)?),
        ("overlay_paths", draw(ctx, &overlay_scene(), 1.0)?),
        ("empty_scene", draw(ctx, &Scene::new(), 0.0)?),
    ])
}
