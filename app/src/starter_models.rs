//! The first start without any dynamics models: the Setup screen offers one button that runs
//! a dynamics training job (see `training::dynamics`) with the small `starter` preset, about a
//! minute on two cores; the Training screen offers every preset and custom sizes.

/// The preset trained on a first start.
pub const STARTER_PRESET: &str = "starter";

/// The command line that makes the same models from a shell.
pub fn equivalent_command() -> String {
    format!("fabco collect --preset {STARTER_PRESET} && fabco train-dynamics --preset {STARTER_PRESET}")
}
