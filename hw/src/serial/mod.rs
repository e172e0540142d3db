//! Serial lines on Linux through termios (raw mode, a baud rate, a read timeout), and
//! pseudo-terminals for the twins: a twin holds the master side and hands the driver the
//! slave's path, which the driver opens like any `/dev/ttyUSB*`.
//!
//! Why not a serial crate: `serialport` pulls libudev (C) by default for port discovery we do
//! not need; `serial2` would be one more crate; rustix, already in the dependency tree, gives
//! the termios calls and `openpt` with a safe API.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::{AsFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::Duration;

use rustix::termios::{self, OptionalActions, SpecialCodeIndex};
use thiserror::Error;

/// A serial line or pseudo-terminal failed: opening, configuring, reading or writing it. The
/// gripper's and the encoder's errors carry it; `crate::HwError` converts it at the bench's edge.
#[derive(Debug, Error, PartialEq)]
#[error("serial line {line}: {reason}")]
pub struct SerialError {
    /// The line (its device path) or the step that failed (`openpt`, `pty read`, ...).
    pub line: String,
    /// What the operating system said.
    pub reason: String,
}

/// Result of the serial layer.
pub type SerialResult<T> = Result<T, SerialError>;

fn err(line: &str, e: impl std::fmt::Display) -> SerialError {
    SerialError {
        line: line.to_owned(),
        reason: e.to_string(),
    }
}

/// Raw mode at `baud`, reads returning after `timeout` (0.1 s resolution, at most 25.5 s).
fn configure(fd: impl AsFd, baud: u32, timeout: Duration, what: &str) -> SerialResult<()> {
    let mut t = termios::tcgetattr(&fd).map_err(|e| err(what, e))?;
    t.make_raw();
    t.set_speed(baud)
        .map_err(|e| err(&format!("{what}: baud {baud}"), e))?;
    t.special_codes[SpecialCodeIndex::VMIN] = 0;
    t.special_codes[SpecialCodeIndex::VTIME] = (timeout.as_millis() / 100).clamp(1, 255) as u8;
    termios::tcsetattr(&fd, OptionalActions::Now, &t).map_err(|e| err(what, e))
}

/// An open serial line.
#[derive(Debug)]
pub struct SerialLine {
    file: File,
    path: PathBuf,
}

impl SerialLine {
    /// Open `path` (a tty) in raw mode.
    pub fn open(path: &Path, baud: u32, timeout: Duration) -> SerialResult<Self> {
        let what = path.display().to_string();
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| err(&what, e))?;
        configure(&file, baud, timeout, &what)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write all of `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) -> SerialResult<()> {
        self.file
            .write_all(bytes)
            .map_err(|e| err(&self.path.display().to_string(), e))
    }

    /// Read what arrives within the timeout (0 bytes: nothing came).
    pub fn read_some(&mut self, buf: &mut [u8]) -> SerialResult<usize> {
        match self.file.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(0),
            Err(e) => Err(err(&self.path.display().to_string(), e)),
        }
    }

    /// Drop what is waiting to be read.
    pub fn flush_input(&mut self) -> SerialResult<()> {
        termios::tcflush(&self.file, termios::QueueSelector::IFlush).map_err(|e| err("flushing", e))
    }
}

/// The master side of a pseudo-terminal; the slave's path is what a driver opens.
#[derive(Debug)]
pub struct PtyMaster {
    file: File,
    slave: PathBuf,
}

impl PtyMaster {
    /// A new pseudo-terminal in raw mode.
    pub fn open() -> SerialResult<Self> {
        use rustix::pty::{OpenptFlags, grantpt, openpt, ptsname, unlockpt};
        let fd: OwnedFd = openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY).map_err(|e| err("openpt", e))?;
        grantpt(&fd).map_err(|e| err("grantpt", e))?;
        unlockpt(&fd).map_err(|e| err("unlockpt", e))?;
        let name = ptsname(&fd, Vec::new()).map_err(|e| err("ptsname", e))?;
        let slave = PathBuf::from(name.to_string_lossy().into_owned());
        configure(&fd, 115_200, Duration::from_millis(100), "pty master")?;
        Ok(Self {
            file: File::from(fd),
            slave,
        })
    }

    /// The path a driver opens.
    pub fn slave_path(&self) -> &Path {
        &self.slave
    }

    /// Write all of `bytes` to the driver.
    pub fn write_all(&mut self, bytes: &[u8]) -> SerialResult<()> {
        self.file.write_all(bytes).map_err(|e| err("pty write", e))
    }

    /// Read what the driver sent within 0.1 s.
    pub fn read_some(&mut self, buf: &mut [u8]) -> SerialResult<usize> {
        match self.file.read(buf) {
            Ok(n) => Ok(n),
            // No slave open yet (EIO on Linux) reads as nothing.
            Err(e) if matches!(e.raw_os_error(), Some(5)) || e.kind() == std::io::ErrorKind::Interrupted => {
                std::thread::sleep(Duration::from_millis(5));
                Ok(0)
            }
            Err(e) => Err(err("pty read", e)),
        }
    }
}
