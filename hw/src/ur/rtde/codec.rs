//! RTDE packets (protocol version 2) as bytes: the framing, every package type, and the
//! values of data packages. Pure functions on byte slices; nothing here does I/O.
//!
//! A packet is a big-endian `u16` size (the whole packet, header included), a `u8` type and
//! the payload. Decoding never panics: a short, oversized or malformed packet is an
//! [`RtdeError`] that names the field that was wrong.

use super::error::{RtdeError, RtdeResult};
use super::reader::Reader;
use super::types::{Recipe, VarType};

/// Bytes of the header: size (u16) and type (u8).
pub const HEADER_BYTES: usize = 3;
/// The protocol version this codec speaks.
pub const PROTOCOL_VERSION: u16 = 2;

/// The package types of RTDE (their byte on the wire is the ASCII letter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketType {
    /// `V`: request (client) / accept (server) a protocol version.
    RequestProtocolVersion,
    /// `v`: the controller's software version.
    GetUrControlVersion,
    /// `M`: a text message (either direction).
    TextMessage,
    /// `U`: a data package of a recipe.
    DataPackage,
    /// `O`: set up the output recipe.
    SetupOutputs,
    /// `I`: set up an input recipe.
    SetupInputs,
    /// `S`: start the data synchronisation.
    Start,
    /// `P`: pause it.
    Pause,
}

impl PacketType {
    /// The type byte.
    pub fn byte(self) -> u8 {
        match self {
            Self::RequestProtocolVersion => b'V',
            Self::GetUrControlVersion => b'v',
            Self::TextMessage => b'M',
            Self::DataPackage => b'U',
            Self::SetupOutputs => b'O',
            Self::SetupInputs => b'I',
            Self::Start => b'S',
            Self::Pause => b'P',
        }
    }

    /// The type of a type byte.
    pub fn from_byte(b: u8) -> RtdeResult<Self> {
        Ok(match b {
            b'V' => Self::RequestProtocolVersion,
            b'v' => Self::GetUrControlVersion,
            b'M' => Self::TextMessage,
            b'U' => Self::DataPackage,
            b'O' => Self::SetupOutputs,
            b'I' => Self::SetupInputs,
            b'S' => Self::Start,
            b'P' => Self::Pause,
            other => return Err(RtdeError::UnknownPacketType(other)),
        })
    }
}

/// Severity of a text message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageLevel {
    /// 0: an exception.
    Exception,
    /// 1: an error.
    Error,
    /// 2: a warning.
    Warning,
    /// 3: information.
    Info,
}

impl MessageLevel {
    fn from_byte(b: u8) -> RtdeResult<Self> {
        Ok(match b {
            0 => Self::Exception,
            1 => Self::Error,
            2 => Self::Warning,
            3 => Self::Info,
            other => {
                return Err(RtdeError::Malformed {
                    field: "text message warning level",
                    reason: format!("{other} is not 0-3"),
                });
            }
        })
    }

    fn byte(self) -> u8 {
        match self {
            Self::Exception => 0,
            Self::Error => 1,
            Self::Warning => 2,
            Self::Info => 3,
        }
    }
}

/// A text message of protocol version 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextMessage {
    /// The message.
    pub message: String,
    /// Who sent it.
    pub source: String,
    /// How severe it is.
    pub level: MessageLevel,
}

/// The controller's software version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerVersion {
    /// Major version (5 for e-series).
    pub major: u32,
    /// Minor version.
    pub minor: u32,
    /// Bug-fix version.
    pub bugfix: u32,
    /// Build number.
    pub build: u32,
}

/// What a client sends.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientPacket {
    /// Ask for a protocol version.
    RequestProtocolVersion(u16),
    /// Ask for the controller version.
    GetUrControlVersion,
    /// Ask for outputs at a frequency (Hz).
    SetupOutputs {
        /// Output frequency, Hz.
        frequency_hz: f64,
        /// Variable names.
        variables: Vec<String>,
    },
    /// Ask for an input recipe.
    SetupInputs {
        /// Variable names.
        variables: Vec<String>,
    },
    /// Start sending data packages.
    Start,
    /// Pause them.
    Pause,
    /// Input values of a recipe (raw payload after the recipe id).
    Data {
        /// The input recipe.
        recipe_id: u8,
        /// The values, encoded in the recipe's types.
        payload: Vec<u8>,
    },
    /// A message for the controller's log.
    Text(TextMessage),
}

