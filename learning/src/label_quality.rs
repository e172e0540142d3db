//! How good are the IDM's action labels? On demonstrations, the IDM's action per phase
//! (transport, near the vial, insertion) against the true command, found by inverting the
//! simulated plant ([`fabco_hw::sim::invert_plant`]), and the finite-difference velocity
//! against the same truth; on held-out robot motion, the IDM against the command that was
//! sent, binned by speed. Per axis: the signed bias, the slope of a least-squares fit of the
//! label on the truth (1 is right; below 1 the labels are too timid), and the mean absolute
//! error, in mm/s and deg/s.

use fabco_hw::sim::invert_plant;
use fabco_hw::{BenchConfig, Demonstration, RobotTrajectory, TaskScene};
use serde::{Deserialize, Serialize};

use crate::dynamics::DynamicsModel;
use crate::error::LearningResult;
use crate::feasibility::FeasibilityReport;
use crate::idm_input::finite_difference_twist;

/// A demonstration row is "near the vial" within this distance of the opening's centre, m.
pub const NEAR_VIAL_M: f64 = 0.03;
/// Speed bins of the robot-motion table (upper edges, m/s of the true command's linear part).
pub const SPEED_BIN_EDGES_MPS: [f64; 4] = [0.02, 0.05, 0.1, f64::INFINITY];

/// Bias, slope and MAE of one axis, in mm/s (linear axes) or deg/s (angular axes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisError {
    /// Mean of label - truth.
    pub bias: f64,
    /// Least-squares slope of the label on the truth.
    pub slope: f64,
    /// Mean |label - truth|.
    pub mae: f64,
}

/// One row of the label-quality table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelQualityRow {
    /// "demonstrations" or "robot motion".
    pub data: String,
    /// The phase ("transport", "near vial", "insertion") or the speed bin ("< 20 mm/s", ...).
    pub group: String,
    /// "IDM" or "finite difference".
    pub label: String,
    /// Transitions in the group.
    pub n: usize,
    /// Per axis x, y, z (mm/s), rx, ry, rz (deg/s).
    pub axes: [AxisError; 6],
}

/// Per-axis errors of `labels` against `truth` (both m/s and rad/s).
pub fn axis_errors(labels: &[[f64; 6]], truth: &[[f64; 6]]) -> [AxisError; 6] {
    std::array::from_fn(|k| {
        let unit = if k < 3 { 1e3 } else { 180.0 / std::f64::consts::PI };
        let n = labels.len().min(truth.len());
        if n == 0 {
            return AxisError {
                bias: f64::NAN,
                slope: f64::NAN,
                mae: f64::NAN,
            };
        }
        let (l, t): (Vec<f64>, Vec<f64>) = (0..n).map(|i| (labels[i][k] * unit, truth[i][k] * unit)).unzip();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
        let (ml, mt) = (mean(&l), mean(&t));
        let cov: f64 = l.iter().zip(&t).map(|(a, b)| (a - ml) * (b - mt)).sum();
        let var: f64 = t.iter().map(|b| (b - mt) * (b - mt)).sum();
        AxisError {
            bias: ml - mt,
            slope: if var > 0.0 { cov / var } else { f64::NAN },
            mae: l.iter().zip(&t).map(|(a, b)| (a - b).abs()).sum::<f64>() / n as f64,
        }
    })
}

/// True when a pipette tip is within [`NEAR_VIAL_M`] of the centre of the vial's opening.
pub fn near_vial(scene: &TaskScene, tip: &[f64; 6]) -> bool {
    let c = scene.opening_centre_m();
    let (dx, dy, dz) = (tip[0] - c.x, tip[1] - c.y, tip[2] - c.z);
    (dx * dx + dy * dy + dz * dz).sqrt() <= NEAR_VIAL_M
}

/// The phase of a demonstration transition from its pipette tip: below the rim inside the
/// opening's clearance is insertion, within [`NEAR_VIAL_M`] of the opening near the vial.
fn phase(scene: &TaskScene, tip: &[f64; 6]) -> &'static str {
    let c = scene.opening_centre_m();
    let (dx, dy, dz) = (tip[0] - c.x, tip[1] - c.y, tip[2] - c.z);
    let radial = (dx * dx + dy * dy).sqrt();
    if dz <= 0.0 && radial <= scene.clearance_radius_m() {
        "insertion"
    } else if near_vial(scene, tip) {
        "near vial"
    } else {
        "transport"
    }
}

/// The labels of one phase and the truth they are measured against.
#[derive(Debug, Clone, Default)]
struct PhaseLabels {
    idm: Vec<[f64; 6]>,
    finite_difference: Vec<[f64; 6]>,
    truth: Vec<[f64; 6]>,
}

