//! How fast the UR driver runs against its twin on loopback, and how fast the RTDE codec
//! decodes a data package. `cargo bench -p fabco-hw --bench rtde_cycle`.
//!
//! Prints: RTDE cycles per second through `UrArm::step` (stepped twin: each cycle is one
//! input package, one servo tick, one output package), the control steps per second that
//! gives, the decode rate of the driver's output recipe, and — against a real-time twin at an
//! e-series controller's 500 Hz — whether the client keeps up (output packages lost per
//! minute) and the round trip from a command to the state that shows it
//! (`RTDE_REALTIME_SECS`, default 60).

use std::time::Instant;

use fabco_hw::ur::program;
use fabco_hw::ur::rtde::codec::recipe_from_reply;
use fabco_hw::ur::rtde::{ServerPacket, Value};
use fabco_hw::ur::{TwinOptions, UrArm, UrTwin};
use fabco_hw::{BenchConfig, RobotArm, Twist};

/// A real-time twin at 500 Hz: the client answers every output package with its inputs, as
/// `UrArm` does; the twin's program echoes the counter it saw, which dates the round trip.
fn real_time_500_hz(secs: f64) {
    use fabco_hw::ur::program::{ProgramParams, input_variables, output_variables};
    use fabco_hw::ur::rtde::RtdeClient;
    use std::io::Write;
    let mut bench = BenchConfig::default_sim();
    bench.arm.servo_period_secs = 0.002;
    bench.validate().expect("500 Hz bench");
    let twin = UrTwin::start(&bench, &TwinOptions::default_real_time()).expect("twin");
    let mut c =
        RtdeClient::connect(twin.addresses().rtde, std::time::Duration::from_secs(1)).expect("connect");
    c.negotiate_protocol_version().expect("v2");
    let outputs = output_variables();
    c.setup_outputs(500.0, &outputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("outputs");
    let inputs = input_variables();
    c.setup_inputs(&inputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("inputs");
    c.start().expect("start");
    let mut script = std::net::TcpStream::connect(twin.addresses().script).expect("script port");
    script
        .write_all(program::script(&ProgramParams::for_arm(&bench.arm, 0.1)).as_bytes())
        .expect("program");
    drop(script);
    let values = |counter: i32| {
        let mut v = vec![Value::Int32(counter), Value::Int32(0), Value::Int32(0)];
        v.extend([Value::Double(0.0); 6]);
        v
    };
    let mut counter = 0i32;
    let mut sent_at = std::collections::VecDeque::new();
    let mut latencies_us = Vec::new();
    let (mut received, mut first_ts, mut last_ts) = (0u64, None, 0.0);
    let t = Instant::now();
    while t.elapsed().as_secs_f64() < secs {
        let v = c.receive_outputs().expect("outputs");
        let ts = v[0].as_f64().unwrap_or(0.0);
        let seen = v[8].as_i64().unwrap_or(0) as i32;
        received += 1;
        first_ts.get_or_insert(ts);
        last_ts = ts;
        while let Some(&(k, at)) = sent_at.front() {
            if k > seen {
                break;
            }
            if k == seen {
                latencies_us.push(Instant::now().duration_since(at).as_secs_f64() * 1e6);
            }
            sent_at.pop_front();
        }
        counter += 1;
        c.send_inputs(&values(counter)).expect("inputs");
        sent_at.push_back((counter, Instant::now()));
    }
    let span = last_ts - first_ts.unwrap_or(0.0);
    let expected = (span / 0.002).round() as u64 + 1;
    let lost = expected.saturating_sub(received);
    latencies_us.sort_by(f64::total_cmp);
    let q = |p: f64| {
        latencies_us
            .get(((latencies_us.len() as f64 - 1.0) * p) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "real-time twin at 500 Hz for {secs:.0} s: {received} output packages over {span:.1} s of controller time, {lost} lost ({:.1} per minute); command to state round trip: median {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        lost as f64 / (span / 60.0).max(1e-9),
        q(0.5),
        q(0.99),
        q(1.0)
    );
}

fn main() {
    let bench = BenchConfig::default_sim();
    let twin = UrTwin::start(&bench, &TwinOptions::default()).expect("twin");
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
    let realtime_secs = std::env::var("RTDE_REALTIME_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    real_time_500_hz(realtime_secs);
}
