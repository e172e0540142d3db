//! The experiment's files: `report.md` (the design, the power calculation, the positive
//! control, the readings per rule and loss, the tables), `trials.csv` (one row per trial),
//! `cells.csv` (one row per cell), `rows.csv` (one row per training row: w and both ground
//! truths) and `summary.json`. With extensions, the same for the design with them under the
//! `-extended` names. The figure is drawn by the app (plotters) from the summary.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::analysis::ExperimentSummary;
use super::cell::CellResult;
use super::design::{Arm, DESIGN_FILE, WeightingDesign};
use crate::error::{LearningError, LearningResult, io_err, write_atomically};

/// The figure's file name (written by the app beside the report).
pub const FIGURE_FILE: &str = "success_vs_dose.png";

fn pct(x: f64) -> String {
    format!("{:.0} %", x * 100.0)
}

fn interval(i: Option<crate::resampling::Interval>) -> String {
    i.map_or_else(|| "–".into(), |d| d.describe(100.0, 1))
}

fn p_text(p: Option<f64>) -> String {
    p.map_or_else(
        || "–".into(),
        |p| {
            if p < 0.001 {
                "<0.001".into()
            } else {
                format!("{p:.3}")
            }
        },
    )
}

fn join<T: ToString>(v: &[T]) -> String {
    v.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
}

/// The report in Markdown: the design and its power, the positive control and the dose-0
/// check, detection, the contrasts per loss, success by dose and arm, the files.
pub fn markdown(design: &WeightingDesign, summary: &ExperimentSummary, results: &[CellResult]) -> String {
    let mut out = String::new();
    design_section(&mut out, design, summary, results);
    control_section(&mut out, design, summary);
    detection_section(&mut out, design, summary);
    contrasts_section(&mut out, design, summary);
    dose_tables(&mut out, design, summary);
    files_section(&mut out);
    out
}

/// The design in words, its power, sigma_w per dynamics seed, the intervals and the rule.
fn design_section(
    out: &mut String,
    design: &WeightingDesign,
    summary: &ExperimentSummary,
    results: &[CellResult],
) {
    let trials: usize = results
        .iter()
        .flat_map(|r| &r.arms)
        .map(|a| a.success.len())
        .sum();
    let _ = writeln!(out, "# Weighting experiment ({} design)\n", design.preset);
    let _ = writeln!(
        out,
        "Base demonstrators in their with-feedback traits: {} (up to {} demonstrations each per cell, \
         pooled into one training set per arm). Each habit injected into a share (the dose) of \
         the demonstrations; the arms train on the same demonstrations under each loss ({}) and \
         are rolled out from the same {} starts per seed. Seeds: {} ({}), the policy \
         initialisation seed {} + the seed. w from the `{}` IDM/FDM of dynamics seeds {} (seed \
         k of the list scored by dynamics seed k mod {}), sigma_w {}, residual norm {:?}; the \
         `w-calibrated` arm's sigma_w maps the {} quantile of each dynamics seed's held-out robot \
         residuals to w = {}. Every arm keeps its {} checkpoint. {} cells, {} trials in all. The \
         design is in `{DESIGN_FILE}`.\n",
        match &design.recorded {
            Some(r) => format!(
                "the recorded demonstrations of {} ({}; `base-demonstrations.json`, SHA-256 {})",
                r.source,
                r.participants
                    .iter()
                    .map(|p| format!("{}: {}", p.code, p.demonstrations))
                    .collect::<Vec<_>>()
                    .join(", "),
                &r.sha256[..12.min(r.sha256.len())]
            ),
            None => design
                .participants
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        },
        design.demonstrations_per_participant,
        join(&design.losses.iter().map(|l| l.as_str()).collect::<Vec<_>>()),
        design.trials,
        summary.seeds.len(),
        join(&summary.seeds),
        design.policy.train.seed,
        design.dynamics_preset,
        join(&design.dynamics_seeds),
        design.dynamics_seeds.len(),
        design.sigma_w,
        design.residual_norm,
        design.calibration.quantile,
        design.calibration.w_at_quantile,
        match design.checkpoint {
            crate::train::Checkpoint::LastEpoch => "last-epoch",
            crate::train::Checkpoint::BestValidation => "best-validation",
        },
        results.len(),
        trials
    );
    let _ = writeln!(
        out,
        "Power: {}; these {} seeds give {:.0} % power{}.\n",
        design.power.describe(),
        summary.seeds.len(),
        design.power.power_with_design_seeds * 100.0,
        if design.underpowered {
            " (run underpowered on purpose: `--underpowered`)"
        } else {
            ""
        }
    );
    let sigmas: Vec<String> = design
        .dynamics_seeds
        .iter()
        .filter_map(|s| {
            results
                .iter()
                .find(|r| r.cell.dynamics_seed == *s)
                .map(|r| format!("{s}: {:.3}", r.calibrated_sigma_w))
        })
        .collect();
    let _ = writeln!(
        out,
        "Calibrated sigma_w per dynamics seed: {}.\n",
        sigmas.join(", ")
    );
    let _ = writeln!(
        out,
        "Intervals: {:.0} % hierarchical bootstrap over seeds, then trials ({} resamples).\n",
        design.bootstrap.level * 100.0,
        design.bootstrap.resamples
    );
    let _ = writeln!(
        out,
        "Reading rule (fixed in the design before the run): {}\n",
        design.rule.text
    );
}

