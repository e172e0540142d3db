//! OptiTrack motion capture over NatNet: the codec (bitstream 3.x and 4.x, little-endian,
//! owned here: the `natnet` crate 0.1 reads neither 4.1's sized sections nor model
//! definitions), the client behind [`crate::PoseTracker`], and a twin that streams simulated
//! frames on loopback.

pub mod client;
pub mod codec;
pub mod config;
mod frame;
mod models;
pub mod twin;

pub use client::{NatNetClient, TrackingStatus};
pub use codec::{NatNetError, Version};
pub use config::NatNetConfig;
pub use twin::{NatNetTwin, NatNetTwinOptions};
