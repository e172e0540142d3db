//! OptiTrack motion capture over NatNet: the codec (bitstreams 3.0-4.2, little-endian), the
//! client behind [`crate::PoseTracker`], and a twin that streams simulated frames on loopback.
//!
//! Why an own codec: the `natnet` crate (0.1.0; its docs show a decoder for 3.0-4.1 with strict
//! and compatible parse policies, model definitions, a UDP command client and a synthetic
//! server) was found late and not reviewed in depth; it is a single first release whose
//! upkeep could not be judged here, and it refuses 4.2, whose model definitions add a rotation
//! offset that this codec reads. Worth a second look before the first real session: swapping
//! it in would touch only `codec.rs`, `frame.rs` and `models.rs`.

pub mod client;
pub mod codec;
pub mod config;
mod frame;
mod models;
pub mod twin;

pub use client::{NatNetClient, TrackingStatus};
pub use codec::{NatNetError, NatNetResult, Version};
pub use config::NatNetConfig;
pub use twin::{NatNetTwin, NatNetTwinOptions};
