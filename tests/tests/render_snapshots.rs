//! Headless snapshots of the feedback view, rendered on lavapipe (a GPU elsewhere).

use fabco_render::reference::{self, REFERENCE_HEIGHT_PX as H, REFERENCE_WIDTH_PX as W, bench_scene};
use fabco_render::{ColorMap, OrbitCamera, RenderContext, Scene, render_image};
use fabco_tests::snapshot::assert_snapshot;
use glam::Vec3;

fn ctx() -> RenderContext {
    RenderContext::headless().expect("a wgpu adapter (scripts/test installs lavapipe)")
}

fn camera_for(s: &Scene) -> OrbitCamera {
    reference::reference_camera(s)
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
    let scene = reference::overlay_scene();
    let cam = camera_for(&scene);
    let img = render_image(&ctx, &scene, &cam, 1.0, W, H, 1).expect("render");
    assert_snapshot("overlay_paths", &img);
}

#[test]
fn the_reference_images_of_the_gpu_check_are_the_goldens() {
    let ctx = ctx();
    let images = reference::reference_images(&ctx).expect("render");
    assert_eq!(images.len(), 4);
    for (name, img) in &images {
        assert_snapshot(name, img);
    }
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
