//! NatNet frames of data: every section read (or skipped by its 4.1 size), the rigid bodies
//! kept; and frames with rigid bodies only, written as Motive would (the twin).

use super::codec::{NatNetError, NatNetResult, Reader, Version, id, message};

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
