//! The scenes of the feedback view: the bench (workspace box, grid, vial), a demonstrated
//! path coloured by its feasibility (or plain, in the condition without feedback), the live
//! trail while demonstrating, and the pipette on the interface.

use fabco_hw::{BenchConfig, Pose, Pose6, PoseLimits};
use fabco_render::scene::{
    Axes, Cylinder, Grid, Legend, Marker, MarkerShape, Path as ScenePath, PathColors, Segment, WireBox,
    srgb_rgba,
};
use fabco_render::{ColorMap, Scene};
use glam::{DVec3, Quat, Vec3};

use crate::path_file::ScalarSequence;

fn v3(p: DVec3) -> Vec3 {
    p.as_vec3()
}

/// How the view shows a sequence.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ViewOptions {
    /// Draw the pipette at this step (needs orientations); `None`: the last step.
    pub pipette_step: Option<usize>,
    /// Draw orientation axes every this many steps (needs orientations).
    pub axes_every: Option<usize>,
}

/// Colour of the plain path in the condition without feedback (sRGB): one colour, no scale.
pub const PLAIN_PATH_SRGB: [u8; 3] = [70, 110, 170];

/// Colour of a live trail step without a score yet (sRGB).
const UNSCORED_SRGB: [u8; 3] = [150, 150, 150];

/// The bench alone: workspace box, ground grid and the vial.
pub fn bench_scene(bench: &BenchConfig) -> Scene {
    let limits = PoseLimits::from_config(bench);
    let h = limits.half_size_m.as_vec3();
    let mut s = Scene::new();
    s.boxes.push(WireBox { min: -h, max: h });
    s.grid = Some(Grid {
        centre: Vec3::new(0.0, 0.0, -h.z),
        half_extent_m: h.x.max(h.y) + 0.05,
        spacing_m: 0.05,
    });
    let sc = &bench.scene;
    s.cylinders.push(Cylinder {
        base: v3(DVec3::from_array(sc.vial_base_m)),
        radius_m: (sc.vial_opening_diameter_m * 0.5) as f32,
        height_m: sc.vial_height_m as f32,
    });
    s
}

fn pipette_segment(from: DVec3, tip: DVec3) -> Segment {
    Segment {
        from: v3(from),
        to: v3(tip),
        width_px: 3.0,
        color: srgb_rgba([90, 90, 100], 1.0),
    }
}

fn end_markers(s: &mut Scene, pts: &[Vec3]) {
    if let (Some(first), Some(last)) = (pts.first(), pts.last()) {
        s.markers.push(Marker {
            at: *first,
            shape: MarkerShape::Start,
            size_m: 0.015,
        });
        s.markers.push(Marker {
            at: *last,
            shape: MarkerShape::End,
            size_m: 0.015,
        });
    }
}

/// The path of the interface (the pose the robot would be asked for).
pub fn interface_points(poses: &[Pose6]) -> Vec<Vec3> {
    poses
        .iter()
        .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect()
}

/// A demonstrated path after the take: coloured by `pose_w` through viridis, or (`None`:
/// the condition without feedback) one plain colour. The pipette is drawn at the end. The
/// colour bar is the UI's (no legend in the image).
pub fn demonstration_scene(
    bench: &BenchConfig,
    interface: &[Pose6],
    pipette_tip_m: Option<DVec3>,
    pose_w: Option<&[f64]>,
) -> Scene {
    let mut s = bench_scene(bench);
    let pts = interface_points(interface);
    if let (Some(last), Some(tip)) = (interface.last(), pipette_tip_m) {
        s.segments
            .push(pipette_segment(DVec3::new(last[0], last[1], last[2]), tip));
    }
    end_markers(&mut s, &pts);
    s.paths.push(match pose_w {
        Some(w) => ScenePath::primary(pts, w.iter().map(|v| *v as f32).collect()),
        None => ScenePath {
            colors: PathColors::Solid(srgb_rgba(PLAIN_PATH_SRGB, 1.0)),
            ..ScenePath::primary(pts, Vec::new())
        },
    });
    s
}

