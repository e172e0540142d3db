//! The RTDE codec: byte layout from the protocol's definition, round trips, and decoding that
//! names what is wrong and never panics on any bytes.

use fabco_hw::ur::rtde::codec::{recipe_from_reply, split_frame};
use fabco_hw::ur::rtde::{
    ClientPacket, ControllerVersion, MessageLevel, Recipe, RtdeError, ServerPacket, TextMessage, Value,
    VarType,
};
use proptest::prelude::*;

fn roundtrip_client(p: &ClientPacket) -> ClientPacket {
    let bytes = p.encode().expect("encode");
    let (frame, used) = split_frame(&bytes).expect("frame").expect("whole");
    assert_eq!(used, bytes.len());
    ClientPacket::decode(&frame).expect("decode")
}

fn roundtrip_server(p: &ServerPacket) -> ServerPacket {
    let bytes = p.encode().expect("encode");
    let (frame, used) = split_frame(&bytes).expect("frame").expect("whole");
    assert_eq!(used, bytes.len());
    ServerPacket::decode(&frame).expect("decode")
}

#[test]
fn request_protocol_version_has_the_documented_bytes() {
    // Size 5 (header included), type 'V' (86), version 2, all big-endian.
    let bytes = ClientPacket::RequestProtocolVersion(2).encode().expect("encode");
    assert_eq!(bytes, vec![0x00, 0x05, 0x56, 0x00, 0x02]);
    // Setup outputs: size, 'O', the frequency as a big-endian double, the names.
    let bytes = ClientPacket::SetupOutputs {
        frequency_hz: 125.0,
        variables: vec!["timestamp".into(), "actual_q".into()],
    }
    .encode()
    .expect("encode");
    assert_eq!(&bytes[..3], &[0x00, (3 + 8 + 18) as u8, b'O']);
    assert_eq!(&bytes[3..11], &125.0_f64.to_be_bytes());
    assert_eq!(&bytes[11..], b"timestamp,actual_q");
}

#[test]
fn every_packet_round_trips() {
    let text = TextMessage {
        message: "hello".into(),
        source: "test".into(),
        level: MessageLevel::Warning,
    };
    for p in [
        ClientPacket::RequestProtocolVersion(2),
        ClientPacket::GetUrControlVersion,
        ClientPacket::SetupOutputs {
            frequency_hz: 500.0,
            variables: vec!["timestamp".into(), "actual_TCP_pose".into()],
        },
        ClientPacket::SetupInputs {
            variables: vec!["input_int_register_24".into()],
        },
        ClientPacket::Start,
        ClientPacket::Pause,
        ClientPacket::Data {
            recipe_id: 2,
            payload: vec![1, 2, 3, 4],
        },
        ClientPacket::Text(text.clone()),
    ] {
        assert_eq!(roundtrip_client(&p), p);
    }
    for p in [
        ServerPacket::ProtocolVersionAccepted(true),
        ServerPacket::UrControlVersion(ControllerVersion {
            major: 5,
            minor: 15,
            bugfix: 2,
            build: 1234,
        }),
        ServerPacket::SetupOutputs {
            recipe_id: 1,
            types: vec!["DOUBLE".into(), "VECTOR6D".into()],
        },
        ServerPacket::SetupInputs {
            recipe_id: 2,
            types: vec!["INT32".into()],
        },
        ServerPacket::StartAccepted(false),
        ServerPacket::PauseAccepted(true),
        ServerPacket::Data {
            recipe_id: 1,
            payload: vec![9; 56],
        },
        ServerPacket::Text(text),
    ] {
        assert_eq!(roundtrip_server(&p), p);
    }
}

