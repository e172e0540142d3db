//! DYNAMIXEL Protocol 2.0 against the packet examples of its documentation, and the
//! RH-P12-RN(A) driver against its twin over a pseudo-terminal.

use std::time::{Duration, Instant};

use fabco_hw::gripper::dynamixel::{self, Packet, crc16};
use fabco_hw::gripper::{Gripper, GripperConfig, GripperError, GripperTwin, RhP12Rn};
use proptest::prelude::*;

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("hex"))
        .collect()
}

#[test]
fn packets_match_the_documented_examples() {
    // The ROBOTIS e-manual's Protocol 2.0 examples (bytes as published).
    let ping = hex("FF FF FD 00 01 03 00 01 19 4E");
    assert_eq!(Packet::instruction(1, dynamixel::PING, vec![]).encode(), ping);
    let read = hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15");
    assert_eq!(dynamixel::read(1, 132, 4).encode(), read);
    let write = hex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89");
    assert_eq!(dynamixel::write(1, 116, &512i32.to_le_bytes()).encode(), write);
    let status = hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D");
    let (p, used) = dynamixel::decode(&status);
    assert_eq!(used, status.len());
    assert_eq!(p.expect("ok"), Some(Packet::status(1, 0, vec![0x06, 0x04, 0x26])));
    assert_eq!(crc16(&status[..status.len() - 2]), 0x5D65);
}

#[test]
fn stuffing_round_trips_and_damage_is_named() {
    let p = dynamixel::write(3, 600, &[0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFD]);
    let bytes = p.encode();
    assert_eq!(
        bytes
            .windows(4)
            .filter(|w| *w == [0xFF, 0xFF, 0xFD, 0xFD])
            .count(),
        2,
        "stuffed twice"
    );
    let (back, used) = dynamixel::decode(&bytes);
    assert_eq!((back.expect("ok"), used), (Some(p), bytes.len()));
    let mut bad = bytes.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0x55;
    let (e, used) = dynamixel::decode(&bad);
    assert!(e.expect_err("crc").to_string().contains("CRC"));
    assert_eq!(used, bad.len());
    // Noise before a packet is skipped; a partial packet waits for more.
    let mut noisy = vec![0x00, 0x13, 0xFF];
    noisy.extend_from_slice(&bytes);
    let (p2, used) = dynamixel::decode(&noisy);
    assert!(p2.expect("ok").is_some() && used == noisy.len());
    let (none, _) = dynamixel::decode(&bytes[..bytes.len() - 1]);
    assert_eq!(none.expect("ok"), None);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, .. ProptestConfig::default() })]
    /// Any bytes: a packet, a wait or an error, never a panic, and always progress or a wait.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..120)) {
        let mut rest = bytes.as_slice();
        for _ in 0..200 {
            let (r, used) = dynamixel::decode(rest);
            prop_assert!(used <= rest.len());
            if used == 0 && matches!(r, Ok(None)) {
                break;
            }
            rest = &rest[used..];
        }
    }
}

fn config(twin: &GripperTwin) -> GripperConfig {
    GripperConfig {
        port: twin.port().display().to_string(),
        timeout_secs: 0.5,
        ..GripperConfig::default()
    }
}

fn wait_for(g: &mut RhP12Rn, ticks: i32) {
    let t = Instant::now();
    loop {
        let p = g.present_position().expect("position");
        if p == ticks {
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "the fingers stopped at {p}, not {ticks}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_driver_opens_closes_and_reads_the_twin_and_refuses_goals_outside_the_bounds() {
    let twin = GripperTwin::start(1).expect("twin");
    let mut g = RhP12Rn::open(&config(&twin)).expect("open");
    assert_eq!(g.ping().expect("ping"), fabco_hw::gripper::twin::MODEL_NUMBER);
    // The EEPROM answers what a bus scan reads first.
    let who = g.identity().expect("identity");
    assert_eq!(who.model_number, 35_073);
    assert_eq!(who.id, 1);
    assert_eq!(who.firmware_version, fabco_hw::gripper::twin::FIRMWARE_VERSION);
    assert_eq!((who.baud_rate_code, who.operating_mode), (1, 5));
    assert_eq!(who.position_limits, (0, 1150));
    g.set_torque(true).expect("torque");
    g.set_closure(1.0).expect("close");
    wait_for(&mut g, 1150);
    assert!((g.closure().expect("closure") - 1.0).abs() < 1e-9);
    g.set_closure(0.0).expect("open");
    wait_for(&mut g, 0);
    g.set_goal_position(575).expect("half");
    wait_for(&mut g, 575);
    // Outside the bounds: refused, nothing sent (the twin's goal stays).
    let e = g.set_goal_position(1300).expect_err("refused");
    assert!(e.to_string().contains("outside [0, 1150]"), "{e}");
    assert!(g.set_closure(1.2).is_err() && g.set_closure(f64::NAN).is_err());
    assert_eq!(twin.goal_position(), 575);
    // Torque off: the goal changes, the fingers do not move.
    g.set_torque(false).expect("torque off");
    g.set_goal_position(0).expect("goal");
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(g.present_position().expect("position"), 575);
    // Another id does not answer: a clear timeout.
    let other = GripperConfig {
        id: 7,
        ..config(&twin)
    };
    drop(g);
    let e = RhP12Rn::open(&other).expect_err("no such id");
    assert!(e.to_string().contains("no status from id 7"), "{e}");
    // The driver's own error; the bench's HwError converts it at its edge.
    assert!(matches!(e, GripperError::NoStatus { id: 7, .. }), "{e:?}");
    assert!(matches!(
        fabco_hw::HwError::from(e),
        fabco_hw::HwError::Gripper(GripperError::NoStatus { id: 7, .. })
    ));
}
