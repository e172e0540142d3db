//! Pose sequences with a scalar from files, for `fabco render`: JSON, a pose CSV, or one
//! trajectory of a robot-motion CSV.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_learning::RobotDataset;
use fabco_learning::data::CSV_HEADER;
use glam::DVec3;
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
