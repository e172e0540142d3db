//! The feedback view of a pose sequence: loading sequences from files and building the
//! render scene (workspace, vial, pipette, path coloured by its scalar).

use std::path::Path;

use anyhow::{Context, Result, bail};
use fabco_hw::{BenchConfig, Pose, PoseLimits};
use fabco_learning::RobotDataset;
use fabco_learning::data::CSV_HEADER;
use fabco_render::scene::{
    Axes, Cylinder, Grid, Legend, Marker, MarkerShape, Path as ScenePath, Segment, WireBox, srgb_rgba,
};
use fabco_render::{ColorMap, Scene};
use glam::{DVec3, Quat, Vec3};
use serde::Deserialize;

/// A pose sequence with one scalar per pose.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarSequence {
    /// Positions in the workspace frame, metres.
    pub positions_m: Vec<DVec3>,
    /// Fixed-axis XYZ Euler angles (rad), when the source has them.
    pub euler_xyz_rad: Option<Vec<DVec3>>,
    /// The scalar, one per pose (drawn through the colour map on [0, 1]).
    pub scalars: Vec<f32>,
    /// Its name, for the legend.
    pub scalar_name: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonSequence {
    points: Vec<[f64; 3]>,
    #[serde(default)]
    euler_xyz_rad: Option<Vec<[f64; 3]>>,
    scalars: Vec<f32>,
    #[serde(default)]
    scalar_name: Option<String>,
}

impl ScalarSequence {
    fn validate(self, origin: &str) -> Result<Self> {
        let n = self.positions_m.len();
        if n < 2 {
            bail!("{origin}: a path needs at least 2 poses, got {n}");
        }
        if self.scalars.len() != n {
            bail!("{origin}: {} scalars for {n} poses", self.scalars.len());
        }
        if let Some(e) = self.euler_xyz_rad.as_ref().filter(|e| e.len() != n) {
            bail!("{origin}: {} orientations for {n} poses", e.len());
        }
        if let Some(i) = self.positions_m.iter().position(|p| !p.is_finite()) {
            bail!("{origin}: pose {i} is not finite ({:?})", self.positions_m[i]);
        }
        if let Some(i) = self.scalars.iter().position(|v| !v.is_finite()) {
            bail!("{origin}: scalar {i} is not finite");
        }
        Ok(self)
    }