#[test]
fn recipes_encode_values_and_name_what_is_wrong() {
    let vars = vec![
        "timestamp".to_owned(),
        "actual_TCP_pose".to_owned(),
        "robot_mode".to_owned(),
    ];
    let types = vec!["DOUBLE".to_owned(), "VECTOR6D".to_owned(), "INT32".to_owned()];
    let recipe = recipe_from_reply(1, &vars, &types).expect("recipe");
    let values = vec![
        Value::Double(1.5),
        Value::Vector6d([0.1, 0.2, 0.3, 0.0, 3.1, 0.0]),
        Value::Int32(7),
    ];
    let payload = recipe.encode_values(&values).expect("encode");
    assert_eq!(payload.len(), 8 + 48 + 4);
    assert_eq!(recipe.decode_values(&payload).expect("decode"), values);
    // Truncated inside the pose: the error names the variable.
    match recipe.decode_values(&payload[..20]) {
        Err(RtdeError::TruncatedVariable { variable, .. }) => assert_eq!(variable, "actual_TCP_pose"),
        other => panic!("expected a truncation in actual_TCP_pose, got {other:?}"),
    }
    // A trailing byte is malformed, not ignored.
    let mut long = payload.clone();
    long.push(0);
    assert!(matches!(
        recipe.decode_values(&long),
        Err(RtdeError::Malformed { .. })
    ));
    // A value of the wrong type is refused before anything is sent.
    assert!(matches!(
        recipe.encode_values(&[Value::Int32(1), values[1], values[2]]),
        Err(RtdeError::ValueMismatch(_))
    ));
    // The controller's NOT_FOUND names the variable.
    let refused = recipe_from_reply(1, &vars, &["DOUBLE".into(), "NOT_FOUND".into(), "INT32".into()]);
    match refused {
        Err(RtdeError::RecipeRefused { variable, reason }) => {
            assert_eq!(variable, "actual_TCP_pose");
            assert_eq!(reason, "NOT_FOUND");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let _ = Recipe::new(3, vec![("x".into(), VarType::Bool)]);
}

#[test]
fn malformed_headers_and_fields_are_named() {
    // Declared size below the header.
    assert!(matches!(
        split_frame(&[0x00, 0x02, b'V']),
        Err(RtdeError::Malformed {
            field: "packet size",
            ..
        })
    ));
    // Unknown type byte.
    assert!(matches!(
        split_frame(&[0x00, 0x03, b'Z']),
        Err(RtdeError::UnknownPacketType(b'Z'))
    ));
    // Not enough bytes yet: not an error, a wait.
    assert!(matches!(split_frame(&[0x00, 0x09, b'v', 0, 0]), Ok(None)));
    // A controller version with 12 of its 16 bytes.
    let mut v = vec![0x00, 3 + 12, b'v'];
    v.extend([0u8; 12]);
    let (frame, _) = split_frame(&v).expect("frame").expect("whole");
    match ServerPacket::decode(&frame) {
        Err(RtdeError::Truncated { field, .. }) => assert_eq!(field, "controller version"),
        other => panic!("expected truncation, got {other:?}"),
    }
    // A frequency that is not a frequency.
    let bad = ClientPacket::SetupOutputs {
        frequency_hz: f64::NAN,
        variables: vec!["timestamp".into()],
    }
    .encode()
    .expect("encode");
    let (frame, _) = split_frame(&bad).expect("frame").expect("whole");
    assert!(matches!(
        ClientPacket::decode(&frame),
        Err(RtdeError::Malformed {
            field: "output frequency",
            ..
        })
    ));
}

fn decode_all(bytes: &[u8]) {
    let mut rest = bytes;
    while let Ok(Some((frame, used))) = split_frame(rest) {
        let _ = ClientPacket::decode(&frame);
        let _ = ServerPacket::decode(&frame);
        rest = &rest[used..];
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, .. ProptestConfig::default() })]

    /// Any bytes: decoding returns an error or a packet, never panics.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        decode_all(&bytes);
    }

    /// Valid packets with one byte changed or cut short: never a panic, and a cut packet is
    /// never taken whole.
    #[test]
    fn damaged_packets_never_panic(cut in 0usize..80, flip in 0usize..80, xor in 1u8..=255) {
        let recipe = recipe_from_reply(
            1,
            &["timestamp".to_owned(), "actual_TCP_pose".to_owned(), "runtime_state".to_owned()],
            &["DOUBLE".to_owned(), "VECTOR6D".to_owned(), "UINT32".to_owned()],
        ).expect("recipe");
        let payload = recipe
            .encode_values(&[Value::Double(2.0), Value::Vector6d([0.5; 6]), Value::Uint32(2)])
            .expect("encode");
        let mut bytes = ServerPacket::Data { recipe_id: 1, payload }.encode().expect("encode");
        let len = bytes.len();
        let i = flip % len;
        bytes[i] ^= xor;
        decode_all(&bytes);
        if let Ok(Some((frame, _))) = split_frame(&bytes)
            && let Ok(ServerPacket::Data { payload, .. }) = ServerPacket::decode(&frame)
        {
            let _ = recipe.decode_values(&payload);
        }
        let original = ServerPacket::Data {
            recipe_id: 1,
            payload: recipe.encode_values(&[Value::Double(2.0), Value::Vector6d([0.5; 6]), Value::Uint32(2)]).expect("encode"),
        }.encode().expect("encode");
        let cut = cut % original.len();
        prop_assert!(matches!(split_frame(&original[..cut]), Ok(None)));
    }
}

#[test]
fn a_trailing_comma_in_a_recipe_is_skipped_as_the_controller_skips_it() {
    // ur_rtde's receive interface sends its output names with a trailing comma.
    let mut payload = 125.0f64.to_be_bytes().to_vec();
    payload.extend_from_slice(b"timestamp,actual_TCP_pose,actual_q,");
    let bytes =
        fabco_hw::ur::rtde::codec::frame(fabco_hw::ur::rtde::codec::PacketType::SetupOutputs, &payload)
            .expect("frame");
    let (frame, _) = split_frame(&bytes).expect("frame").expect("whole");
    match ClientPacket::decode(&frame).expect("decode") {
        ClientPacket::SetupOutputs { variables, .. } => {
            assert_eq!(variables, ["timestamp", "actual_TCP_pose", "actual_q"]);
        }
        other => panic!("{other:?}"),
    }
    let bytes = fabco_hw::ur::rtde::codec::frame(
        fabco_hw::ur::rtde::codec::PacketType::SetupInputs,
        b"input_int_register_24,,",
    )
    .expect("frame");
    let (frame, _) = split_frame(&bytes).expect("frame").expect("whole");
    assert_eq!(
        ClientPacket::decode(&frame).expect("decode"),
        ClientPacket::SetupInputs {
            variables: vec!["input_int_register_24".into()]
        }
    );
}
