//! The study's report as Markdown: Table I with Wilson intervals and failure reasons, the
//! feasibility with vs without feedback (Welch's t-test), its transition, sigma_w and the
//! dynamics models' errors.

use std::fmt::Write as _;

use super::results::StudyResults;
use crate::dynamics::DynamicsKind;
use crate::label_quality::NEAR_VIAL_M;
use crate::policy::{LabelSource, Method};
use crate::stats::WelchTest;

fn pct(v: f64) -> String {
    format!("{:.1}", 100.0 * v)
}

fn fmt_p(p: Option<&WelchTest>) -> String {
    match p {
        Some(w) if w.p_two_sided < 1e-4 => format!("{:.1e}", w.p_two_sided),
        Some(w) => format!("{:.4}", w.p_two_sided),
        None => "n/a".into(),
    }
}

impl StudyResults {
    /// The report as Markdown: Table I, feasibility with vs without feedback, the transition,
    /// and the calibrated sigma_w.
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
        let _ = writeln!(
            s,
            "w of every demonstration, and so the labels and weights of every policy, from one \
             scoring: {} (scoring {}).\n",
            self.scoring.describe(),
            &self.scoring.sha256()[..12.min(self.scoring.sha256().len())]
        );
        if self.labels != LabelSource::Idm {
            let _ = writeln!(
                s,
                "**Diagnostic run: policy labels are the demonstrated velocities (finite differences), not the IDM's.**\n"
            );
        }
        let _ = writeln!(
            s,
            "## Table I: success rate (%) per participant and method, 95 % Wilson interval\n"
        );
        let _ = writeln!(
            s,
            "| Participant | {} |",
            Method::ALL.map(Method::label).join(" | ")
        );
        let _ = writeln!(s, "|---|{}", "---|".repeat(Method::ALL.len()));
        for name in self.participants() {
            let cells: Vec<String> = Method::ALL
                .iter()
                .map(|m| {
                    self.cell(&name, *m).map_or("-".into(), |c| {
                        format!(
                            "{} [{}, {}] ({}/{})",
                            pct(c.success.rate),
                            pct(c.success.low),
                            pct(c.success.high),
                            c.success.successes,
                            c.success.trials
                        )
                    })
                })
                .collect();
            let _ = writeln!(s, "| {name} | {} |", cells.join(" | "));
        }
        let _ = writeln!(s, "\nFailure reasons:\n");
        for c in &self.table1 {
            if !c.failures.is_empty() {
                let f: Vec<String> = c.failures.iter().map(|(l, n)| format!("{l} {n}")).collect();
                let _ = writeln!(s, "- {} / {}: {}", c.participant, c.method.label(), f.join(", "));
            }
        }
        let _ = writeln!(
            s,
            "\n## Feasibility of demonstrations with vs without feedback (mean ± SD of per-demonstration mean w)\n"
        );
        let _ = writeln!(
            s,
            "| Participant | with feedback | without feedback | Welch t | df | p (two-sided) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for c in &self.feasibility_comparison {
            let (t, df) = c.welch.map_or(("n/a".into(), "n/a".into()), |w| {
                (format!("{:.2}", w.t), format!("{:.1}", w.df))
            });
            let _ = writeln!(
                s,
                "| {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {t} | {df} | {} |",
                c.participant,
                c.with_feedback.0,
                c.with_feedback.1,
                c.without_feedback.0,
                c.without_feedback.1,
                fmt_p(c.welch.as_ref())
            );
        }
        let _ = writeln!(
            s,
            "\n## Feasibility transition over the demonstrations (across participants)\n"
        );
        let _ = writeln!(
            s,
            "| # | with FB mean | with FB var | without FB mean | without FB var |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for r in &self.transition {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.4} | {:.3} | {:.4} |",
                r.index,
                r.mean_with_feedback,
                r.var_with_feedback,
                r.mean_without_feedback,
                r.var_without_feedback
            );
        }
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
                if d.feedback {
                    "with feedback"
                } else {
                    "without feedback"
                },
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