/// The positive control's verdict and the dose-0 identity check.
fn control_section(out: &mut String, design: &WeightingDesign, summary: &ExperimentSummary) {
    if let Some(c) = &summary.control {
        let _ = writeln!(
            out,
            "## Positive control\n\nWrong labels on the infeasible rows (label + {:?}). w − unweighted: {}. **{}**\n",
            design
                .label_corruption
                .map(|l| l.offset_twist)
                .unwrap_or_default(),
            c.effects
                .iter()
                .map(|(l, e)| format!("{} {}", l.as_str(), interval(*e)))
                .collect::<Vec<_>>()
                .join("; "),
            if c.passes {
                "The control passes: the machinery finds the built-in effect."
            } else {
                "The control fails: the machinery does not find the built-in effect, so no reading of this design counts."
            }
        );
    }
    let _ = writeln!(
        out,
        "Dose 0: every arm whose rows all had weight 1 gave the trials of unweighted: {}.\n",
        if summary.dose0_identical { "yes" } else { "NO" }
    );
}

/// How well w finds each habit (AUROC against both tags), under the first loss.
fn detection_section(out: &mut String, design: &WeightingDesign, summary: &ExperimentSummary) {
    out.push_str("## Detection per habit and phase\n\n");
    out.push_str(
        "| habit | phase | AUROC vs habit tag | AUROC vs infeasibility tag | mean w habit / clean / infeasible | infeasible share of habit rows |\n|---|---|---|---|---|---|\n",
    );
    for f in summary.factors.iter().filter(|f| f.loss == design.losses[0]) {
        let a = |x: Option<f64>| x.map_or_else(|| "–".into(), |a| format!("{a:.3}"));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {:.3} / {:.3} / {:.3} | {:.2} |",
            f.factor.kind.as_str(),
            f.factor.phase.as_str(),
            a(f.auroc_habit),
            a(f.auroc_infeasible),
            f.mean_w_habit,
            f.mean_w_clean,
            f.mean_w_infeasible,
            f.infeasible_share_of_habit_rows
        );
    }
}

