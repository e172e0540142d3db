//! `fabco export model`: an IDM, FDM or policy as a safetensors file in PyTorch's layout, with
//! its metadata (network shape, normalisation, history) inside. (`fabco export lerobot` is the
//! next step of the export issue.)

use anyhow::{Context, Result, bail};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::export::export_safetensors;
use fabco_learning::{DynamicsKind, DynamicsModel, Policy};

use crate::cli::{ExportArgs, ExportWhat};

/// Run it.
pub fn run(a: &ExportArgs) -> Result<()> {
    match &a.what {
        ExportWhat::Model(m) => {
            let record = &m.model;
            let dir = record
                .parent()
                .with_context(|| format!("{} has no folder", record.display()))?;
            let stem = record.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
            let meta_path = record.with_extension("json");
            let meta_json = std::fs::read_to_string(&meta_path)
                .with_context(|| format!("reading the model's metadata {}", meta_path.display()))?;
            let cpu = backend::select(BackendChoice::Cpu)?;
            match stem {
                "idm" | "fdm" => {
                    let kind = if stem == "idm" {
                        DynamicsKind::Idm
                    } else {
                        DynamicsKind::Fdm
                    };
                    let model = DynamicsModel::load(dir, kind, &cpu.device)?;
                    export_safetensors(model.network(), stem, &meta_json, &m.out)?;
                }
                "policy" => {
                    let policy = Policy::load(dir, &cpu.device)?;
                    export_safetensors(policy.network(), stem, &meta_json, &m.out)?;
                }
                other => bail!(
                    "{}: a model file is idm.bpk, fdm.bpk or policy.bpk, not `{other}`",
                    record.display()
                ),
            }
            println!(
                "wrote {} ({stem}, PyTorch layout, metadata inside)",
                m.out.display()
            );
            Ok(())
        }
    }
}
