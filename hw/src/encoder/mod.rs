//! The hand-held interface's finger encoder over its own serial line protocol, and a twin on a
//! pseudo-terminal.
//!
//! Wiring assumed (the interface of the paper reads its finger opening with an encoder): an
//! absolute magnetic angle sensor on the finger lever's pivot (e.g. an AS5600, 12 bits), read
//! by a small microcontroller in the handle that enumerates as a USB CDC serial port (no level
//! shifting on the host side), 115200 baud 8N1, and converts the angle to the opening between
//! the fingertips with its own two-point calibration (fully open, fingertips touching).
//!
//! The line protocol (device → host only, one line every 5 ms):
//!
//! ```text
//! $FAB,<seq>,<device_time_us>,<raw>,<opening_um>*<CS>\r\n
//! ```
//!
//! `seq`: a u32 counter (gaps are lost lines); `device_time_us`: the device's clock, µs (u64);
//! `raw`: the sensor's reading (0-4095); `opening_um`: the opening in micrometres (i32, may be
//! slightly negative near closed); `CS`: two hex digits, the XOR of every byte between `$` and
//! `*`. A line that fails its checksum or its fields is counted and skipped, never used.

mod twin;

use std::path::Path;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

pub use twin::EncoderTwin;

use crate::serial::SerialLine;

/// What can go wrong with the finger encoder; the driver returns it, `crate::HwError` converts
/// it (`#[from]`) at the bench's edge.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EncoderError {
    /// Its serial line (or the twin's pseudo-terminal) failed.
    #[error(transparent)]
    Serial(#[from] crate::serial::SerialError),
    /// Nothing parsable came within the timeout.
    #[error(
        "no valid encoder line for {timeout_secs:.1} s on {port}{}",
        .last_skipped.as_ref().map_or(String::new(), |e| format!(" (last skipped: {e})"))
    )]
    NoValidLine {
        /// The read timeout, seconds.
        timeout_secs: f64,
        /// The serial device.
        port: String,
        /// Why the last line that came was skipped (none when no line came).
        last_skipped: Option<String>,
    },
}

/// Result of the encoder driver.
pub type EncoderResult<T> = Result<T, EncoderError>;

/// One reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderReading {
    /// The device's counter.
    pub seq: u32,
    /// The device's clock, seconds.
    pub device_time_secs: f64,
    /// Raw sensor value.
    pub raw: u16,
    /// Opening between the fingertips, metres.
    pub opening_m: f64,
}

/// The XOR checksum of a line's body.
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

/// A reading as a protocol line.
pub fn format_line(r: &EncoderReading) -> String {
    let body = format!(
        "FAB,{},{},{},{}",
        r.seq,
        (r.device_time_secs * 1e6).round() as u64,
        r.raw,
        (r.opening_m * 1e6).round() as i64
    );
    format!("${body}*{:02X}\r\n", checksum(&body))
}

/// Parse one line (without its line ending); the error says what was wrong.
pub fn parse_line(line: &str) -> Result<EncoderReading, String> {
    let line = line.trim_end_matches(['\r', '\n']);
    let body_cs = line.strip_prefix('$').ok_or("no leading `$`")?;
    let (body, cs) = body_cs.split_once('*').ok_or("no `*` before the checksum")?;
    let cs = u8::from_str_radix(cs, 16).map_err(|_| format!("checksum `{cs}` is not two hex digits"))?;
    if checksum(body) != cs {
        return Err(format!(
            "checksum {cs:02X} does not match the line ({:02X})",
            checksum(body)
        ));
    }
    let f: Vec<&str> = body.split(',').collect();
    let [tag, seq, time_us, raw, opening_um] = f.as_slice() else {
        return Err(format!("{} fields, expected 5", f.len()));
    };
    if *tag != "FAB" {
        return Err(format!("tag `{tag}`, expected FAB"));
    }
    let num = |what: &str, s: &str| -> Result<i64, String> {
        s.parse::<i64>()
            .map_err(|_| format!("{what} `{s}` is not a number"))
    };
    let raw = num("raw", raw)?;
    if !(0..=4095).contains(&raw) {
        return Err(format!("raw {raw} is outside 0-4095"));
    }
    let seq = u32::try_from(num("seq", seq)?).map_err(|_| "seq is not a u32".to_owned())?;
    let time_us = num("device time", time_us)?;
    if time_us < 0 {
        return Err("negative device time".into());
    }
    Ok(EncoderReading {
        seq,
        device_time_secs: time_us as f64 * 1e-6,
        raw: raw as u16,
        opening_m: num("opening", opening_um)? as f64 * 1e-6,
    })
}