/// Per loss: each arm − unweighted over the non-zero doses, with p, Holm and the reading.
fn contrasts_section(out: &mut String, design: &WeightingDesign, summary: &ExperimentSummary) {
    for &loss in &design.losses {
        let _ = writeln!(
            out,
            "\n## {} loss: each arm − unweighted, averaged over the non-zero doses\n",
            loss.as_str().to_uppercase()
        );
        out.push_str("| habit | phase | harm (unweighted, doses − 0) | arm | arm − unweighted | p | p (Holm) | reading | arm − habit oracle |\n|---|---|---|---|---|---|---|---|---|\n");
        for f in summary.factors.iter().filter(|f| f.loss == loss) {
            for c in summary
                .contrasts
                .iter()
                .filter(|c| c.factor == f.factor && c.loss == loss && c.reference == Arm::UNWEIGHTED)
            {
                let vs_oracle = summary
                    .contrast(f.factor, loss, c.arm, Arm::HabitOracle)
                    .map_or_else(|| "–".into(), |o| interval(o.difference));
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    f.factor.kind.as_str(),
                    f.factor.phase.as_str(),
                    interval(f.harm),
                    c.arm,
                    interval(c.difference),
                    p_text(c.p),
                    p_text(c.p_holm),
                    c.reading.map_or("–", |r| r.describe()),
                    vs_oracle
                );
            }
        }
    }
}

/// Success by dose and arm, a table per factor and loss.
fn dose_tables(out: &mut String, design: &WeightingDesign, summary: &ExperimentSummary) {
    out.push_str("\nDifferences in percentage points. Holm over the weighting rules × infeasible factors of each loss; the oracles and `dropped` in a family of their own.\n\n## Success by dose and arm\n\n");
    for &loss in &design.losses {
        for &factor in &design.factors {
            let _ = writeln!(out, "### {}, {}\n", factor.describe(), loss.as_str());
            let _ = write!(out, "| dose |");
            for a in &design.arms {
                let _ = write!(out, " {a} |");
            }
            let _ = write!(out, "\n|---|");
            for _ in &design.arms {
                out.push_str("---|");
            }
            out.push('\n');
            for &dose in &design.doses {
                let _ = write!(out, "| {} |", pct(dose));
                for &arm in &design.arms {
                    let p = summary.points.iter().find(|p| {
                        p.factor == factor && p.loss == loss && (p.dose - dose).abs() < 1e-12 && p.arm == arm
                    });
                    let _ = write!(
                        out,
                        " {} |",
                        p.map_or_else(|| "–".into(), |p| p.success.describe(100.0, 0))
                    );
                }
                out.push('\n');
            }
            out.push('\n');
        }
    }
}

/// Where the figure and the files are.
fn files_section(out: &mut String) {
    let _ = writeln!(
        out,
        "## Figure\n\n`{FIGURE_FILE}`: success against dose per arm, one panel per habit and phase, \
         with the interval as a band.\n\n## Files\n\n`trials.csv` (one row per trial), `cells.csv` \
         (one row per cell), `rows.csv` (one row per training row: w, the habit tag, the \
         infeasibility tag), `summary.json`, `cells/` (each cell's result under its cache key)."
    );
}

fn kind_phase(r: &CellResult) -> (&'static str, &'static str) {
    r.cell
        .factor
        .map_or(("none", "none"), |f| (f.kind.as_str(), f.phase.as_str()))
}

/// `trials.csv`: cell, seed, dynamics seed, kind, phase, dose, loss, arm, trial, outcome, success.
pub fn trials_csv(results: &[CellResult]) -> String {
    let mut out = String::from("cell,seed,dynamics_seed,kind,phase,dose,loss,arm,trial,outcome,success\n");
    for r in results {
        let (kind, phase) = kind_phase(r);
        for a in &r.arms {
            for (t, (o, s)) in a.outcomes.iter().zip(&a.success).enumerate() {
                let _ = writeln!(
                    out,
                    "{},{},{},{kind},{phase},{},{},{},{t},{o},{}",
                    r.cell.index,
                    r.cell.seed,
                    r.cell.dynamics_seed,
                    r.cell.dose,
                    a.loss.as_str(),
                    a.arm,
                    u8::from(*s)
                );
            }
        }
    }
    out
}

