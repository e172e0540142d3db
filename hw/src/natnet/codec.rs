//! NatNet packets as bytes (little-endian): the header, the sender / server-info block,
//! connect, model definitions (rigid bodies named to ids) and frames of data for bitstream
//! versions 3.0-4.x. Pure functions; decoding never panics and names the field that was wrong.
//!
//! Layout facts (from the NatNet SDK's samples and headers, versions 3.1 and 4.0-4.3): a frame
//! is the frame number, then marker sets, legacy markers, rigid bodies (id, position, `qx qy qz
//! qw`, mean marker error, params with bit 0 = tracking valid), skeletons, (4.1+) assets,
//! labeled markers, force plates and devices, then the timing suffix. From 4.1 on every section
//! count is followed by the section's size in bytes, and every model description by its size.

use thiserror::Error;

/// Message ids.
pub mod id {
    /// A client asks to connect.
    pub const CONNECT: u16 = 0;
    /// The server's answer: who it is.
    pub const SERVERINFO: u16 = 1;
    /// A string command.
    pub const REQUEST: u16 = 2;
    /// Its answer.
    pub const RESPONSE: u16 = 3;
    /// Ask for the model definitions.
    pub const REQUEST_MODELDEF: u16 = 4;
    /// The model definitions.
    pub const MODELDEF: u16 = 5;
    /// Ask for one frame.
    pub const REQUEST_FRAMEOFDATA: u16 = 6;
    /// A frame of data.
    pub const FRAMEOFDATA: u16 = 7;
    /// A message string.
    pub const MESSAGESTRING: u16 = 8;
    /// A client leaves.
    pub const DISCONNECT: u16 = 9;
    /// Unicast keep-alive.
    pub const KEEPALIVE: u16 = 10;
    /// The server did not understand.
    pub const UNRECOGNIZED_REQUEST: u16 = 100;
}

/// Bytes of the header.
pub const HEADER_BYTES: usize = 4;
/// Bytes of the sender block (name, application version, NatNet version).
pub const SENDER_BYTES: usize = 264;

/// What is wrong with NatNet bytes.
#[derive(Debug, Error, PartialEq)]
pub enum NatNetError {
    /// A value of the bench TOML's section for this driver is out of its range.
    #[error("invalid configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Dotted path of the field.
        field: String,
        /// Why the value is refused.
        reason: String,
    },
    /// A field needed more bytes than the packet had.
    #[error("NatNet packet truncated in `{field}`: needed {needed} byte(s), {available} left")]
    Truncated {
        /// The field.
        field: &'static str,
        /// Bytes needed.
        needed: usize,
        /// Bytes left.
        available: usize,
    },
    /// A field's value is impossible.
    #[error("malformed NatNet `{field}`: {reason}")]
    Malformed {
        /// The field.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// A bitstream version this codec does not read.
    #[error(
        "NatNet bitstream {0} is not supported (3.0-4.x are): set Motive's streaming bitstream version to 4.1 or 3.1"
    )]
    UnsupportedVersion(Version),
    /// The sockets to Motive, or Motive's answers: resolving, binding, joining the multicast
    /// group, no answer, a refused request, a rigid body it does not stream.
    #[error("NatNet connection to Motive: {0}")]
    Connection(String),
    /// The NatNet twin could not start or send.
    #[error("NatNet twin: {0}")]
    Twin(String),
    /// A message of another kind than expected.
    #[error("expected NatNet message {expected}, got {got}")]
    UnexpectedMessage {
        /// The id expected.
        expected: u16,
        /// The id received.
        got: u16,
    },
}

/// Result alias.
pub type NatNetResult<T> = Result<T, NatNetError>;

/// A version `major.minor.build.revision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Version(pub [u8; 4]);

impl Version {
    /// `major.minor.0.0`.
    pub fn new(major: u8, minor: u8) -> Self {
        Self([major, minor, 0, 0])
    }

    pub(crate) fn at_least(self, major: u8, minor: u8) -> bool {
        (self.0[0], self.0[1]) >= (major, minor)
    }

    /// Whether frames and descriptions carry section sizes (4.1 and later).
    pub fn has_sizes(self) -> bool {
        self.at_least(4, 1)
    }