/// `[encoder]` of the bench TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EncoderConfig {
    /// Connected on this bench (false on the simulated bench).
    pub enabled: bool,
    /// Serial device of the interface (or the twin's pseudo-terminal).
    pub port: String,
    /// Baud rate.
    pub baud: u32,
    /// No valid line for this long is an error, seconds.
    pub timeout_secs: f64,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            port: "/dev/ttyACM0".into(),
            baud: 115_200,
            timeout_secs: 0.5,
        }
    }
}

/// Counts of what the line carried.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EncoderStats {
    /// Lines used.
    pub lines: u64,
    /// Lines skipped (checksum, fields).
    pub rejected: u64,
    /// Lines lost (gaps in `seq`).
    pub lost: u64,
}

/// The encoder driver.
#[derive(Debug)]
pub struct FingerEncoder {
    line: SerialLine,
    timeout: Duration,
    pending: Vec<u8>,
    last_seq: Option<u32>,
    stats: EncoderStats,
    last_error: Option<String>,
}

impl FingerEncoder {
    /// Open the serial line.
    pub fn open(cfg: &EncoderConfig) -> EncoderResult<Self> {
        let timeout = Duration::from_secs_f64(cfg.timeout_secs.max(0.1));
        let line = SerialLine::open(Path::new(&cfg.port), cfg.baud, Duration::from_millis(100))?;
        Ok(Self {
            line,
            timeout,
            pending: Vec::new(),
            last_seq: None,
            stats: EncoderStats::default(),
            last_error: None,
        })
    }

    /// What the line carried so far.
    pub fn stats(&self) -> EncoderStats {
        self.stats
    }

    /// Why the last skipped line was skipped.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// The next valid reading (skipping damaged lines).
    pub fn next_reading(&mut self) -> EncoderResult<EncoderReading> {
        let deadline = Instant::now() + self.timeout;
        let mut buf = [0u8; 512];
        loop {
            while let Some(end) = self.pending.iter().position(|&b| b == b'\n') {
                let raw: Vec<u8> = self.pending.drain(..=end).collect();
                let text = String::from_utf8_lossy(&raw);
                match parse_line(&text) {
                    Ok(r) => {
                        if let Some(last) = self.last_seq {
                            self.stats.lost += u64::from(r.seq.wrapping_sub(last).saturating_sub(1));
                        }
                        self.last_seq = Some(r.seq);
                        self.stats.lines += 1;
                        return Ok(r);
                    }
                    Err(e) => {
                        self.stats.rejected += 1;
                        self.last_error = Some(e);
                    }
                }
            }
            if self.pending.len() > 4096 {
                // No line end in 4 kB: not this protocol.
                self.pending.clear();
                self.stats.rejected += 1;
            }
            if Instant::now() > deadline {
                return Err(EncoderError::NoValidLine {
                    timeout_secs: self.timeout.as_secs_f64(),
                    port: self.line.path().display().to_string(),
                    last_skipped: self.last_error.clone(),
                });
            }
            let n = self.line.read_some(&mut buf)?;
            self.pending.extend_from_slice(&buf[..n]);
        }
    }
}
