//! DYNAMIXEL Protocol 2.0 packets: header `FF FF FD 00`, id, little-endian length (instruction,
//! parameters and CRC), instruction, parameters, CRC-16 (polynomial 0x8005, initial value 0,
//! not reflected) over everything before it, and byte stuffing (`FF FF FD` in the body gets an
//! extra `FD`). Own codec: the packet layer is small and shares the serial layer with the
//! encoder; the `dynamixel2` crate would bring its own serial crate and bus abstraction.

use super::{GripperError, GripperResult};

/// The packet header.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Ping.
pub const PING: u8 = 0x01;
/// Read.
pub const READ: u8 = 0x02;
/// Write.
pub const WRITE: u8 = 0x03;
/// A status packet (the device's answer).
pub const STATUS: u8 = 0x55;

/// CRC-16 of Protocol 2.0.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// One packet, either direction: an instruction (`instruction` != STATUS) or a status (then
/// `error` is the status's error byte and `params` what follows it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// Device id (0xFE: broadcast).
    pub id: u8,
    /// Instruction byte.
    pub instruction: u8,
    /// Status error byte (status packets only).
    pub error: u8,
    /// Parameters.
    pub params: Vec<u8>,
}

impl Packet {
    /// An instruction.
    pub fn instruction(id: u8, instruction: u8, params: Vec<u8>) -> Self {
        Self {
            id,
            instruction,
            error: 0,
            params,
        }
    }

    /// A status.
    pub fn status(id: u8, error: u8, params: Vec<u8>) -> Self {
        Self {
            id,
            instruction: STATUS,
            error,
            params,
        }
    }

    /// The bytes on the wire.
    pub fn encode(&self) -> Vec<u8> {
        let mut body = vec![self.instruction];
        if self.instruction == STATUS {
            body.push(self.error);
        }
        body.extend_from_slice(&self.params);
        // Byte stuffing over instruction and parameters.
        let mut stuffed = Vec::with_capacity(body.len() + 4);
        for &b in &body {
            stuffed.push(b);
            let n = stuffed.len();
            if n >= 3 && stuffed[n - 3..] == [0xFF, 0xFF, 0xFD] {
                stuffed.push(0xFD);
            }
        }
        let length = (stuffed.len() + 2) as u16;
        let mut out = HEADER.to_vec();
        out.push(self.id);
        out.extend_from_slice(&length.to_le_bytes());
        out.extend_from_slice(&stuffed);
        let crc = crc16(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }
}

fn bad(what: &str) -> GripperError {
    GripperError::Packet(what.to_owned())
}

/// Take one packet off the front of `bytes`: the packet and the bytes used, or `None` when more
/// are needed. Bytes before a header are skipped (counted in the bytes used); a packet with a
/// wrong CRC is an error that says so (its bytes are used).
pub fn decode(bytes: &[u8]) -> (GripperResult<Option<Packet>>, usize) {
    let Some(start) = bytes.windows(4).position(|w| w == HEADER) else {
        // Keep a possible partial header at the end.
        let keep = bytes.len().min(3);
        return (Ok(None), bytes.len() - keep);
    };
    let rest = &bytes[start..];
    if rest.len() < 7 {
        return (Ok(None), start);
    }
    let length = u16::from_le_bytes([rest[5], rest[6]]) as usize;
    if length < 3 {
        return (Err(bad(&format!("length {length} is below 3"))), start + 7);
    }
    let total = 7 + length;
    if rest.len() < total {
        return (Ok(None), start);
    }
    let packet = &rest[..total];
    let crc = u16::from_le_bytes([packet[total - 2], packet[total - 1]]);
    if crc16(&packet[..total - 2]) != crc {
        return (Err(bad("CRC mismatch")), start + total);
    }
    // Undo the stuffing.
    let mut body = Vec::with_capacity(length);
    for &b in &packet[7..total - 2] {
        let n = body.len();
        if b == 0xFD && n >= 3 && body[n - 3..] == [0xFF, 0xFF, 0xFD] {
            continue;
        }
        body.push(b);
    }
    let Some((&instruction, rest_body)) = body.split_first() else {
        return (Err(bad("no instruction")), start + total);
    };
    let p = if instruction == STATUS {
        let Some((&error, params)) = rest_body.split_first() else {
            return (Err(bad("status without its error byte")), start + total);
        };
        Packet::status(packet[4], error, params.to_vec())
    } else {
        Packet::instruction(packet[4], instruction, rest_body.to_vec())
    };
    (Ok(Some(p)), start + total)
}

/// A read instruction: `address`, `length` bytes.
pub fn read(id: u8, address: u16, length: u16) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(&length.to_le_bytes());
    Packet::instruction(id, READ, p)
}

/// A write instruction: `data` at `address`.
pub fn write(id: u8, address: u16, data: &[u8]) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(data);
    Packet::instruction(id, WRITE, p)
}

/// Words for a status error byte.
pub fn error_text(error: u8) -> String {
    let alert = if error & 0x80 != 0 {
        " (hardware alert)"
    } else {
        ""
    };
    let what = match error & 0x7F {
        0 => "no error",
        1 => "result fail",
        2 => "instruction error",
        3 => "CRC error",
        4 => "data range error",
        5 => "data length error",
        6 => "data limit error",
        7 => "access error",
        _ => "unknown error",
    };
    format!("{what}{alert}")
}
