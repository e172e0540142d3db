//! `fabco`: the FABCO bench. Without a subcommand it opens the bench app; the subcommands
//! run the headless work (data, models, the simulated study, rendering).

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;
use fabco::cli::{AppArgs, Cli, Command};
use fabco::commands;
use fabco::store::default_store_path;
use fabco_hw::BenchConfig;
use fabco_learning::backend;

fn main() -> Result<ExitCode> {
    // Before any thread starts: training reuses freed tensor buffers instead of mapping fresh
    // pages each step (see `fabco_learning::malloc`); `FABCO_MALLOC=default` keeps glibc's own
    // thresholds (a smaller resident size after a training, slower CPU training).
    let malloc = if std::env::var("FABCO_MALLOC").is_ok_and(|v| v == "default") {
        None
    } else {
        Some(fabco_learning::malloc::keep_freed_memory_for_reuse())
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    log::debug!("allocator thresholds: {malloc:?}");
    let cli = Cli::parse();
    let bench = match &cli.bench {
        Some(p) => BenchConfig::load(p)?,
        None => BenchConfig::default_sim(),
    };
    let backend = match cli.backend {
        Some(b) => b,
        None => backend::choice_from_env()?,
    };
    let store = cli.store.clone().unwrap_or_else(default_store_path);
    let ok = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        None => commands::app::run(bench, &AppArgs::default_for_window(), backend, &store),
        Some(Command::App(a)) => commands::app::run(bench, &a, backend, &store),
        Some(Command::Collect(a)) => ok(commands::collect::run(&bench, &a)),
        Some(Command::TrainDynamics(a)) => ok(commands::train_dynamics::run(&bench, &a, backend)),
        Some(Command::EvalDynamics(a)) => ok(commands::eval_dynamics::run(&a, backend)),
        Some(Command::Render(a)) => ok(commands::render::run(&bench, &a)),
        Some(Command::Study(a)) => {
            // Naming a store is asking for the study in it: `--store` writes as `--write-store` does.
            let write = a.write_store || cli.store.is_some();
            ok(commands::study::run(
                &bench,
                &a,
                backend,
                write.then_some(store.as_path()),
            ))
        }
        Some(Command::Demo) => ok(commands::demo::run(&bench)),
        Some(Command::StoreSoak(a)) => ok(commands::store_soak::run(&bench, &a, backend, &store)),
        Some(Command::TlxSoak(a)) => ok(commands::tlx_soak::run(&a, &store)),
        Some(Command::GpuCheck(a)) => ok(commands::gpu_check::run(&bench, &a)),
        Some(Command::CliReference) => {
            use clap::CommandFactory as _;
            print!("{}", fabco::cli_reference::markdown(&Cli::command()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Report(a)) => ok(commands::report::run(&bench, &a, &store)),
        Some(Command::Twin(a)) => ok(commands::twin::run(&bench, &a)),
        Some(Command::CheckBench(a)) => ok(commands::check_bench::run(&bench, &a)),
        Some(Command::UpgradeModels(a)) => ok(commands::upgrade_models::run(&a)),
        Some(Command::Experiment(a)) => ok(commands::experiment::run(&bench, &a, backend)),
        Some(Command::Export(a)) => ok(commands::export::run(&a, &bench, &store)),
        Some(Command::Import(a)) => ok(commands::import::run(&a, &store)),
    }
}
