//! A twin of the interface's encoder on a pseudo-terminal: it writes the lines it is given.

use crate::serial::PtyMaster;

use super::{EncoderReading, EncoderResult, format_line};

/// The twin.
#[derive(Debug)]
pub struct EncoderTwin {
    pty: PtyMaster,
}

impl EncoderTwin {
    /// A new twin.
    pub fn start() -> EncoderResult<Self> {
        Ok(Self {
            pty: PtyMaster::open()?,
        })
    }

    /// The path the driver opens.
    pub fn port(&self) -> &std::path::Path {
        self.pty.slave_path()
    }

    /// Send one reading as its protocol line.
    pub fn send(&mut self, r: &EncoderReading) -> EncoderResult<()> {
        Ok(self.pty.write_all(format_line(r).as_bytes())?)
    }

    /// Send raw bytes (damaged lines, noise).
    pub fn send_raw(&mut self, bytes: &[u8]) -> EncoderResult<()> {
        Ok(self.pty.write_all(bytes)?)
    }
}
