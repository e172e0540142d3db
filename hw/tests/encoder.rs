//! The finger encoder's line protocol and its driver against the twin over a pty.

use fabco_hw::encoder::{EncoderConfig, EncoderReading, EncoderTwin, FingerEncoder, format_line, parse_line};

#[test]
fn lines_round_trip_and_damage_is_named() {
    let r = EncoderReading {
        seq: 41,
        device_time_secs: 12.345678,
        raw: 2048,
        opening_m: 0.0315,
    };
    let line = format_line(&r);
    assert!(
        line.starts_with("$FAB,41,12345678,2048,31500*") && line.ends_with("\r\n"),
        "{line}"
    );
    let back = parse_line(&line).expect("parse");
    assert_eq!((back.seq, back.raw), (41, 2048));
    assert!((back.opening_m - 0.0315).abs() < 1e-9 && (back.device_time_secs - 12.345678).abs() < 1e-9);
    let flipped = line.replace("2048", "2049");
    assert!(parse_line(&flipped).expect_err("checksum").contains("checksum"));
    assert!(parse_line("FAB,1,2,3,4*00").expect_err("no $").contains('$'));
    assert!(parse_line("$FAB,1,2,3*6C").is_err());
    let body = "FAB,1,2,5000,4";
    let cs = fabco_hw::encoder::checksum(body);
    assert!(
        parse_line(&format!("${body}*{cs:02X}"))
            .expect_err("range")
            .contains("outside 0-4095")
    );
}

#[test]
fn the_driver_reads_the_twin_skips_damage_and_counts_losses() {
    let mut twin = EncoderTwin::start().expect("twin");
    let mut enc = FingerEncoder::open(&EncoderConfig {
        port: twin.port().display().to_string(),
        ..EncoderConfig::default()
    })
    .expect("open");
    let readings: Vec<EncoderReading> = (0..20u32)
        .filter(|k| *k != 7)
        .map(|k| EncoderReading {
            seq: k,
            device_time_secs: f64::from(k) * 0.005,
            raw: 1000 + k as u16,
            opening_m: 0.002 * f64::from(k),
        })
        .collect();
    for (i, r) in readings.iter().enumerate() {
        if i == 3 {
            twin.send_raw(b"$FAB,99,0,0,0*00\r\n").expect("damaged");
            twin.send_raw(b"garbage without end").expect("noise");
            twin.send_raw(b"\n").expect("end");
        }
        twin.send(r).expect("send");
    }
    for r in &readings {
        let got = enc.next_reading().expect("reading");
        assert_eq!(got.seq, r.seq);
        assert!((got.opening_m - r.opening_m).abs() < 1e-9);
    }
    let s = enc.stats();
    assert_eq!(s.lines, 19);
    assert_eq!(s.rejected, 2, "the bad checksum and the garbage line");
    assert_eq!(s.lost, 1, "seq 7 never came");
    let e = enc.next_reading().expect_err("silence");
    assert!(e.to_string().contains("no valid encoder line"), "{e}");
}
