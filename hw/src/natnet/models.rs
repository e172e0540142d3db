//! NatNet model definitions: the rigid bodies (names to streaming ids); other datasets are
//! skipped by their size (4.1+) or their layout (marker sets before 4.1).

use super::codec::{NatNetError, NatNetResult, Reader, Version, id, message};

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
