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

    fn at_least(self, major: u8, minor: u8) -> bool {
        (self.0[0], self.0[1]) >= (major, minor)
    }

    /// Whether frames and descriptions carry section sizes (4.1 and later).
    pub fn has_sizes(self) -> bool {
        self.at_least(4, 1)
    }

    /// Refuse what this codec does not read.
    pub fn check(self) -> NatNetResult<()> {
        if self.0[0] == 3 || self.0[0] == 4 {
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

    fn left(&self) -> usize {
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

    fn array<const N: usize>(&mut self, field: &'static str) -> NatNetResult<[u8; N]> {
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

    fn i16(&mut self, field: &'static str) -> NatNetResult<i16> {
        Ok(i16::from_le_bytes(self.array(field)?))
    }

    fn i32(&mut self, field: &'static str) -> NatNetResult<i32> {
        Ok(i32::from_le_bytes(self.array(field)?))
    }

    fn u32(&mut self, field: &'static str) -> NatNetResult<u32> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    fn u64(&mut self, field: &'static str) -> NatNetResult<u64> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    fn f32(&mut self, field: &'static str) -> NatNetResult<f32> {
        Ok(f32::from_le_bytes(self.array(field)?))
    }

    fn f64(&mut self, field: &'static str) -> NatNetResult<f64> {
        Ok(f64::from_le_bytes(self.array(field)?))
    }

    /// A count that must be plausible for the bytes left (each item at least `item_bytes`).
    fn count(&mut self, field: &'static str, item_bytes: usize) -> NatNetResult<usize> {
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
    fn cstr(&mut self, field: &'static str) -> NatNetResult<String> {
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
    fn section_size(&mut self, v: Version, field: &'static str) -> NatNetResult<Option<usize>> {
        if !v.has_sizes() {
            return Ok(None);
        }
        let n = self.count(field, 1)?;
        Ok(Some(n))
    }

    fn skip(&mut self, n: usize, field: &'static str) -> NatNetResult<()> {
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

/// A rigid body as the model definitions describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyDescription {
    /// Its name in Motive.
    pub name: String,
    /// Its streaming id.
    pub id: i32,
    /// Parent id (-1: none).
    pub parent_id: i32,
    /// Offset from the parent, metres.
    pub offset_m: [f32; 3],
    /// Marker positions in the body frame, metres.
    pub markers_m: Vec<[f32; 3]>,
}

fn rigid_body_description(r: &mut Reader<'_>, v: Version) -> NatNetResult<RigidBodyDescription> {
    let name = r.cstr("rigid body name")?;
    let id = r.i32("rigid body id")?;
    let parent_id = r.i32("rigid body parent id")?;
    let offset_m = [
        r.f32("rigid body offset")?,
        r.f32("rigid body offset")?,
        r.f32("rigid body offset")?,
    ];
    if v.at_least(4, 2) {
        r.skip(16, "rigid body rotation offset")?;
    }
    let n = r.count("rigid body marker count", 16)?;
    let mut markers_m = Vec::with_capacity(n);
    for _ in 0..n {
        markers_m.push([
            r.f32("marker position")?,
            r.f32("marker position")?,
            r.f32("marker position")?,
        ]);
    }
    r.skip(4 * n, "marker required labels")?;
    if v.at_least(4, 0) {
        for _ in 0..n {
            r.cstr("marker name")?;
        }
    }
    Ok(RigidBodyDescription {
        name,
        id,
        parent_id,
        offset_m,
        markers_m,
    })
}

/// The rigid bodies of a model-definitions payload (other datasets are skipped: by their size
/// from 4.1, by their layout before for marker sets; any other dataset before 4.1 is refused).
pub fn decode_model_definitions(payload: &[u8], v: Version) -> NatNetResult<Vec<RigidBodyDescription>> {
    v.check()?;
    let mut r = Reader::new(payload);
    let n = r.count("dataset count", 4)?;
    let mut bodies = Vec::new();
    for _ in 0..n {
        let kind = r.i32("dataset type")?;
        let size = r.section_size(v, "dataset size")?;
        match (kind, size) {
            (1, Some(size)) => {
                let body = r.take(size, "rigid body description")?;
                bodies.push(rigid_body_description(&mut Reader::new(body), v)?);
            }
            (1, None) => bodies.push(rigid_body_description(&mut r, v)?),
            (_, Some(size)) => r.skip(size, "dataset description")?,
            (0, None) => {
                r.cstr("marker set name")?;
                let m = r.count("marker set marker count", 1)?;
                for _ in 0..m {
                    r.cstr("marker name")?;
                }
            }
            (other, None) => {
                return Err(NatNetError::Malformed {
                    field: "dataset type",
                    reason: format!(
                        "dataset type {other} cannot be skipped before bitstream 4.1: stream rigid bodies only"
                    ),
                });
            }
        }
    }
    Ok(bodies)
}

/// Model definitions with rigid bodies only, as a datagram (the twin's answer).
pub fn encode_model_definitions(bodies: &[RigidBodyDescription], v: Version) -> NatNetResult<Vec<u8>> {
    v.check()?;
    let mut p = Vec::new();
    p.extend_from_slice(&(bodies.len() as i32).to_le_bytes());
    for b in bodies {
        let mut d = Vec::new();
        d.extend_from_slice(b.name.as_bytes());
        d.push(0);
        d.extend_from_slice(&b.id.to_le_bytes());
        d.extend_from_slice(&b.parent_id.to_le_bytes());
        b.offset_m
            .iter()
            .for_each(|x| d.extend_from_slice(&x.to_le_bytes()));
        if v.at_least(4, 2) {
            [0.0f32, 0.0, 0.0, 1.0]
                .iter()
                .for_each(|x| d.extend_from_slice(&x.to_le_bytes()));
        }
        d.extend_from_slice(&(b.markers_m.len() as i32).to_le_bytes());
        b.markers_m
            .iter()
            .flatten()
            .for_each(|x| d.extend_from_slice(&x.to_le_bytes()));
        b.markers_m
            .iter()
            .for_each(|_| d.extend_from_slice(&0i32.to_le_bytes()));
        if v.at_least(4, 0) {
            for k in 0..b.markers_m.len() {
                d.extend_from_slice(format!("Marker{}", k + 1).as_bytes());
                d.push(0);
            }
        }
        p.extend_from_slice(&1i32.to_le_bytes());
        if v.has_sizes() {
            p.extend_from_slice(&(d.len() as i32).to_le_bytes());
        }
        p.extend_from_slice(&d);
    }
    message(id::MODELDEF, &p)
}

/// One rigid body of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyData {
    /// Streaming id.
    pub id: i32,
    /// Position, metres (Motive's frame).
    pub position_m: [f32; 3],
    /// Orientation `[qx, qy, qz, qw]`.
    pub orientation_xyzw: [f32; 4],
    /// Mean marker error, metres.
    pub mean_error_m: f32,
    /// Whether Motive tracked it in this frame (params bit 0).
    pub tracking_valid: bool,
}

/// What a frame carries that the bench uses.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOfData {
    /// Motive's frame number.
    pub frame_number: i32,
    /// Rigid bodies.
    pub rigid_bodies: Vec<RigidBodyData>,
    /// Motive's timestamp, seconds.
    pub timestamp_secs: f64,
}

fn rigid_body(r: &mut Reader<'_>) -> NatNetResult<RigidBodyData> {
    let id = r.i32("rigid body id")?;
    let mut position_m = [0.0f32; 3];
    for x in &mut position_m {
        *x = r.f32("rigid body position")?;
    }
    let mut orientation_xyzw = [0.0f32; 4];
    for x in &mut orientation_xyzw {
        *x = r.f32("rigid body orientation")?;
    }
    let mean_error_m = r.f32("rigid body mean marker error")?;
    let params = r.i16("rigid body params")?;
    Ok(RigidBodyData {
        id,
        position_m,
        orientation_xyzw,
        mean_error_m,
        tracking_valid: params & 0x01 != 0,
    })
}

/// Bytes of one rigid body in a 3.x / 4.x frame.
const RIGID_BODY_BYTES: usize = 4 + 12 + 16 + 4 + 2;

/// Decode a frame-of-data payload of bitstream `v`.
pub fn decode_frame(payload: &[u8], v: Version) -> NatNetResult<FrameOfData> {
    v.check()?;
    let mut r = Reader::new(payload);
    let frame_number = r.i32("frame number")?;
    // Marker sets.
    let n = r.count("marker set count", 5)?;
    match r.section_size(v, "marker sets size")? {
        Some(size) => r.skip(size, "marker sets")?,
        None => {
            for _ in 0..n {
                r.cstr("marker set name")?;
                let m = r.count("marker set marker count", 12)?;
                r.skip(12 * m, "marker set markers")?;
            }
        }
    }
    // Legacy unlabeled markers.
    let n = r.count("legacy marker count", 12)?;
    match r.section_size(v, "legacy markers size")? {
        Some(size) => r.skip(size, "legacy markers")?,
        None => r.skip(12 * n, "legacy markers")?,
    }
    // Rigid bodies: read whole whatever the version.
    let n = r.count("rigid body count", RIGID_BODY_BYTES)?;
    let size = r.section_size(v, "rigid bodies size")?;
    if let Some(size) = size
        && size != n * RIGID_BODY_BYTES
    {
        return Err(NatNetError::Malformed {
            field: "rigid bodies size",
            reason: format!("{size} bytes for {n} rigid bodies of {RIGID_BODY_BYTES}"),
        });
    }
    let mut rigid_bodies = Vec::with_capacity(n);
    for _ in 0..n {
        rigid_bodies.push(rigid_body(&mut r)?);
    }
    // Skeletons.
    let n = r.count("skeleton count", 8)?;
    match r.section_size(v, "skeletons size")? {
        Some(size) => r.skip(size, "skeletons")?,
        None => {
            for _ in 0..n {
                r.i32("skeleton id")?;
                let bones = r.count("skeleton bone count", RIGID_BODY_BYTES)?;
                r.skip(bones * RIGID_BODY_BYTES, "skeleton bones")?;
            }
        }
    }
    // Assets (4.1+, always sized).
    if v.has_sizes() {
        r.count("asset count", 0)?;
        let size = r.section_size(v, "assets size")?.unwrap_or(0);
        r.skip(size, "assets")?;
    }
    // Labeled markers: id, position, size, params, residual.
    let n = r.count("labeled marker count", 26)?;
    match r.section_size(v, "labeled markers size")? {
        Some(size) => r.skip(size, "labeled markers")?,
        None => r.skip(26 * n, "labeled markers")?,
    }
    // Force plates and devices: id, channels, frames per channel.
    for (count, size_field, what) in [
        ("force plate count", "force plates size", "force plate"),
        ("device count", "devices size", "device"),
    ] {
        let n = r.count(count, 8)?;
        match r.section_size(v, size_field)? {
            Some(size) => r.skip(size, what)?,
            None => {
                for _ in 0..n {
                    r.i32("plate or device id")?;
                    let channels = r.count("channel count", 4)?;
                    for _ in 0..channels {
                        let frames = r.count("channel frame count", 4)?;
                        r.skip(4 * frames, "channel data")?;
                    }
                }
            }
        }
    }
    r.u32("timecode")?;
    r.u32("timecode subframe")?;
    let timestamp_secs = r.f64("timestamp")?;
    r.u64("camera mid-exposure timestamp")?;
    r.u64("camera data received timestamp")?;
    r.u64("transmit timestamp")?;
    if v.has_sizes() {
        r.u32("precision timestamp seconds")?;
        r.u32("precision timestamp fraction")?;
    }
    r.i16("frame params")?;
    r.i32("end of data")?;
    if !timestamp_secs.is_finite() {
        return Err(NatNetError::Malformed {
            field: "timestamp",
            reason: format!("{timestamp_secs}"),
        });
    }
    Ok(FrameOfData {
        frame_number,
        rigid_bodies,
        timestamp_secs,
    })
}

/// A frame with rigid bodies only (no markers, skeletons, plates or devices), as a datagram.
pub fn encode_frame(frame: &FrameOfData, v: Version) -> NatNetResult<Vec<u8>> {
    v.check()?;
    let sized = v.has_sizes();
    let mut p = Vec::new();
    let put_i32 = |p: &mut Vec<u8>, x: i32| p.extend_from_slice(&x.to_le_bytes());
    put_i32(&mut p, frame.frame_number);
    let empty = |p: &mut Vec<u8>| {
        put_i32(p, 0);
        if sized {
            put_i32(p, 0);
        }
    };
    empty(&mut p); // marker sets
    empty(&mut p); // legacy markers
    put_i32(&mut p, frame.rigid_bodies.len() as i32);
    if sized {
        put_i32(&mut p, (frame.rigid_bodies.len() * RIGID_BODY_BYTES) as i32);
    }
    for b in &frame.rigid_bodies {
        put_i32(&mut p, b.id);
        b.position_m
            .iter()
            .for_each(|x| p.extend_from_slice(&x.to_le_bytes()));
        b.orientation_xyzw
            .iter()
            .for_each(|x| p.extend_from_slice(&x.to_le_bytes()));
        p.extend_from_slice(&b.mean_error_m.to_le_bytes());
        p.extend_from_slice(&i16::from(b.tracking_valid).to_le_bytes());
    }
    empty(&mut p); // skeletons
    if sized {
        empty(&mut p); // assets
    }
    empty(&mut p); // labeled markers
    empty(&mut p); // force plates
    empty(&mut p); // devices
    p.extend_from_slice(&0u32.to_le_bytes());
    p.extend_from_slice(&0u32.to_le_bytes());
    p.extend_from_slice(&frame.timestamp_secs.to_le_bytes());
    for _ in 0..3 {
        p.extend_from_slice(&0u64.to_le_bytes());
    }
    if sized {
        p.extend_from_slice(&0u32.to_le_bytes());
        p.extend_from_slice(&0u32.to_le_bytes());
    }
    p.extend_from_slice(&0i16.to_le_bytes());
    put_i32(&mut p, 0);
    message(id::FRAMEOFDATA, &p)
}