    /// Refuse what this codec does not read: before 3.0, and after 4.2 (layouts not checked
    /// against the SDK here).
    pub fn check(self) -> NatNetResult<()> {
        if self.at_least(3, 0) && !self.at_least(4, 3) {
            Ok(())
        } else {
            Err(NatNetError::UnsupportedVersion(self))
        }
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}.{}.{}", self.0[0], self.0[1], self.0[2], self.0[3])
    }
}

/// A little-endian field reader that names what it reads.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    pub(crate) fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    pub(crate) fn take(&mut self, n: usize, field: &'static str) -> NatNetResult<&'a [u8]> {
        if self.left() < n {
            return Err(NatNetError::Truncated {
                field,
                needed: n,
                available: self.left(),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    pub(crate) fn array<const N: usize>(&mut self, field: &'static str) -> NatNetResult<[u8; N]> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, field)?);
        Ok(a)
    }

    pub(crate) fn u8(&mut self, field: &'static str) -> NatNetResult<u8> {
        Ok(self.take(1, field)?[0])
    }

    pub(crate) fn u16(&mut self, field: &'static str) -> NatNetResult<u16> {
        Ok(u16::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn i16(&mut self, field: &'static str) -> NatNetResult<i16> {
        Ok(i16::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn i32(&mut self, field: &'static str) -> NatNetResult<i32> {
        Ok(i32::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn u32(&mut self, field: &'static str) -> NatNetResult<u32> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn u64(&mut self, field: &'static str) -> NatNetResult<u64> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn f32(&mut self, field: &'static str) -> NatNetResult<f32> {
        Ok(f32::from_le_bytes(self.array(field)?))
    }

    pub(crate) fn f64(&mut self, field: &'static str) -> NatNetResult<f64> {
        Ok(f64::from_le_bytes(self.array(field)?))
    }

    /// A count that must be plausible for the bytes left (each item at least `item_bytes`).
    pub(crate) fn count(&mut self, field: &'static str, item_bytes: usize) -> NatNetResult<usize> {
        let n = self.i32(field)?;
        let n = usize::try_from(n).map_err(|_| NatNetError::Malformed {
            field,
            reason: format!("negative count {n}"),
        })?;
        if n.saturating_mul(item_bytes) > self.left() {
            return Err(NatNetError::Malformed {
                field,
                reason: format!("{n} items cannot fit in the {} bytes left", self.left()),
            });
        }
        Ok(n)
    }

    /// A NUL-terminated string.
    pub(crate) fn cstr(&mut self, field: &'static str) -> NatNetResult<String> {
        let rest = &self.bytes[self.at..];
        let end = rest.iter().position(|&b| b == 0).ok_or(NatNetError::Truncated {
            field,
            needed: rest.len() + 1,
            available: rest.len(),
        })?;
        let s = String::from_utf8_lossy(&rest[..end]).into_owned();
        self.at += end + 1;
        Ok(s)
    }

    /// The section size of 4.1+ (absent before).
    pub(crate) fn section_size(&mut self, v: Version, field: &'static str) -> NatNetResult<Option<usize>> {
        if !v.has_sizes() {
            return Ok(None);
        }
        let n = self.count(field, 1)?;
        Ok(Some(n))
    }

    pub(crate) fn skip(&mut self, n: usize, field: &'static str) -> NatNetResult<()> {
        self.take(n, field).map(|_| ())
    }
}

/// Split a datagram into its message id and payload.
pub fn split(datagram: &[u8]) -> NatNetResult<(u16, &[u8])> {
    let mut r = Reader::new(datagram);
    let id = r.u16("message id")?;
    let n = r.u16("payload size")? as usize;
    let payload = r.take(n, "payload")?;
    Ok((id, payload))
}

/// A datagram: header and payload.
pub fn message(id: u16, payload: &[u8]) -> NatNetResult<Vec<u8>> {
    let n = u16::try_from(payload.len()).map_err(|_| NatNetError::Malformed {
        field: "payload size",
        reason: format!("{} bytes do not fit a u16", payload.len()),
    })?;
    let mut out = Vec::with_capacity(HEADER_BYTES + payload.len());
    out.extend_from_slice(&id.to_le_bytes());
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(payload);
    Ok(out)
}

/// Who sends: name (256 bytes, NUL-padded), application version, NatNet version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sender {
    /// Application name.
    pub name: String,
    /// Application version.
    pub app_version: Version,
    /// NatNet (bitstream) version.
    pub natnet_version: Version,
}

impl Sender {
    fn encode(&self, out: &mut Vec<u8>) {
        let mut name = [0u8; 256];
        let bytes = self.name.as_bytes();
        let n = bytes.len().min(255);
        name[..n].copy_from_slice(&bytes[..n]);
        out.extend_from_slice(&name);
        out.extend_from_slice(&self.app_version.0);
        out.extend_from_slice(&self.natnet_version.0);
    }

    fn decode(r: &mut Reader<'_>) -> NatNetResult<Self> {
        let name = r.take(256, "sender name")?;
        let end = name.iter().position(|&b| b == 0).unwrap_or(256);
        Ok(Self {
            name: String::from_utf8_lossy(&name[..end]).into_owned(),
            app_version: Version(r.array("application version")?),
            natnet_version: Version(r.array("NatNet version")?),
        })
    }
}

/// A client's connect request (sender, then whether it wants only subscribed data and the
/// bitstream version it asks for; 0.0.0.0 = the server's own).
pub fn encode_connect(client: &Sender, requested: Version) -> NatNetResult<Vec<u8>> {
    let mut p = Vec::with_capacity(SENDER_BYTES + 5);
    client.encode(&mut p);
    p.push(0);
    p.extend_from_slice(&requested.0);
    message(id::CONNECT, &p)
}

/// Read a connect payload (older clients send none): the requested bitstream version.
pub fn decode_connect(payload: &[u8]) -> Version {
    if payload.len() >= SENDER_BYTES + 5 {
        let mut v = [0u8; 4];
        v.copy_from_slice(&payload[SENDER_BYTES + 1..SENDER_BYTES + 5]);
        Version(v)
    } else {
        Version::default()
    }
}

/// The server's answer to a connect.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerInfo {
    /// The server.
    pub sender: Sender,
    /// Ticks per second of its clock (3.0+).
    pub clock_frequency_hz: Option<u64>,
    /// Its data port (3.0+).
    pub data_port: Option<u16>,
    /// Whether it streams multicast (3.0+).
    pub multicast: Option<bool>,
    /// The multicast group (3.0+).
    pub multicast_group: Option<[u8; 4]>,
}

impl ServerInfo {
    /// As a datagram.
    pub fn encode(&self) -> NatNetResult<Vec<u8>> {
        let mut p = Vec::with_capacity(SENDER_BYTES + 15);
        self.sender.encode(&mut p);
        p.extend_from_slice(&self.clock_frequency_hz.unwrap_or(0).to_le_bytes());
        p.extend_from_slice(&self.data_port.unwrap_or(0).to_le_bytes());
        p.push(u8::from(self.multicast.unwrap_or(false)));
        p.extend_from_slice(&self.multicast_group.unwrap_or([0; 4]));
        message(id::SERVERINFO, &p)
    }

    /// From a payload (the tail is optional, as older servers do not send it).
    pub fn decode(payload: &[u8]) -> NatNetResult<Self> {
        let mut r = Reader::new(payload);
        let sender = Sender::decode(&mut r)?;
        let mut info = Self {
            sender,
            clock_frequency_hz: None,
            data_port: None,
            multicast: None,
            multicast_group: None,
        };
        if r.left() >= 15 {
            info.clock_frequency_hz = Some(r.u64("clock frequency")?);
            info.data_port = Some(r.u16("data port")?);
            info.multicast = Some(r.u8("multicast flag")? != 0);
            info.multicast_group = Some(r.array("multicast group")?);
        }
        Ok(info)
    }
}

pub use super::frame::{FrameOfData, RigidBodyData, decode_frame, encode_frame};
pub use super::models::{RigidBodyDescription, decode_model_definitions, encode_model_definitions};
