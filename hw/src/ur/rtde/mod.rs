//! RTDE, the Real-Time Data Exchange of Universal Robots controllers (protocol version 2),
//! usable on its own: the codec ([`codec`], [`types`]) is pure; [`client`] speaks it over TCP;
//! the twin's server side reuses the same codec.

pub mod client;
pub mod codec;
pub mod error;
mod reader;
pub mod types;

use std::io::Read;

pub use client::RtdeClient;
pub use codec::{
    ClientPacket, ControllerVersion, Frame, HEADER_BYTES, MessageLevel, PROTOCOL_VERSION, PacketType,
    ServerPacket, TextMessage,
};
pub use error::{RtdeError, RtdeResult};
pub use types::{Recipe, Value, VarType};

/// The RTDE port of a UR controller.
pub const RTDE_PORT: u16 = 30004;

/// Read one whole packet from a stream.
pub fn read_frame(r: &mut impl Read) -> RtdeResult<Frame> {
    let mut header = [0u8; HEADER_BYTES];
    r.read_exact(&mut header).map_err(|source| RtdeError::Io {
        context: "reading a packet header",
        source,
    })?;
    let (size, kind) = codec::parse_header(header)?;
    let mut payload = vec![0u8; size - HEADER_BYTES];
    r.read_exact(&mut payload).map_err(|source| RtdeError::Io {
        context: "reading a packet payload",
        source,
    })?;
    Ok(Frame { kind, payload })
}
