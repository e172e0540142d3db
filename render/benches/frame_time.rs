//! Benchmark: frame time (render + readback) of the feedback view at 1280x720 with a
//! 500-point path and the full scene, MSAA 4x, on the adapter `RenderContext::headless` picks
//! (lavapipe here, a GPU where there is one).
//!
//! `cargo bench -p fabco-render --bench frame_time` (`FABCO_BENCH_FRAMES`, default 30)

use fabco_render::scene::{Cylinder, Grid, Legend, Path, WireBox};
use fabco_render::{ColorMap, OffscreenTarget, OrbitCamera, RenderContext, Renderer, Scene};
use glam::Vec3;

fn main() {
    let frames: usize = std::env::var("FABCO_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let (w, h, msaa) = (1280, 720, 4);
    let ctx = RenderContext::headless().expect("adapter");
    let n = 500;
    let pts: Vec<Vec3> = (0..n)
        .map(|i| {
            let t = i as f32 / (n - 1) as f32;
            Vec3::new(0.2 * (t * 12.0).cos(), 0.12 * (t * 12.0).sin(), -0.2 + 0.4 * t)
        })
        .collect();
    let vals = (0..n).map(|i| ((i as f32) * 0.05).sin() * 0.5 + 0.5).collect();
    let mut scene = Scene::new();
    scene.paths.push(Path::primary(pts, vals));
    scene.boxes.push(WireBox {
        min: Vec3::new(-0.25, -0.15, -0.225),
        max: Vec3::new(0.25, 0.15, 0.225),
    });
    scene.grid = Some(Grid {
        centre: Vec3::new(0.0, 0.0, -0.225),
        half_extent_m: 0.3,
        spacing_m: 0.05,
    });
    scene.cylinders.push(Cylinder {
        base: Vec3::new(0.1, 0.05, -0.225),
        radius_m: 0.01,
        height_m: 0.045,
    });
    scene.legend = Some(Legend {
        title: "FEASIBILITY W".into(),
        map: ColorMap::VIRIDIS,
    });
    let cam = OrbitCamera::framing(&scene.bounds().expect("bounds"), w as f32 / h as f32);
    let renderer = Renderer::new(&ctx.device, fabco_render::offscreen::OFFSCREEN_FORMAT, msaa);
    let mut target = OffscreenTarget::new(&ctx.device, w, h, msaa).expect("target");
    for k in 0..3 {
        target
            .render(&ctx, &renderer, &scene, &cam, k as f32 * 0.1)
            .expect("warm-up");
    }
    let start = std::time::Instant::now();
    for k in 0..frames {
        target
            .render(&ctx, &renderer, &scene, &cam, k as f32 / 30.0)
            .expect("frame");
    }
    let ms = start.elapsed().as_secs_f64() * 1000.0 / frames as f64;
    println!(
        "frame_time/{w}x{h}/msaa{msaa}/500pts: {ms:.2} ms per frame (render + readback) over {frames} frames on {} ({:?})",
        ctx.adapter_info.name, ctx.adapter_info.device_type
    );
}
