//! The bench TOML's sections for the real bench: parsed with their defaults, round-tripped,
//! and bad values named by their field.

use fabco_hw::config::{DEFAULT_BENCH_TOML, TrackerKind};
use fabco_hw::{BenchConfig, RobotKind};

fn with(extra: &str) -> Result<BenchConfig, fabco_hw::HwError> {
    BenchConfig::from_toml_str(&format!("{DEFAULT_BENCH_TOML}\n{extra}"), "test.toml")
}

#[test]
fn the_real_bench_sections_parse_and_round_trip() {
    let cfg = with(
        r#"
[robot]
kind = "ur5e"

[robot.ur5e]
host = "192.168.1.10"
rtde_frequency_hz = 500.0

[gripper]
enabled = true
port = "/dev/ttyUSB1"

[encoder]
enabled = true
"#,
    )
    .expect("valid");
    assert_eq!(cfg.robot.kind, RobotKind::Ur5e);
    assert_eq!(cfg.robot.ur5e.host, "192.168.1.10");
    assert_eq!(cfg.robot.ur5e.rtde_port, 30004, "defaults fill the rest");
    assert!(cfg.gripper.enabled && cfg.gripper.port == "/dev/ttyUSB1" && cfg.gripper.closed_position == 1150);
    assert!(cfg.encoder.enabled && cfg.encoder.baud == 115_200);
    assert_eq!(cfg.mocap.tracker, TrackerKind::Simulated);
    let text = toml::to_string(&cfg).expect("write");
    let back = BenchConfig::from_toml_str(&text, "round trip").expect("read back");
    assert_eq!(back, cfg);
    // The shipped bench is the simulator with nothing real enabled.
    let sim = BenchConfig::default_sim();
    assert_eq!(sim.robot.kind, RobotKind::Simulated);
    assert!(!sim.gripper.enabled && !sim.encoder.enabled);
}

#[test]
fn bad_values_of_the_real_bench_are_named() {
    for (extra, field) in [
        (
            "[robot.ur5e]\nrtde_frequency_hz = 900.0",
            "robot.ur5e.rtde_frequency_hz",
        ),
        ("[robot.ur5e]\nhost = \" \"", "robot.ur5e.host"),
        ("[robot.ur5e]\nwatchdog_secs = 0.0", "robot.ur5e.watchdog_secs"),
        ("[gripper]\nclosed_position = -5", "gripper.closed_position"),
        (
            "[mocap.natnet]\npipette_body = \"interface\"",
            "mocap.natnet.interface_body",
        ),
    ] {
        let e = with(extra).expect_err(extra);
        assert!(e.to_string().contains(field), "{extra}: {e}");
    }
    let e = with("[robot]\nkind = \"ur10\"").expect_err("unknown arm");
    assert!(
        e.to_string().contains("ur10") || e.to_string().contains("kind"),
        "{e}"
    );
    let e = with("[gripper]\nspeed = 3").expect_err("unknown field");
    assert!(e.to_string().contains("speed"), "{e}");
}