/// What a controller sends.
#[derive(Debug, Clone, PartialEq)]
pub enum ServerPacket {
    /// Whether the version was accepted.
    ProtocolVersionAccepted(bool),
    /// The controller version.
    UrControlVersion(ControllerVersion),
    /// The output recipe: its id and the type of each variable (`NOT_FOUND` for unknown).
    SetupOutputs {
        /// Recipe id (0 when refused).
        recipe_id: u8,
        /// Types as the controller names them, one per requested variable.
        types: Vec<String>,
    },
    /// An input recipe: its id and types (`NOT_FOUND`, `IN_USE`).
    SetupInputs {
        /// Recipe id (0 when refused).
        recipe_id: u8,
        /// Types, one per requested variable.
        types: Vec<String>,
    },
    /// Whether start was accepted.
    StartAccepted(bool),
    /// Whether pause was accepted.
    PauseAccepted(bool),
    /// Output values of a recipe (raw payload after the recipe id).
    Data {
        /// The output recipe.
        recipe_id: u8,
        /// The values, encoded in the recipe's types.
        payload: Vec<u8>,
    },
    /// A message from the controller.
    Text(TextMessage),
}

/// One packet split off a byte stream: its type and payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// The type byte, decoded.
    pub kind: PacketType,
    /// Everything after the header.
    pub payload: Vec<u8>,
}

/// Frame a payload: size, type, payload. Errors when it does not fit a u16 size.
pub fn frame(kind: PacketType, payload: &[u8]) -> RtdeResult<Vec<u8>> {
    let size = payload.len() + HEADER_BYTES;
    let size_u16 = u16::try_from(size).map_err(|_| RtdeError::TooLarge { bytes: size })?;
    let mut out = Vec::with_capacity(size);
    out.extend_from_slice(&size_u16.to_be_bytes());
    out.push(kind.byte());
    out.extend_from_slice(payload);
    Ok(out)
}

/// Parse the header: the packet's total size and its type.
pub fn parse_header(header: [u8; HEADER_BYTES]) -> RtdeResult<(usize, PacketType)> {
    let size = u16::from_be_bytes([header[0], header[1]]) as usize;
    if size < HEADER_BYTES {
        return Err(RtdeError::Malformed {
            field: "packet size",
            reason: format!("{size} is smaller than the {HEADER_BYTES}-byte header"),
        });
    }
    Ok((size, PacketType::from_byte(header[2])?))
}

/// Split one whole packet off the front of `bytes`: the frame and the bytes it used, or
/// `Ok(None)` when more bytes are needed.
pub fn split_frame(bytes: &[u8]) -> RtdeResult<Option<(Frame, usize)>> {
    if bytes.len() < HEADER_BYTES {
        return Ok(None);
    }
    let (size, kind) = parse_header([bytes[0], bytes[1], bytes[2]])?;
    if bytes.len() < size {
        return Ok(None);
    }
    Ok(Some((
        Frame {
            kind,
            payload: bytes[HEADER_BYTES..size].to_vec(),
        },
        size,
    )))
}

fn utf8(bytes: &[u8], field: &'static str) -> RtdeResult<String> {
    String::from_utf8(bytes.to_vec()).map_err(|_| RtdeError::Malformed {
        field,
        reason: "not UTF-8".into(),
    })
}

/// A comma-separated list. Empty names are skipped, as the controller skips them: ur_rtde and
/// other clients send their variables with a trailing comma (`timestamp,actual_q,`).
fn names(bytes: &[u8], field: &'static str) -> RtdeResult<Vec<String>> {
    let text = utf8(bytes, field)?;
    Ok(text
        .split(',')
        .filter(|n| !n.is_empty())
        .map(str::to_owned)
        .collect())
}

fn accepted(payload: &[u8], field: &'static str) -> RtdeResult<bool> {
    let mut r = Reader::new(payload);
    let b = r.u8(field)?;
    r.finish(field)?;
    Ok(b != 0)
}

