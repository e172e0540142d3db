//! `fabco twin`: the UR5e's digital twin on loopback (RTDE, script port, dashboard), backed by
//! the simulated arm, until interrupted. Point a bench at it with the TOML it prints or writes.

use std::time::Duration;

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_hw::ur::{TwinClock, TwinOptions, UrTwin};

use crate::cli::TwinArgs;

/// The `[robot]` section that points a bench at the twin.
pub fn robot_toml(twin: &UrTwin, bench: &BenchConfig) -> Result<String> {
    #[derive(serde::Serialize)]
    struct Section<'a> {
        robot: &'a fabco_hw::RobotConfig,
    }
    let cfg = twin.bench_config(bench);
    toml::to_string(&Section { robot: &cfg.robot }).context("writing the [robot] section")
}

/// Run it.
pub fn run(bench: &BenchConfig, a: &TwinArgs) -> Result<()> {
    let options = TwinOptions {
        host: a.host,
        rtde_port: a.rtde_port,
        script_port: a.script_port,
        dashboard_port: a.dashboard_port,
        clock: if a.stepped {
            TwinClock::Stepped
        } else {
            TwinClock::RealTime
        },
        ..TwinOptions::default()
    };
    let twin = UrTwin::start(bench, &options)?;
    let addr = twin.addresses();
    println!(
        "UR5e twin: RTDE {}, script port {}, dashboard {} ({:?} clock, the simulated arm)",
        addr.rtde, addr.script, addr.dashboard, options.clock
    );
    let section = robot_toml(&twin, bench)?;
    match &a.write_bench {
        Some(path) => {
            let mut full =
                toml::to_string(&twin.bench_config(bench)).context("writing the bench configuration")?;
            full.push('\n');
            // Written whole, then renamed: a reader never sees half a file.
            let partial = path.with_extension("toml.partial");
            std::fs::write(&partial, full).with_context(|| format!("writing {}", partial.display()))?;
            std::fs::rename(&partial, path).with_context(|| format!("writing {}", path.display()))?;
            println!("wrote a bench configuration for it to {}", path.display());
        }
        None => println!("add this to a bench TOML (fabco --bench FILE ...):\n\n{section}"),
    }
    let mut seen = 0;
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let events: Vec<String> = twin.with_state(|s| s.events[seen..].to_vec());
        seen += events.len();
        for e in events {
            println!("twin: {e}");
        }
        if let Some(limit) = a.seconds
            && twin.with_state(|s| s.time_secs()) >= limit
        {
            return Ok(());
        }
    }
}
