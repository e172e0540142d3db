//! `fabco upgrade-models`: model-set folders of the older conventions rewritten as one
//! `model_set.json` (the pipeline's `ModelSetDir::upgrade`).

use anyhow::{Result, bail};
use fabco_learning::pipeline::ModelSetDir;

use crate::cli::UpgradeModelsArgs;

/// Run it.
pub fn run(a: &UpgradeModelsArgs) -> Result<()> {
    for dir in &a.dirs {
        let set = ModelSetDir::new(dir);
        if !set.has_models() {
            bail!(
                "{} holds no IDM and FDM (idm.bpk, fdm.bpk with their .json)",
                dir.display()
            );
        }
        if set.upgrade()? {
            println!(
                "{}: rewritten as {}",
                dir.display(),
                set.manifest_path().display()
            );
        } else {
            println!("{}: nothing to rewrite", dir.display());
        }
    }
    Ok(())
}
