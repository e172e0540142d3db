//! `fabco twin`: the UR5e's digital twin on loopback (RTDE, script port, dashboard), backed by
//! the simulated arm, and on request the sensing twins (NatNet as Motive, streaming synthetic
//! participants' demonstrations; the gripper and the finger encoder on pseudo-terminals), until
//! interrupted. Point a bench at them with the TOML it prints or writes.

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
        reply_delay: Duration::from_millis(a.reply_delay_ms),
        ..TwinOptions::default()
    };
    let twin = std::sync::Arc::new(UrTwin::start(bench, &options)?);
    let addr = twin.addresses();
    println!(
        "UR5e twin: RTDE {}, script port {}, dashboard {} ({:?} clock, the simulated arm)",
        addr.rtde, addr.script, addr.dashboard, options.clock
    );
    let mut out = twin.bench_config(bench);
    let _sensing = start_sensing_twins(bench, a, &twin, &mut out)?;
    let section = robot_toml(&twin, bench)?;
    match &a.write_bench {
        Some(path) => {
            let mut full = toml::to_string(&out).context("writing the bench configuration")?;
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

/// The sensing twins kept alive while `fabco twin` runs.
struct SensingTwins {
    _gripper: Option<fabco_hw::gripper::GripperTwin>,
    _threads: Vec<std::thread::JoinHandle<()>>,
}

fn parse_version(text: &str) -> Result<fabco_hw::natnet::Version> {
    let mut parts = text.split('.').map(str::parse::<u8>);
    match (parts.next(), parts.next()) {
        (Some(Ok(major)), Some(Ok(minor))) => Ok(fabco_hw::natnet::Version::new(major, minor)),
        _ => anyhow::bail!("--natnet-version `{text}`: give major.minor, e.g. 4.1"),
    }
}

/// Start what `a` asks for and point `out` at it.
fn start_sensing_twins(
    bench: &BenchConfig,
    a: &TwinArgs,
    arm: &std::sync::Arc<UrTwin>,
    out: &mut BenchConfig,
) -> Result<SensingTwins> {
    use fabco_hw::PoseTracker;
    use fabco_hw::natnet::{NatNetTwin, NatNetTwinOptions};
    let mut threads = Vec::new();
    if let Some(port) = a.natnet_port {
        let n = &bench.mocap.natnet;
        let mut natnet = NatNetTwin::start(NatNetTwinOptions {
            command_port: port,
            version: parse_version(&a.natnet_version)?,
            bodies: [n.interface_body.clone(), n.pipette_body.clone()],
            rate_hz: bench.mocap.rate_hz,
            base_from_mocap: n.base_from_mocap,
            centre_in_base_m: bench.workspace.centre_in_base_m,
            multicast: None,
        })?;
        println!(
            "NatNet twin (Motive): command port {} (unicast, bitstream {})",
            natnet.address(),
            a.natnet_version
        );
        out.mocap.tracker = fabco_hw::config::TrackerKind::Natnet;
        out.mocap.natnet.server = natnet.address().ip().to_string();
        out.mocap.natnet.command_port = natnet.address().port();
        out.mocap.natnet.multicast = false;
        let b = bench.clone();
        if a.natnet_follows_arm {
            // The pipette body is the arm's gripped pipette (calibration, watching rollouts).
            let arm = std::sync::Arc::clone(arm);
            threads.push(
                std::thread::Builder::new()
                    .name("natnet-twin-arm".into())
                    .spawn(move || {
                        use fabco_hw::RobotArm;
                        let scene = fabco_hw::TaskScene::new(&b);
                        let period = Duration::from_secs_f64(1.0 / b.mocap.rate_hz);
                        for k in 0u64.. {
                            let Ok(tcp) = arm.with_state(|s| s.arm.tcp_pose()) else {
                                return;
                            };
                            let f = fabco_hw::TrackerFrame {
                                time_secs: k as f64 * period.as_secs_f64(),
                                interface: Some(tcp),
                                pipette: Some(scene.pipette_pose(&tcp, &fabco_hw::GraspOffset::NOMINAL)),
                                gripper_opening_m: None,
                            };
                            if natnet.send_frame(&f).is_err() {
                                return;
                            }
                            std::thread::sleep(period);
                        }
                    })
                    .context("starting the NatNet stream")?,
            );
            return finish_sensing(bench, a, out, threads);
        }
        threads.push(
            std::thread::Builder::new()
                .name("natnet-twin-stream".into())
                .spawn(move || {
                    use rand::SeedableRng;
                    let scene = fabco_hw::TaskScene::new(&b);
                    let people = fabco_hw::sim::ParticipantConfig::shipped();
                    let period = Duration::from_secs_f64(1.0 / b.mocap.rate_hz);
                    for take in 0u64.. {
                        let mut rng = rand::rngs::StdRng::seed_from_u64(take);
                        let person =
                            fabco_hw::sim::Participant::new(people[take as usize % people.len()].clone(), &b);
                        let start = scene.random_demonstration_start(&mut rng);
                        let motion = person.demonstrate(&scene, &start, &mut rng);
                        let Ok(mut tracker) = fabco_hw::sim::SimTracker::new(&motion, &b.mocap, rng) else {
                            return;
                        };
                        while let Ok(Some(f)) = tracker.next_frame() {
                            if natnet.send_frame(&f).is_err() {
                                return;
                            }
                            std::thread::sleep(period);
                        }
                        std::thread::sleep(Duration::from_secs(1));
                    }
                })
                .context("starting the NatNet stream")?,
        );
    }
    finish_sensing(bench, a, out, threads)
}

/// The gripper and encoder twins, after the NatNet one.
fn finish_sensing(
    bench: &BenchConfig,
    a: &TwinArgs,
    out: &mut BenchConfig,
    mut threads: Vec<std::thread::JoinHandle<()>>,
) -> Result<SensingTwins> {
    let gripper = if a.gripper {
        let g = fabco_hw::gripper::GripperTwin::start(bench.gripper.id)?;
        println!(
            "gripper twin (RH-P12-RN(A), id {}): {}",
            bench.gripper.id,
            g.port().display()
        );
        out.gripper.enabled = true;
        out.gripper.port = g.port().display().to_string();
        Some(g)
    } else {
        None
    };
    if a.encoder {
        let mut e = fabco_hw::encoder::EncoderTwin::start()?;
        println!("finger encoder twin: {}", e.port().display());
        out.encoder.enabled = true;
        out.encoder.port = e.port().display().to_string();
        threads.push(
            std::thread::Builder::new()
                .name("encoder-twin-stream".into())
                .spawn(move || {
                    for seq in 0u32.. {
                        let t = f64::from(seq) * 0.005;
                        let opening_m = 0.02 + 0.015 * (t * 0.8).sin();
                        let r = fabco_hw::encoder::EncoderReading {
                            seq,
                            device_time_secs: t,
                            raw: (opening_m / 0.04 * 4095.0).clamp(0.0, 4095.0) as u16,
                            opening_m,
                        };
                        if e.send(&r).is_err() {
                            return;
                        }
                        std::thread::sleep(Duration::from_millis(5));
                    }
                })
                .context("starting the encoder stream")?,
        );
    }
    Ok(SensingTwins {
        _gripper: gripper,
        _threads: threads,
    })
}
