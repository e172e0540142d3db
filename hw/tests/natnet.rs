//! The NatNet client against its twin on loopback (bitstreams 3.1 and 4.1), and the codec on
//! damaged bytes.

use std::time::Duration;

use fabco_hw::calibration::BaseFromMocap;
use fabco_hw::natnet::codec::{
    self, FrameOfData, RigidBodyData, Version, decode_frame, decode_model_definitions,
};
use fabco_hw::natnet::{NatNetClient, NatNetError, NatNetTwin, NatNetTwinOptions};
use fabco_hw::sim::{Participant, ParticipantConfig, SimTracker};
use fabco_hw::{BenchConfig, PoseTracker, TaskScene, TrackerFrame};
use glam::DQuat;
use proptest::prelude::*;
use rand::SeedableRng;

fn calibration() -> BaseFromMocap {
    BaseFromMocap {
        rotation_xyzw: DQuat::from_euler(glam::EulerRot::XYZ, 1.2, 0.0, 0.4).to_array(),
        translation_m: [-0.35, 0.8, 0.02],
    }
}

fn twin_and_bench(version: Version) -> (NatNetTwin, BenchConfig) {
    let mut bench = BenchConfig::default_sim();
    let twin = NatNetTwin::start(NatNetTwinOptions {
        command_port: 0,
        version,
        bodies: ["hand_interface".into(), "pipette_tip".into()],
        rate_hz: bench.mocap.rate_hz,
        base_from_mocap: calibration(),
        centre_in_base_m: bench.workspace.centre_in_base_m,
        multicast: None,
    })
    .expect("twin");
    let n = &mut bench.mocap.natnet;
    n.server = "127.0.0.1".into();
    n.command_port = twin.address().port();
    n.interface_body = "hand_interface".into();
    n.pipette_body = "pipette_tip".into();
    n.base_from_mocap = calibration();
    (twin, bench)
}