fn decode_text(payload: &[u8]) -> RtdeResult<TextMessage> {
    let mut r = Reader::new(payload);
    let n = r.u8("text message length")? as usize;
    let message = utf8(r.take(n, "text message")?, "text message")?;
    let n = r.u8("text message source length")? as usize;
    let source = utf8(r.take(n, "text message source")?, "text message source")?;
    let level = MessageLevel::from_byte(r.u8("text message warning level")?)?;
    r.finish("text message")?;
    Ok(TextMessage {
        message,
        source,
        level,
    })
}

fn encode_text(t: &TextMessage) -> RtdeResult<Vec<u8>> {
    let mut p = Vec::new();
    for (field, s) in [("text message", &t.message), ("text message source", &t.source)] {
        let n = u8::try_from(s.len()).map_err(|_| RtdeError::Malformed {
            field,
            reason: format!("{} bytes do not fit a u8 length", s.len()),
        })?;
        p.push(n);
        p.extend_from_slice(s.as_bytes());
    }
    p.push(t.level.byte());
    Ok(p)
}

/// A data package: the recipe id, then the values.
fn data_frame(recipe_id: u8, payload: &[u8]) -> RtdeResult<Vec<u8>> {
    let mut p = Vec::with_capacity(payload.len() + 1);
    p.push(recipe_id);
    p.extend_from_slice(payload);
    frame(PacketType::DataPackage, &p)
}

fn join(variables: &[String]) -> Vec<u8> {
    variables.join(",").into_bytes()
}

impl ClientPacket {
    /// The packet as bytes on the wire.
    pub fn encode(&self) -> RtdeResult<Vec<u8>> {
        match self {
            Self::RequestProtocolVersion(v) => frame(PacketType::RequestProtocolVersion, &v.to_be_bytes()),
            Self::GetUrControlVersion => frame(PacketType::GetUrControlVersion, &[]),
            Self::SetupOutputs {
                frequency_hz,
                variables,
            } => {
                let mut p = frequency_hz.to_be_bytes().to_vec();
                p.extend(join(variables));
                frame(PacketType::SetupOutputs, &p)
            }
            Self::SetupInputs { variables } => frame(PacketType::SetupInputs, &join(variables)),
            Self::Start => frame(PacketType::Start, &[]),
            Self::Pause => frame(PacketType::Pause, &[]),
            Self::Data { recipe_id, payload } => data_frame(*recipe_id, payload),
            Self::Text(t) => frame(PacketType::TextMessage, &encode_text(t)?),
        }
    }

    /// Decode a frame a client sent (the controller's side of the protocol).
    pub fn decode(f: &Frame) -> RtdeResult<Self> {
        let p = f.payload.as_slice();
        Ok(match f.kind {
            PacketType::RequestProtocolVersion => {
                let mut r = Reader::new(p);
                let v = u16::from_be_bytes(r.array("protocol version")?);
                r.finish("protocol version request")?;
                Self::RequestProtocolVersion(v)
            }
            PacketType::GetUrControlVersion => {
                Reader::new(p).finish("controller version request")?;
                Self::GetUrControlVersion
            }
            PacketType::SetupOutputs => {
                let mut r = Reader::new(p);
                let frequency_hz = f64::from_be_bytes(r.array("output frequency")?);
                if !frequency_hz.is_finite() || frequency_hz <= 0.0 {
                    return Err(RtdeError::Malformed {
                        field: "output frequency",
                        reason: format!("{frequency_hz} Hz is not a positive frequency"),
                    });
                }
                Self::SetupOutputs {
                    frequency_hz,
                    variables: names(r.rest(), "output variable names")?,
                }
            }
            PacketType::SetupInputs => Self::SetupInputs {
                variables: names(p, "input variable names")?,
            },
            PacketType::Start => {
                Reader::new(p).finish("start request")?;
                Self::Start
            }
            PacketType::Pause => {
                Reader::new(p).finish("pause request")?;
                Self::Pause
            }
            PacketType::DataPackage => {
                let mut r = Reader::new(p);
                let recipe_id = r.u8("data package recipe id")?;
                Self::Data {
                    recipe_id,
                    payload: r.rest().to_vec(),
                }
            }
            PacketType::TextMessage => Self::Text(decode_text(p)?),
        })
    }
}