/// The label-quality rows of scored demonstrations (each with its feasibility report): IDM and
/// finite differences against the plant inversion, per phase. Transitions touching an
/// untracked step are left out.
pub fn demonstration_label_quality<'a>(
    bench: &BenchConfig,
    scored: impl IntoIterator<Item = (&'a Demonstration, &'a FeasibilityReport)>,
) -> LearningResult<Vec<LabelQualityRow>> {
    let scene = TaskScene::new(bench);
    let phases = ["transport", "near vial", "insertion"];
    let mut acc: Vec<PhaseLabels> = vec![PhaseLabels::default(); 3];
    for (d, r) in scored {
        let truth = invert_plant(bench, &d.interface)?;
        for t in 0..d.len().saturating_sub(1) {
            if !r.valid.get(t).copied().unwrap_or(false) {
                continue;
            }
            let fd = finite_difference_twist(&d.interface[t], &d.interface[t + 1], d.control_period_secs)?;
            let k = phases
                .iter()
                .position(|p| *p == phase(&scene, &d.pipette[t + 1]))
                .unwrap_or(0);
            acc[k].idm.push(r.idm_actions[t]);
            acc[k].finite_difference.push(fd);
            acc[k].truth.push(truth.commands[t]);
        }
    }
    let mut rows = Vec::new();
    for (
        k,
        PhaseLabels {
            idm,
            finite_difference,
            truth,
        },
    ) in acc.iter().enumerate()
    {
        for (label, values) in [("IDM", idm), ("finite difference", finite_difference)] {
            rows.push(LabelQualityRow {
                data: "demonstrations".into(),
                group: phases[k].into(),
                label: label.into(),
                n: truth.len(),
                axes: axis_errors(values, truth),
            });
        }
    }
    Ok(rows)
}

/// The label-quality rows of held-out robot motion: the IDM against the command sent, binned
/// by the command's linear speed.
pub fn robot_label_quality(
    idm: &DynamicsModel,
    val: &[RobotTrajectory],
) -> LearningResult<Vec<LabelQualityRow>> {
    let mut windows = Vec::new();
    let mut truth = Vec::new();
    for r in val {
        for t in 0..r.poses.len().saturating_sub(1) {
            let prev = if t == 0 { r.poses[0] } else { r.poses[t - 1] };
            windows.push([prev, r.poses[t], r.poses[t + 1]]);
            truth.push(r.actions[t]);
        }
    }
    let labels = idm.actions(&windows)?;
    let mut rows = Vec::new();
    let mut low = 0.0;
    for high in SPEED_BIN_EDGES_MPS {
        let (l, t): (Vec<[f64; 6]>, Vec<[f64; 6]>) = labels
            .iter()
            .zip(&truth)
            .filter(|(_, c)| {
                let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                s >= low && s < high
            })
            .map(|(a, b)| (*a, *b))
            .unzip();
        let group = if high.is_finite() {
            format!("{:.0}-{:.0} mm/s", low * 1e3, high * 1e3)
        } else {
            format!(">= {:.0} mm/s", low * 1e3)
        };
        rows.push(LabelQualityRow {
            data: "robot motion".into(),
            group,
            label: "IDM".into(),
            n: t.len(),
            axes: axis_errors(&l, &t),
        });
        low = high;
    }
    Ok(rows)
}

/// The rows as a Markdown table (MAE / bias / slope per axis).
pub fn markdown_table(rows: &[LabelQualityRow]) -> String {
    let mut s = String::from(
        "| data | group | label | n | x | y | z (mm/s) | rx | ry | rz (deg/s) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let cells: Vec<String> = r
            .axes
            .iter()
            .map(|a| format!("{:.1} / {:+.1} / {:.2}", a.mae, a.bias, a.slope))
            .collect();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.data,
            r.group,
            r.label,
            r.n,
            cells.join(" | ")
        ));
    }
    s.push_str("\nEach cell: MAE / signed bias / slope of the label on the true command.\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_labels_have_no_error_and_unit_slope_and_scaled_ones_show_it() {
        let truth: Vec<[f64; 6]> = (0..20)
            .map(|i| [0.01 * i as f64, 0.0, -0.02, 0.1, 0.0, 0.0])
            .collect();
        let e = axis_errors(&truth, &truth);
        assert!(e[0].mae == 0.0 && e[0].bias == 0.0 && (e[0].slope - 1.0).abs() < 1e-12);
        let half: Vec<[f64; 6]> = truth.iter().map(|t| t.map(|v| 0.5 * v)).collect();
        let e = axis_errors(&half, &truth);
        assert!((e[0].slope - 0.5).abs() < 1e-12, "{e:?}");
        // z is -20 mm/s everywhere: bias +10 mm/s at half, no slope without spread.
        assert!((e[2].bias - 10.0).abs() < 1e-9 && e[2].slope.is_nan());
    }
}