/// `rows.csv`: cell, row, demonstration, w, habit (0/1), infeasibility (the limit's id or empty).
pub fn rows_csv(results: &[CellResult]) -> String {
    let mut out = String::from("cell,seed,kind,phase,dose,row,demonstration,w,habit,infeasibility\n");
    for r in results {
        let (kind, phase) = kind_phase(r);
        for (i, x) in r.rows.iter().enumerate() {
            let _ = writeln!(
                out,
                "{},{},{kind},{phase},{},{i},{},{:.5},{},{}",
                r.cell.index,
                r.cell.seed,
                r.cell.dose,
                x.demonstration,
                x.w,
                u8::from(x.habit),
                x.infeasible.map_or("", |k| k.as_str())
            );
        }
    }
    out
}

/// `cells.csv`: one row per cell with its demonstrations, detection and each arm's success.
pub fn cells_csv(design: &WeightingDesign, results: &[CellResult]) -> String {
    let mut out = String::from(
        "cell,seed,dynamics_seed,kind,phase,dose,demonstrations,injected_demonstrations,rejected_takes,mean_w,calibrated_sigma_w,habit_rows,clean_rows,mean_w_habit,mean_w_clean,auroc_habit,infeasible_rows,mean_w_infeasible,auroc_infeasible",
    );
    for &loss in &design.losses {
        for a in &design.arms {
            let _ = write!(out, ",success_{}_{a}", loss.as_str());
        }
    }
    for &loss in &design.losses {
        for a in &design.arms {
            let _ = write!(out, ",val_loss_unweighted_{}_{a}", loss.as_str());
        }
    }
    out.push('\n');
    let auroc = |a: Option<f64>| a.map_or_else(String::new, |a| format!("{a:.4}"));
    for r in results {
        let (kind, phase) = kind_phase(r);
        let (d, i) = (&r.detection, &r.infeasibility_detection);
        let _ = write!(
            out,
            "{},{},{},{kind},{phase},{},{},{},{},{:.4},{:.4},{},{},{:.4},{:.4},{},{},{:.4},{}",
            r.cell.index,
            r.cell.seed,
            r.cell.dynamics_seed,
            r.cell.dose,
            r.demonstrations,
            r.injected_demonstrations,
            r.rejected_takes,
            r.mean_w,
            r.calibrated_sigma_w,
            d.injected_rows,
            d.clean_rows,
            d.mean_w_injected,
            d.mean_w_clean,
            auroc(d.auroc),
            i.injected_rows,
            i.mean_w_injected,
            auroc(i.auroc)
        );
        for &loss in &design.losses {
            for &arm in &design.arms {
                let rate = r.arm(arm, loss).map_or(f64::NAN, success_rate);
                let _ = write!(out, ",{rate:.4}");
            }
        }
        for &loss in &design.losses {
            for &arm in &design.arms {
                let v = r.arm(arm, loss).map_or(f64::NAN, |a| a.final_val_loss_unweighted);
                let _ = write!(out, ",{v:.5}");
            }
        }
        out.push('\n');
    }
    out
}

fn success_rate(a: &super::cell::ArmTrials) -> f64 {
    a.success.iter().filter(|s| **s).count() as f64 / a.success.len().max(1) as f64
}

/// Write the report, the CSVs and the summary into `out` (`suffix` after each file's stem:
/// "" for the design, "-extended" with its extensions); the paths written.
pub fn write_all(
    out: &Path,
    design: &WeightingDesign,
    summary: &ExperimentSummary,
    results: &[CellResult],
    suffix: &str,
) -> LearningResult<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let json = serde_json::to_string_pretty(summary).map_err(|e| LearningError::Malformed {
        path: out.join("summary.json").display().to_string(),
        record: 0,
        reason: e.to_string(),
    })?;
    let files = [
        ("report", "md", markdown(design, summary, results)),
        ("trials", "csv", trials_csv(results)),
        ("cells", "csv", cells_csv(design, results)),
        ("rows", "csv", rows_csv(results)),
        ("summary", "json", json),
    ];
    let mut written = Vec::new();
    for (stem, ext, text) in files {
        let path = out.join(format!("{stem}{suffix}.{ext}"));
        write_atomically(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}