impl ServerPacket {
    /// The packet as bytes on the wire.
    pub fn encode(&self) -> RtdeResult<Vec<u8>> {
        match self {
            Self::ProtocolVersionAccepted(a) => frame(PacketType::RequestProtocolVersion, &[u8::from(*a)]),
            Self::UrControlVersion(v) => {
                let mut p = Vec::with_capacity(16);
                for x in [v.major, v.minor, v.bugfix, v.build] {
                    p.extend_from_slice(&x.to_be_bytes());
                }
                frame(PacketType::GetUrControlVersion, &p)
            }
            Self::SetupOutputs { recipe_id, types } => {
                let mut p = vec![*recipe_id];
                p.extend(join(types));
                frame(PacketType::SetupOutputs, &p)
            }
            Self::SetupInputs { recipe_id, types } => {
                let mut p = vec![*recipe_id];
                p.extend(join(types));
                frame(PacketType::SetupInputs, &p)
            }
            Self::StartAccepted(a) => frame(PacketType::Start, &[u8::from(*a)]),
            Self::PauseAccepted(a) => frame(PacketType::Pause, &[u8::from(*a)]),
            Self::Data { recipe_id, payload } => data_frame(*recipe_id, payload),
            Self::Text(t) => frame(PacketType::TextMessage, &encode_text(t)?),
        }
    }

    /// Decode a frame a controller sent (the client's side of the protocol).
    pub fn decode(f: &Frame) -> RtdeResult<Self> {
        let p = f.payload.as_slice();
        Ok(match f.kind {
            PacketType::RequestProtocolVersion => {
                Self::ProtocolVersionAccepted(accepted(p, "protocol version accepted")?)
            }
            PacketType::GetUrControlVersion => {
                let mut r = Reader::new(p);
                let mut v = [0u32; 4];
                for (x, field) in v.iter_mut().zip(["major", "minor", "bugfix", "build"]) {
                    let _ = field;
                    *x = u32::from_be_bytes(r.array("controller version")?);
                }
                r.finish("controller version")?;
                Self::UrControlVersion(ControllerVersion {
                    major: v[0],
                    minor: v[1],
                    bugfix: v[2],
                    build: v[3],
                })
            }
            PacketType::SetupOutputs | PacketType::SetupInputs => {
                let mut r = Reader::new(p);
                let recipe_id = r.u8("recipe id")?;
                let types = names(r.rest(), "recipe variable types")?;
                if f.kind == PacketType::SetupOutputs {
                    Self::SetupOutputs { recipe_id, types }
                } else {
                    Self::SetupInputs { recipe_id, types }
                }
            }
            PacketType::Start => Self::StartAccepted(accepted(p, "start accepted")?),
            PacketType::Pause => Self::PauseAccepted(accepted(p, "pause accepted")?),
            PacketType::DataPackage => {
                let mut r = Reader::new(p);
                let recipe_id = r.u8("data package recipe id")?;
                Self::Data {
                    recipe_id,
                    payload: r.rest().to_vec(),
                }
            }
            PacketType::TextMessage => Self::Text(decode_text(p)?),
        })
    }
}

/// Check a recipe reply: every type known, none refused; names the first refused variable.
pub fn recipe_from_reply(recipe_id: u8, variables: &[String], types: &[String]) -> RtdeResult<Recipe> {
    if types.len() != variables.len() {
        return Err(RtdeError::Malformed {
            field: "recipe variable types",
            reason: format!("{} types for {} variables", types.len(), variables.len()),
        });
    }
    let mut parsed = Vec::with_capacity(types.len());
    for (name, t) in variables.iter().zip(types) {
        match t.as_str() {
            "NOT_FOUND" | "IN_USE" => {
                return Err(RtdeError::RecipeRefused {
                    variable: name.clone(),
                    reason: t.clone(),
                });
            }
            other => parsed.push((name.clone(), VarType::from_name(other)?)),
        }
    }
    if recipe_id == 0 {
        return Err(RtdeError::RecipeRefused {
            variable: variables.join(","),
            reason: "recipe id 0".into(),
        });
    }
    Ok(Recipe::new(recipe_id, parsed))
}