fn synthetic_take(bench: &BenchConfig) -> Vec<TrackerFrame> {
    let scene = TaskScene::new(bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    let person = Participant::new(ParticipantConfig::shipped().remove(2), bench);
    let start = scene.random_demonstration_start(&mut rng);
    let motion = person.demonstrate(&scene, &start, &mut rng);
    let mut tracker =
        SimTracker::new(&motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(5)).expect("tracker");
    let mut frames = Vec::new();
    while let Some(f) = tracker.next_frame().expect("frame") {
        frames.push(f);
    }
    frames
}

fn through_the_client(version: Version) {
    let (mut twin, bench) = twin_and_bench(version);
    let mut client = NatNetClient::connect(&bench).expect("connect");
    assert_eq!(client.version(), version);
    assert_eq!(client.body_ids(), [1, 2]);
    assert!(
        (client.rate_hz() - bench.mocap.rate_hz).abs() < 1e-3,
        "the frame rate is asked"
    );
    assert!(client.server_info().sender.name.starts_with("Motive"));
    let frames = synthetic_take(&bench);
    let expected_dropouts = frames.iter().filter(|f| f.interface.is_none()).count();
    assert!(
        expected_dropouts > 0,
        "the take should have dropouts for this test to mean something"
    );
    let sent = frames.clone();
    let streamer = std::thread::spawn(move || {
        for f in &sent {
            twin.send_frame(f).expect("send");
            std::thread::sleep(Duration::from_micros(200));
        }
        twin
    });
    let mut worst_m: f64 = 0.0;
    let mut worst_rad: f64 = 0.0;
    for want in &frames {
        let got = client.next_frame().expect("frame").expect("live");
        assert!(
            (got.time_secs - want.time_secs).abs() < 1e-12,
            "the timestamp crosses as f64"
        );
        for (g, w) in [(&got.interface, &want.interface), (&got.pipette, &want.pipette)] {
            match (g, w) {
                (Some(g), Some(w)) => {
                    worst_m = worst_m.max(g.distance_m(w));
                    worst_rad = worst_rad.max(g.rotation_to(w).length());
                }
                (None, None) => {}
                other => panic!("tracking state differs at t = {}: {other:?}", want.time_secs),
            }
        }
    }
    let _twin = streamer.join().expect("streamer");
    // Poses cross the wire as f32 in Motive's frame.
    assert!(worst_m < 2e-6 && worst_rad < 2e-6, "{worst_m} m, {worst_rad} rad");
    assert_eq!(client.status().interface_dropouts as usize, expected_dropouts);
    assert_eq!(client.status().frames as usize, frames.len());
}

#[test]
fn a_synthetic_demonstration_through_the_client_equals_the_tracker_bitstream_3_1() {
    through_the_client(Version::new(3, 1));
}

#[test]
fn a_synthetic_demonstration_through_the_client_equals_the_tracker_bitstream_4_1() {
    through_the_client(Version::new(4, 1));
}

#[test]
fn damaged_and_unknown_datagrams_are_skipped_and_a_missing_body_is_named() {
    let (mut twin, bench) = twin_and_bench(Version::new(4, 1));
    let mut client = NatNetClient::connect(&bench).expect("connect");
    let frame = TrackerFrame {
        time_secs: 1.25,
        interface: Some(fabco_hw::Pose::IDENTITY),
        pipette: None,
        gripper_opening_m: None,
    };
    let mut good = Vec::new();
    {
        // A valid frame's bytes, cut short.
        let data = FrameOfData {
            frame_number: 9,
            rigid_bodies: vec![RigidBodyData {
                id: 1,
                position_m: [0.1, 0.2, 0.3],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
                mean_error_m: 0.0,
                tracking_valid: true,
            }],
            timestamp_secs: 0.5,
        };
        good.extend(codec::encode_frame(&data, Version::new(4, 1)).expect("encode"));
    }
    let mut cut = good[..good.len() - 7].to_vec();
    let n = (cut.len() - 4) as u16;
    cut[2..4].copy_from_slice(&n.to_le_bytes());
    twin.send_raw(&codec::message(codec::id::MESSAGESTRING, b"hello\0").expect("msg"))
        .expect("send");
    twin.send_raw(&cut).expect("send");
    twin.send_frame(&frame).expect("send");
    let got = client.next_frame().expect("frame").expect("live");
    assert!((got.time_secs - 1.25).abs() < 1e-12);
    assert!(got.pipette.is_none(), "an untracked body is a dropout");
    assert!(got.interface.is_some());
    assert_eq!(client.status().skipped, 2, "the message string and the cut frame");

    let mut wrong = bench.clone();
    wrong.mocap.natnet.pipette_body = "pipette_typo".into();
    let e = NatNetClient::connect(&wrong).expect_err("no such body");
    assert!(
        e.to_string().contains("pipette_typo") && e.to_string().contains("hand_interface"),
        "{e}"
    );
    // The driver's own error type: the bench's `HwError` converts it only at the trait edge.
    assert!(matches!(e, NatNetError::Connection(_)), "{e:?}");
}

#[test]
fn unsupported_bitstreams_are_refused_by_name() {
    for v in [Version::new(2, 9), Version::new(4, 3), Version::new(5, 0)] {
        let e = decode_frame(&[0; 64], v).expect_err("refused");
        assert_eq!(e, NatNetError::UnsupportedVersion(v));
        assert!(e.to_string().contains("4.1"), "{e}");
    }
}

#[test]
fn a_truncated_frame_names_the_field() {
    for v in [Version::new(3, 1), Version::new(4, 0), Version::new(4, 1)] {
        let data = FrameOfData {
            frame_number: 3,
            rigid_bodies: vec![RigidBodyData {
                id: 2,
                position_m: [0.5, -0.2, 1.0],
                orientation_xyzw: [0.0, 0.6, 0.0, 0.8],
                mean_error_m: 0.001,
                tracking_valid: true,
            }],
            timestamp_secs: 12.5,
        };
        let bytes = codec::encode_frame(&data, v).expect("encode");
        let (_, payload) = codec::split(&bytes).expect("split");
        assert_eq!(decode_frame(payload, v).expect("decode"), data);
        for cut in 0..payload.len() {
            match decode_frame(&payload[..cut], v) {
                Err(NatNetError::Truncated { field, .. } | NatNetError::Malformed { field, .. }) => {
                    assert!(!field.is_empty());
                }
                other => panic!("{v}: cut at {cut} gave {other:?}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, .. ProptestConfig::default() })]

    /// Any bytes through every decoder, for 3.1, 4.0 and 4.1: an error or a value, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), v in 0usize..3) {
        let v = [Version::new(3, 1), Version::new(4, 0), Version::new(4, 1)][v];
        let _ = codec::split(&bytes);
        let _ = decode_frame(&bytes, v);
        let _ = decode_model_definitions(&bytes, v);
        let _ = codec::ServerInfo::decode(&bytes);
    }

    /// A valid frame with one byte changed: never a panic.
    #[test]
    fn damaged_frames_never_panic(flip in 0usize..200, xor in 1u8..=255, v in 0usize..3) {
        let v = [Version::new(3, 1), Version::new(4, 0), Version::new(4, 1)][v];
        let data = FrameOfData {
            frame_number: 3,
            rigid_bodies: vec![RigidBodyData { id: 2, position_m: [0.5, -0.2, 1.0], orientation_xyzw: [0.0, 0.6, 0.0, 0.8], mean_error_m: 0.001, tracking_valid: true }; 2],
            timestamp_secs: 12.5,
        };
        let bytes = codec::encode_frame(&data, v).expect("encode");
        let (_, payload) = codec::split(&bytes).expect("split");
        let mut p = payload.to_vec();
        let i = flip % p.len();
        p[i] ^= xor;
        let _ = decode_frame(&p, v);
    }
}

#[test]
fn frames_arrive_over_multicast_too() {
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .expect("probe")
        .local_addr()
        .expect("addr")
        .port();
    let group: std::net::SocketAddr = format!("239.255.42.99:{port}").parse().expect("group");
    let mut bench = BenchConfig::default_sim();
    let mut twin = NatNetTwin::start(NatNetTwinOptions {
        command_port: 0,
        version: Version::new(4, 1),
        bodies: ["interface".into(), "pipette".into()],
        rate_hz: 120.0,
        base_from_mocap: BaseFromMocap::IDENTITY,
        centre_in_base_m: bench.workspace.centre_in_base_m,
        multicast: Some(group),
    })
    .expect("twin");
    let n = &mut bench.mocap.natnet;
    n.command_port = twin.address().port();
    n.multicast = true;
    n.local_address = "127.0.0.1".into();
    let mut client = NatNetClient::connect(&bench).expect("connect");
    assert_eq!(client.server_info().multicast, Some(true));
    assert_eq!(client.server_info().data_port, Some(port));
    let frame = TrackerFrame {
        time_secs: 2.5,
        interface: Some(fabco_hw::Pose::IDENTITY),
        pipette: None,
        gripper_opening_m: None,
    };
    twin.send_frame(&frame).expect("send");
    let got = client.next_frame().expect("frame").expect("live");
    assert!((got.time_secs - 2.5).abs() < 1e-12);
    assert!(got.interface.is_some() && got.pipette.is_none());
}
