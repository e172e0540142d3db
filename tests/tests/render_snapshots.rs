//! Headless snapshots of the feedback view, rendered on lavapipe (a GPU elsewhere).

use fabco_render::scene::{
    Axes, Cylinder, Grid, Legend, Marker, MarkerShape, Path, Segment, WireBox, srgb_rgba,
};
use fabco_render::{ColorMap, OrbitCamera, RenderContext, Scene, render_image};
use fabco_tests::snapshot::assert_snapshot;
use glam::{Quat, Vec3};

const W: u32 = 320;
const H: u32 = 240;

fn ctx() -> RenderContext {
    RenderContext::headless().expect("a wgpu adapter (scripts/test installs lavapipe)")
}

/// A fixed synthetic path: a rising spiral, with the scalar ramping from 0 to 1 along it.
fn ramp_path() -> (Vec<Vec3>, Vec<f32>) {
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

fn bench_scene() -> Scene {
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
    let last = *pts.last().expect("points");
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

fn camera_for(s: &Scene) -> OrbitCamera {
    OrbitCamera::framing(&s.bounds().expect("bounds"), W as f32 / H as f32)
}

#[test]
fn ramp_path_at_two_camera_times() {
    let ctx = ctx();
    let scene = bench_scene();
    let cam = camera_for(&scene);
    let a = render_image(&ctx, &scene, &cam, 0.0, W, H, 1).expect("render t=0");
    let b = render_image(&ctx, &scene, &cam, 3.0, W, H, 1).expect("render t=3");
    assert_ne!(a, b, "the view must rotate with time");
    // Same time, same image: the rotation is a pure function of the injected time.
    assert_eq!(
        a,
        render_image(&ctx, &scene, &cam, 0.0, W, H, 1).expect("render again")
    );
    assert_snapshot("ramp_path_t0", &a);
    assert_snapshot("ramp_path_t3", &b);
}

#[test]
fn path_with_overlay_paths() {
    let ctx = ctx();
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
    let cam = camera_for(&scene);
    let img = render_image(&ctx, &scene, &cam, 1.0, W, H, 1).expect("render");
    assert_snapshot("overlay_paths", &img);
}

#[test]
fn empty_scene_renders_the_background() {
    let ctx = ctx();
    let scene = Scene::new();
    let cam = OrbitCamera::framing(
        &fabco_render::Bounds {
            min: Vec3::splat(-0.1),
            max: Vec3::splat(0.1),
        },
        W as f32 / H as f32,
    );
    let img = render_image(&ctx, &scene, &cam, 0.0, W, H, 1).expect("render");
    let bg = img.pixel(0, 0);
    assert!(
        img.rgba.chunks(4).all(|p| p == bg),
        "an empty scene is all background"
    );
    assert_snapshot("empty_scene", &img);
}

#[test]
fn legend_shows_the_colour_map_and_the_path_its_colours() {
    let ctx = ctx();
    let scene = bench_scene();
    let img = render_image(&ctx, &scene, &camera_for(&scene), 0.0, W, H, 1).expect("render");
    let near = |p: [u8; 4], c: [u8; 3]| (0..3).all(|k| p[k].abs_diff(c[k]) <= 12);
    let ends = [ColorMap::VIRIDIS.srgb8(0.0), ColorMap::VIRIDIS.srgb8(1.0)];
    for c in ends {
        let count = img
            .rgba
            .chunks(4)
            .filter(|p| near([p[0], p[1], p[2], p[3]], c))
            .count();
        assert!(count > 20, "colour {c:?} appears only {count} times");
    }
}

#[test]
fn readback_handles_widths_that_need_row_padding() {
    let ctx = ctx();
    let scene = bench_scene();
    let (w, h) = (97, 61); // 97 * 4 = 388 bytes, padded to 512
    let img = render_image(&ctx, &scene, &camera_for(&scene), 0.0, w, h, 1).expect("render");
    assert_eq!(img.rgba.len(), (w * h * 4) as usize);
    // The background colour is at every image corner (nothing is shifted by padding).
    let bg = img.pixel(0, 0);
    assert_eq!(img.pixel(w - 1, h - 1)[..3], bg[..3]);
    assert_eq!(img.pixel(0, h - 1)[..3], bg[..3]);
}

#[test]
fn bad_sizes_are_errors() {
    let ctx = ctx();
    let scene = Scene::new();
    let cam = OrbitCamera::framing(
        &fabco_render::Bounds {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        },
        1.0,
    );
    assert!(render_image(&ctx, &scene, &cam, 0.0, 0, 10, 1).is_err());
    assert!(render_image(&ctx, &scene, &cam, 0.0, 100_000, 10, 1).is_err());
}
