//! The study's report as Markdown: the report's tables (`crate::report`: Table I, the
//! feasibility with vs without feedback, its transition, which models scored w), then what only
//! a simulated study has: the demonstrations' insertions, the action labels against the true
//! commands, sigma_w and the dynamics models' errors.

use std::fmt::Write as _;

use super::results::StudyResults;
use crate::dynamics::DynamicsKind;
use crate::label_quality::NEAR_VIAL_M;
use crate::policy::LabelSource;

fn pct(v: f64) -> String {
    format!("{:.1}", 100.0 * v)
}

impl StudyResults {
    /// The report as Markdown: the report's tables, then the study's own sections.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# FABCO simulated study (preset `{}`, seed {}, backend {})\n",
            self.preset, self.seed, self.backend
        );
        if let Some(k) = self.dynamics_seed {
            let _ = writeln!(
                s,
                "Robot motion and IDM/FDM of seed {k}, shared by every study seed (`--dynamics-seed`).\n"
            );
        }
        let _ = writeln!(
            s,
            "IDM representation: `{}`, {}.\n",
            self.idm_input.name(),
            self.idm_input.describe()
        );
        if self.labels != LabelSource::Idm {
            let _ = writeln!(
                s,
                "**Diagnostic run: policy labels are the demonstrated velocities (finite differences), not the IDM's.**\n"
            );
        }
        let tables = self.tables();
        s.push_str(&tables.table1_markdown());
        s.push('\n');
        s.push_str(&tables.feasibility_markdown());
        s.push('\n');
        s.push_str(&tables.transition_markdown());
        let _ = writeln!(
            s,
            "\n## Demonstrations (insertion monitor on the demonstrated pipette path; rows given to policy learning)\n"
        );
        let _ = writeln!(
            s,
            "| Participant | condition | demonstrations | inserted | failed (outcome) | rows / demonstration | rows within {:.0} mm of the opening | takes rejected by tracking |",
            NEAR_VIAL_M * 1e3
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for d in &self.demonstration_summary {
            let failed: Vec<String> = d.failures.iter().map(|(l, n)| format!("{l} {n}")).collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} ({}) | {} | {:.1} | {:.1} | {} |",
                d.participant,
                d.condition.label(),
                d.demonstrations,
                d.inserted,
                pct(d.inserted as f64 / d.demonstrations.max(1) as f64) + " %",
                if failed.is_empty() {
                    "-".to_owned()
                } else {
                    failed.join(", ")
                },
                d.mean_rows,
                d.mean_near_vial_rows,
                d.rejected_attempts
            );
        }
        if !self.label_quality.is_empty() {
            let _ = writeln!(
                s,
                "\n## Action labels against the true commands (demonstrations: plant inversion; robot motion: the command sent)\n"
            );
            s.push_str(&crate::label_quality::markdown_table(&self.label_quality));
        }
        let c = &self.calibration;
        let _ = writeln!(s, "\n## sigma_w\n");
        let _ = writeln!(
            s,
            "- in use: {:.4} (mean w of the robot's held-out motion {:.3})",
            c.sigma_w_in_use, c.mean_robot_w_in_use
        );
        let _ = writeln!(
            s,
            "- calibrated: {:.4} (mean w of the robot's held-out motion {:.3}); rule: {}; residual norm at the quantile {:.4}, median {:.4}, over {} transitions",
            c.sigma_w,
            c.mean_robot_w_at_calibrated,
            c.rule,
            c.residual_at_quantile,
            c.median_residual,
            c.transitions
        );
        let _ = writeln!(s, "\n## Dynamics models (held-out robot motion)\n");
        for e in &self.dynamics_eval {
            let m = e.mae_mm_deg();
            let _ = writeln!(
                s,
                "- {:?}: MAE {:.2}, {:.2}, {:.2} (mm{}), {:.2}, {:.2}, {:.2} (deg{})",
                e.kind,
                m[0],
                m[1],
                m[2],
                if e.kind == DynamicsKind::Idm { "/s" } else { "" },
                m[3],
                m[4],
                m[5],
                if e.kind == DynamicsKind::Idm { "/s" } else { "" },
            );
        }
        let rejected: usize = self.demonstrations.iter().map(|d| d.rejected_attempts).sum();
        let _ = writeln!(
            s,
            "\n{} demonstrations recorded ({} attempts rejected for tracking dropouts); {} policies, {} rollouts; {:.0} s.",
            self.demonstrations.len(),
            rejected,
            self.policies.len(),
            self.policies.iter().map(|p| p.rollouts.len()).sum::<usize>(),
            self.wall_secs
        );
        s
    }
}