    /// Load from JSON (`points`, `scalars`, optional `euler_xyz_rad`, `scalar_name`), a CSV
    /// with `x_m,y_m,z_m` (optional `rx_rad,ry_rad,rz_rad`) and a scalar column, or a
    /// robot-motion CSV (trajectory `trajectory`, scalar = TCP speed / speed limit).
    pub fn load(path: &Path, trajectory: usize, bench: &BenchConfig) -> Result<Self> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {origin}"))?;
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            let j: JsonSequence = serde_json::from_str(&text).with_context(|| format!("parsing {origin}"))?;
            return Self {
                positions_m: j.points.iter().map(|p| DVec3::from_array(*p)).collect(),
                euler_xyz_rad: j
                    .euler_xyz_rad
                    .map(|v| v.iter().map(|e| DVec3::from_array(*e)).collect()),
                scalars: j.scalars,
                scalar_name: j.scalar_name.unwrap_or_else(|| "SCALAR".into()),
            }
            .validate(&origin);
        }
        let header: Vec<&str> = text
            .lines()
            .next()
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .collect();
        if header == CSV_HEADER {
            let data = RobotDataset::load_csv(path)?;
            let n = data.trajectories.len();
            let t = data
                .trajectories
                .get(trajectory)
                .with_context(|| format!("{origin} has {n} trajectories, no trajectory {trajectory}"))?;
            let limit = bench.arm.tcp_speed_limit_mps;
            return Self {
                positions_m: t.poses.iter().map(|p| DVec3::new(p[0], p[1], p[2])).collect(),
                euler_xyz_rad: Some(t.poses.iter().map(|p| DVec3::new(p[3], p[4], p[5])).collect()),
                scalars: t
                    .actions
                    .iter()
                    .map(|a| ((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() / limit) as f32)
                    .collect(),
                scalar_name: "SPEED / LIMIT".into(),
            }
            .validate(&origin);
        }
        Self::from_generic_csv(&text, &header, &origin)
    }

    fn from_generic_csv(text: &str, header: &[&str], origin: &str) -> Result<Self> {
        let col = |name: &str| header.iter().position(|h| *h == name);
        let (Some(x), Some(y), Some(z)) = (col("x_m"), col("y_m"), col("z_m")) else {
            bail!(
                "{origin}: a pose CSV needs the columns x_m, y_m, z_m (got {})",
                header.join(",")
            );
        };
        let rot = match (col("rx_rad"), col("ry_rad"), col("rz_rad")) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        let taken = [
            Some(x),
            Some(y),
            Some(z),
            col("rx_rad"),
            col("ry_rad"),
            col("rz_rad"),
            col("t_secs"),
        ];
        let scalar = col("scalar")
            .or_else(|| col("w"))
            .or_else(|| (0..header.len()).find(|i| !taken.contains(&Some(*i))))
            .with_context(|| format!("{origin}: no scalar column (name one `scalar`)"))?;
        let mut seq = Self {
            positions_m: Vec::new(),
            euler_xyz_rad: rot.map(|_| Vec::new()),
            scalars: Vec::new(),
            scalar_name: header[scalar].to_ascii_uppercase(),
        };
        for (i, line) in text
            .lines()
            .enumerate()
            .skip(1)
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            if f.len() != header.len() {
                bail!(
                    "{origin}: line {}: {} fields, expected {}",
                    i + 1,
                    f.len(),
                    header.len()
                );
            }
            let num = |k: usize| -> Result<f64> {
                f[k].parse::<f64>().with_context(|| {
                    format!(
                        "{origin}: line {}: `{}` in column {} is not a number",
                        i + 1,
                        f[k],
                        header[k]
                    )
                })
            };
            seq.positions_m.push(DVec3::new(num(x)?, num(y)?, num(z)?));
            if let (Some([a, b, c]), Some(e)) = (rot, seq.euler_xyz_rad.as_mut()) {
                e.push(DVec3::new(num(a)?, num(b)?, num(c)?));
            }
            seq.scalars.push(num(scalar)? as f32);
        }
        seq.validate(origin)
    }
}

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

/// The feedback scene: the bench's workspace box, grid and vial, the path coloured by its
/// scalar, start and end markers, the pipette, and optional overlay paths.
pub fn feedback_scene(
    bench: &BenchConfig,
    seq: &ScalarSequence,
    overlays: &[Vec<DVec3>],
    opts: ViewOptions,
) -> Scene {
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
    let pts: Vec<Vec3> = seq.positions_m.iter().map(|p| v3(*p)).collect();
    if let Some(e) = &seq.euler_xyz_rad {
        let pose = |i: usize| Pose::from_position_euler(seq.positions_m[i], e[i]);
        let k = opts.pipette_step.unwrap_or(pts.len() - 1).min(pts.len() - 1);
        let p = pose(k);
        // The tool axis points down at the nominal orientation.
        let tip = p.position_m + p.rotation * DVec3::NEG_Z * sc.pipette_length_m;
        s.segments.push(Segment {
            from: v3(p.position_m),
            to: v3(tip),
            width_px: 3.0,
            color: srgb_rgba([90, 90, 100], 1.0),
        });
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
    s.markers.push(Marker {
        at: pts[0],
        shape: MarkerShape::Start,
        size_m: 0.015,
    });
    s.markers.push(Marker {
        at: pts[pts.len() - 1],
        shape: MarkerShape::End,
        size_m: 0.015,
    });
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
