//! A twin of the interface's encoder on a pseudo-terminal: it writes the lines it is given.

use crate::error::HwResult;
use crate::serial::PtyMaster;

use super::{EncoderReading, format_line};

/// The twin.
#[derive(Debug)]
pub struct EncoderTwin {
    pty: PtyMaster,
}

impl EncoderTwin {
    /// A new twin.
    pub fn start() -> HwResult<Self> {
        Ok(Self {
            pty: PtyMaster::open()?,
        })
    }

    /// The path the driver opens.
    pub fn port(&self) -> &std::path::Path {
        self.pty.slave_path()
    }

    /// Send one reading as its protocol line.
    pub fn send(&mut self, r: &EncoderReading) -> HwResult<()> {
        self.pty.write_all(format_line(r).as_bytes())
    }

    /// Send raw bytes (damaged lines, noise).
    pub fn send_raw(&mut self, bytes: &[u8]) -> HwResult<()> {
        self.pty.write_all(bytes)
    }
}
