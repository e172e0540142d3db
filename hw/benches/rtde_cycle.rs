//! How fast the UR driver runs against its twin on loopback, and how fast the RTDE codec
//! decodes a data package. `cargo bench -p fabco-hw --bench rtde_cycle`.
//!
//! Prints: RTDE cycles per second through `UrArm::step` (stepped twin: each cycle is one
//! input package, one servo tick, one output package), the control steps per second that
//! gives, and the decode rate of the driver's output recipe.

use std::time::Instant;

use fabco_hw::ur::program;
use fabco_hw::ur::rtde::codec::recipe_from_reply;
use fabco_hw::ur::rtde::{ServerPacket, Value};
use fabco_hw::ur::{TwinClock, TwinOptions, UrArm, UrTwin};
use fabco_hw::{BenchConfig, RobotArm, Twist};

fn main() {
    let bench = BenchConfig::default_sim();
    let twin = UrTwin::start(
        &bench,
        &TwinOptions {
            clock: TwinClock::Stepped,
            ..TwinOptions::default()
        },
    )
    .expect("twin");
    let cfg = twin.bench_config(&bench);
    let mut arm = UrArm::connect(&cfg).expect("connect");
    let steps = 2000;
    let cycles_per_step = bench.servo_steps_per_control();
    let t = Instant::now();
    for i in 0..steps {
        let s = if i % 200 < 100 { 0.02 } else { -0.02 };
        arm.send_twist(Twist::from_array([s, 0.0, 0.0, 0.0, 0.0, 0.0]))
            .expect("send");
        arm.step().expect("step");
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "UrArm against the stepped twin: {:.0} control steps/s, {:.0} RTDE cycles/s ({:.1} µs per cycle, {cycles_per_step} cycles per step)",
        steps as f64 / secs,
        (steps * cycles_per_step) as f64 / secs,
        secs * 1e6 / (steps * cycles_per_step) as f64
    );

    let names = program::output_variables();
    let types: Vec<String> = names
        .iter()
        .map(|n| match n.as_str() {
            "timestamp" => "DOUBLE",
            "actual_TCP_pose" | "actual_TCP_speed" | "actual_q" => "VECTOR6D",
            "runtime_state" => "UINT32",
            _ => "INT32",
        })
        .map(str::to_owned)
        .collect();
    let recipe = recipe_from_reply(1, &names, &types).expect("recipe");
    let values: Vec<Value> = recipe
        .variables()
        .iter()
        .map(|(_, t)| match t.name() {
            "DOUBLE" => Value::Double(1.0),
            "VECTOR6D" => Value::Vector6d([0.1; 6]),
            "UINT32" => Value::Uint32(2),
            _ => Value::Int32(7),
        })
        .collect();
    let bytes = ServerPacket::Data {
        recipe_id: 1,
        payload: recipe.encode_values(&values).expect("encode"),
    }
    .encode()
    .expect("encode");
    let n = 200_000;
    let t = Instant::now();
    let mut checksum = 0.0;
    for _ in 0..n {
        let (frame, _) = fabco_hw::ur::rtde::codec::split_frame(&bytes)
            .expect("frame")
            .expect("whole");
        if let Ok(ServerPacket::Data { payload, .. }) = ServerPacket::decode(&frame) {
            let v = recipe.decode_values(&payload).expect("decode");
            checksum += v[0].as_f64().unwrap_or(0.0);
        }
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "decoding the driver's {}-byte data package: {:.2} M packages/s ({:.0} ns each; checksum {checksum})",
        bytes.len(),
        n as f64 / secs / 1e6,
        secs * 1e9 / n as f64
    );
}
