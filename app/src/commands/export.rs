//! `fabco export`: `lerobot` writes the store's demonstrations as a LeRobot v3 dataset with
//! per-frame feasibility; `model` writes an IDM, FDM or policy as a safetensors file in
//! PyTorch's layout, with its metadata (network shape, normalisation, history) inside.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::export::{export_safetensors, probe};
use fabco_learning::{DynamicsKind, DynamicsModel, Policy};

use crate::cli::{ExportArgs, ExportLerobotArgs, ExportModelArgs, ExportWhat};
use crate::lerobot::export::{EnvironmentState, ExportFilter, export_dataset};

/// Run it.
pub fn run(a: &ExportArgs, bench: &fabco_hw::BenchConfig, store_path: &Path) -> Result<()> {
    match &a.what {
        ExportWhat::Model(m) => model(m),
        ExportWhat::Lerobot(l) => lerobot(l, bench, store_path),
    }
}

fn lerobot(a: &ExportLerobotArgs, bench: &fabco_hw::BenchConfig, store_path: &Path) -> Result<()> {
    let filter = ExportFilter {
        participants: a.participants.clone(),
        condition: a.condition,
        accepted_only: a.accepted_only,
        min_feasibility: a.min_feasibility,
    };
    filter.validate()?;
    if !store_path.exists() {
        bail!(
            "{}: no study store there (choose one with --store)",
            store_path.display()
        );
    }
    let store = crate::store::open_for_reading(store_path)?;
    let s = export_dataset(&store, &filter, &EnvironmentState::of_bench(bench), &a.out)?;
    println!(
        "wrote {} (LeRobot v3.0): {} episodes, {} frames{}",
        s.dir.display(),
        s.episodes,
        s.frames,
        if s.skipped_unscored > 0 {
            format!("; {} attempts without scored steps left out", s.skipped_unscored)
        } else {
            String::new()
        },
    );
    if let Some(w) = a.min_feasibility {
        println!(
            "{} episodes with mean w below {w} left out",
            s.below_min_feasibility
        );
    }
    Ok(())
}

fn model(m: &ExportModelArgs) -> Result<()> {
    let record = &m.model;
    let dir = record
        .parent()
        .with_context(|| format!("{} has no folder", record.display()))?;
    let stem = record.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let meta_path = record.with_extension("json");
    let meta_json = std::fs::read_to_string(&meta_path)
        .with_context(|| format!("reading the model's metadata {}", meta_path.display()))?;
    let cpu = backend::select(BackendChoice::Cpu)?;
    let network = match stem {
        "idm" | "fdm" => {
            let kind = if stem == "idm" {
                DynamicsKind::Idm
            } else {
                DynamicsKind::Fdm
            };
            let model = DynamicsModel::load(dir, kind, &cpu.device)?;
            export_safetensors(model.network(), stem, &meta_json, &m.out)?;
            m.probe
                .as_ref()
                .map(|p| (p, probe(model.network(), 8, &cpu.device)))
        }
        "policy" => {
            let policy = Policy::load(dir, &cpu.device)?;
            export_safetensors(policy.network(), stem, &meta_json, &m.out)?;
            m.probe
                .as_ref()
                .map(|p| (p, probe(policy.network(), 8, &cpu.device)))
        }
        other => bail!(
            "{}: a model file is idm.bpk, fdm.bpk or policy.bpk, not `{other}`",
            record.display()
        ),
    };
    if let Some((path, p)) = network {
        std::fs::write(path, serde_json::to_string(&p?)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    println!(
        "wrote {} ({stem}, PyTorch layout, metadata inside)",
        m.out.display()
    );
    Ok(())
}
