//! The experiment's files: `report.md` (the design, the tables, the reading per factor),
//! `trials.csv` (one row per trial), `cells.csv` (one row per cell) and `summary.json`. The
//! figure is drawn by the app (plotters) from the summary.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::analysis::ExperimentSummary;
use super::cell::CellResult;
use super::design::{DESIGN_FILE, WeightingDesign};
use crate::error::{LearningError, LearningResult, io_err, write_atomically};

/// The figure's file name (written by the app beside the report).
pub const FIGURE_FILE: &str = "success_vs_dose.png";

fn pct(x: f64) -> String {
    format!("{:.0} %", x * 100.0)
}

/// The report in Markdown.
pub fn markdown(design: &WeightingDesign, summary: &ExperimentSummary, results: &[CellResult]) -> String {
    let mut out = String::new();
    let trials: usize = results
        .iter()
        .flat_map(|r| &r.arms)
        .map(|a| a.success.len())
        .sum();
    let _ = writeln!(out, "# Weighting experiment ({} design)\n", design.preset);
    let _ = writeln!(
        out,
        "Base demonstrators in their with-feedback traits: {} ({} demonstrations each per cell, \
         pooled into one training set per arm). Each habit injected into a share (the dose) of \
         the demonstrations; the arms train on the same demonstrations and are rolled out from \
         the same {} starts per seed. Seeds: {} ({}). Every arm keeps its {} checkpoint. \
         w from the `{}` IDM/FDM (seed {}), sigma_w {}. {} cells, {} trials in all. The design \
         is in `{DESIGN_FILE}`.\n",
        design
            .participants
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        design.demonstrations_per_participant,
        design.trials,
        design.seeds.len(),
        design
            .seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        match design.checkpoint {
            crate::train::Checkpoint::LastEpoch => "last-epoch",
            crate::train::Checkpoint::BestValidation => "best-validation",
        },
        design.dynamics_preset,
        design.dynamics_seed,
        design.sigma_w,
        results.len(),
        trials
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
    out.push_str("## Reading per habit and phase\n\n");
    out.push_str(
        "| habit | phase | mean w injected / clean | AUROC (range) | harm (unweighted, top dose − 0) | weighted − unweighted (top dose) | reading |\n|---|---|---|---|---|---|---|\n",
    );
    for f in &summary.factors {
        let _ = writeln!(
            out,
            "| {} | {} | {:.3} / {:.3} | {} | {} | {} | {} |",
            f.factor.kind.as_str(),
            f.factor.phase.as_str(),
            f.mean_w_injected,
            f.mean_w_clean,
            match (f.auroc, f.auroc_range) {
                (Some(a), Some((lo, hi))) => format!("{a:.3} ({lo:.3}–{hi:.3})"),
                _ => "–".into(),
            },
            f.harm.map_or_else(|| "–".into(), |h| h.describe(100.0, 1)),
            f.weighting_effect
                .map_or_else(|| "–".into(), |h| h.describe(100.0, 1)),
            f.reading.describe()
        );
    }
    out.push_str("\nDifferences in percentage points.\n\n## Success by dose and arm\n\n");
    for f in &summary.factors {
        let _ = writeln!(out, "### {}\n", f.factor.describe());
        let _ = write!(out, "| dose |");
        for a in &design.arms {
            let _ = write!(out, " {} |", a.label());
        }
        let _ = write!(out, "\n|---|");
        for _ in &design.arms {
            out.push_str("---|");
        }
        out.push('\n');
        for &dose in &design.doses {
            let _ = write!(out, "| {} |", pct(dose));
            for &arm in &design.arms {
                let p = summary
                    .points
                    .iter()
                    .find(|p| p.factor == f.factor && (p.dose - dose).abs() < 1e-12 && p.arm == arm);
                let _ = write!(
                    out,
                    " {} |",
                    p.map_or_else(|| "–".into(), |p| p.success.describe(100.0, 0))
                );
            }
            out.push('\n');
        }
        out.push_str("\n| dose | contrast | difference [95 % CI] |\n|---|---|---|\n");
        for c in summary.contrasts.iter().filter(|c| c.factor == f.factor) {
            let _ = writeln!(
                out,
                "| {} | {} | {} |",
                pct(c.dose),
                c.what,
                c.difference.map_or_else(|| "–".into(), |d| d.describe(100.0, 1))
            );
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "## Figure\n\n`{FIGURE_FILE}`: success against dose per arm, one panel per habit and phase, \
         with the interval as a band.\n\n## Files\n\n`trials.csv` (one row per trial), `cells.csv` \
         (one row per cell), `summary.json`, `cells/` (each cell's result under its cache key)."
    );
    out
}

/// `trials.csv`: cell, seed, kind, phase, dose, arm, trial, outcome, success.
pub fn trials_csv(results: &[CellResult]) -> String {
    let mut out = String::from("cell,seed,kind,phase,dose,arm,trial,outcome,success\n");
    for r in results {
        let (kind, phase) = r
            .cell
            .factor
            .map_or(("none", "none"), |f| (f.kind.as_str(), f.phase.as_str()));
        for a in &r.arms {
            for (t, (o, s)) in a.outcomes.iter().zip(&a.success).enumerate() {
                let _ = writeln!(
                    out,
                    "{},{},{kind},{phase},{},{},{t},{o},{}",
                    r.cell.index,
                    r.cell.seed,
                    r.cell.dose,
                    a.arm.as_str(),
                    u8::from(*s)
                );
            }
        }
    }
    out
}

/// `cells.csv`: one row per cell with its demonstrations, detection and each arm's success.
pub fn cells_csv(design: &WeightingDesign, results: &[CellResult]) -> String {
    let mut out = String::from(
        "cell,seed,kind,phase,dose,demonstrations,injected_demonstrations,rejected_takes,mean_w,injected_rows,clean_rows,mean_w_injected,mean_w_clean,auroc",
    );
    for a in &design.arms {
        let _ = write!(out, ",success_{}", a.as_str());
    }
    out.push('\n');
    for r in results {
        let (kind, phase) = r
            .cell
            .factor
            .map_or(("none", "none"), |f| (f.kind.as_str(), f.phase.as_str()));
        let d = &r.detection;
        let _ = write!(
            out,
            "{},{},{kind},{phase},{},{},{},{},{:.4},{},{},{:.4},{:.4},{}",
            r.cell.index,
            r.cell.seed,
            r.cell.dose,
            r.demonstrations,
            r.injected_demonstrations,
            r.rejected_takes,
            r.mean_w,
            d.injected_rows,
            d.clean_rows,
            d.mean_w_injected,
            d.mean_w_clean,
            d.auroc.map_or_else(String::new, |a| format!("{a:.4}"))
        );
        for &arm in &design.arms {
            let rate = r.arm(arm).map_or(f64::NAN, success_rate);
            let _ = write!(out, ",{rate:.4}");
        }
        out.push('\n');
    }
    out
}

fn success_rate(a: &super::cell::ArmTrials) -> f64 {
    a.success.iter().filter(|s| **s).count() as f64 / a.success.len().max(1) as f64
}

/// Write the report, the CSVs and the summary into `out`; the paths written.
pub fn write_all(
    out: &Path,
    design: &WeightingDesign,
    summary: &ExperimentSummary,
    results: &[CellResult],
) -> LearningResult<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let json = serde_json::to_string_pretty(summary).map_err(|e| LearningError::Malformed {
        path: out.join("summary.json").display().to_string(),
        record: 0,
        reason: e.to_string(),
    })?;
    let files = [
        ("report.md", markdown(design, summary, results)),
        ("trials.csv", trials_csv(results)),
        ("cells.csv", cells_csv(design, results)),
        ("summary.json", json),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        write_atomically(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}