/// The live trail while demonstrating: the interface path so far, coloured per step by the
/// streaming feasibility (`show_feasibility`), plain otherwise, with the pipette on the
/// interface where it is now.
pub fn live_scene(
    bench: &BenchConfig,
    trail: &[(Pose6, Option<f64>)],
    now: Option<(DVec3, DVec3)>,
    show_feasibility: bool,
) -> Scene {
    let mut s = bench_scene(bench);
    if let Some((grip, tip)) = now {
        s.segments.push(pipette_segment(grip, tip));
    }
    if trail.len() >= 2 {
        let pts = trail
            .iter()
            .map(|(p, _)| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
            .collect();
        let path = if show_feasibility {
            // Unscored steps (the first, untracked ones) take the grey of "not known yet".
            let values: Vec<f32> = trail
                .iter()
                .map(|(_, w)| w.map_or(f32::NAN, |w| w as f32))
                .collect();
            if values.iter().all(|v| v.is_nan()) {
                ScenePath {
                    colors: PathColors::Solid(srgb_rgba(UNSCORED_SRGB, 1.0)),
                    ..ScenePath::primary(pts, Vec::new())
                }
            } else {
                let filled = fill_unscored(&values);
                ScenePath {
                    colors: PathColors::Scalar {
                        values: filled,
                        map: ColorMap::VIRIDIS,
                    },
                    ..ScenePath::primary(pts, Vec::new())
                }
            }
        } else {
            ScenePath {
                colors: PathColors::Solid(srgb_rgba(PLAIN_PATH_SRGB, 1.0)),
                ..ScenePath::primary(pts, Vec::new())
            }
        };
        s.paths.push(ScenePath {
            smooth: false,
            ..path
        });
    }
    s
}

/// Steps without a score take the nearest earlier score (the first ones the first score).
fn fill_unscored(values: &[f32]) -> Vec<f32> {
    let first = values.iter().copied().find(|v| !v.is_nan()).unwrap_or(1.0);
    let mut last = first;
    values
        .iter()
        .map(|v| {
            if !v.is_nan() {
                last = *v;
            }
            last
        })
        .collect()
}

/// The scene of `fabco render`: the bench, the path coloured by its
/// scalar, start and end markers, the pipette, and optional overlay paths.
pub fn feedback_scene(
    bench: &BenchConfig,
    seq: &ScalarSequence,
    overlays: &[Vec<DVec3>],
    opts: ViewOptions,
) -> Scene {
    let mut s = bench_scene(bench);
    let sc = &bench.scene;
    let pts: Vec<Vec3> = seq.positions_m.iter().map(|p| v3(*p)).collect();
    if let Some(e) = &seq.euler_xyz_rad {
        let pose = |i: usize| Pose::from_position_euler(seq.positions_m[i], e[i]);
        let k = opts.pipette_step.unwrap_or(pts.len() - 1).min(pts.len() - 1);
        let p = pose(k);
        // The tool axis points down at the nominal orientation.
        let tip = p.position_m + p.rotation * DVec3::NEG_Z * sc.pipette_length_m;
        s.segments.push(pipette_segment(p.position_m, tip));
        if let Some(every) = opts.axes_every.filter(|e| *e > 0) {
            for i in (0..pts.len()).step_by(every) {
                let q = pose(i).rotation;
                s.axes.push(Axes {
                    at: pts[i],
                    rotation: Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32),
                    length_m: 0.03,
                });
            }
        }
    }
    end_markers(&mut s, &pts);
    s.paths.push(ScenePath::primary(pts, seq.scalars.clone()));
    for (i, o) in overlays.iter().enumerate() {
        let colors = [[230, 120, 40], [130, 130, 130], [90, 150, 200]];
        s.paths.push(ScenePath::muted(
            o.iter().map(|p| v3(*p)).collect(),
            colors[i % colors.len()],
        ));
    }
    s.legend = Some(Legend {
        title: seq.scalar_name.clone(),
        map: ColorMap::VIRIDIS,
    });
    s
}
