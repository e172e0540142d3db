//! The first start without any dynamics models: the Setup screen offers one button that runs
//! a dynamics training job (see `jobs::dynamics`) with the small `starter` preset (seconds on
//! two cores); the Training screen offers every preset and custom sizes.

use fabco_learning::DynamicsPresetName;

/// The preset trained on a first start.
pub const STARTER_PRESET: DynamicsPresetName = DynamicsPresetName::Starter;

/// The command line that makes the same models from a shell.
pub fn equivalent_command() -> String {
    format!("fabco collect --preset {STARTER_PRESET} && fabco train-dynamics --preset {STARTER_PRESET}")
}

/// How long the starter pair took where it was measured (the manual's "Speeds and build": collect 0.4 s and
/// train 3.9 s in a release build).
pub const STARTER_TIME_MEASURED: &str = "about 4 s on a 2-core AMD EPYC Zen 3, release build";

/// How long the quick pair took there (collect and train).
pub const QUICK_TIME_MEASURED: &str = "about 2 minutes on a 2-core AMD EPYC Zen 3";

/// The starter pair's time as the Setup screen says it: where it was measured, and that this
/// build is slower when it is a debug build.
pub fn time_estimate() -> String {
    if cfg!(debug_assertions) {
        format!("{STARTER_TIME_MEASURED}; this debug build takes longer")
    } else {
        STARTER_TIME_MEASURED.to_owned()
    }
}
