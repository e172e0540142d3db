//! A NatNet server on loopback that streams tracker frames as Motive would (`fabco twin
//! --natnet`, and a library type for tests): it answers connect, model definitions, the frame
//! rate and keep-alives on its command port and sends frames of data to every connected client
//! (unicast) and, when asked, to a multicast group. The poses go out in Motive's frame (the
//! inverse of a "true" calibration), untracked bodies with the tracking-valid bit cleared.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use glam::DVec3;

use super::codec::{
    self, FrameOfData, NatNetError, NatNetResult, RigidBodyData, RigidBodyDescription, Sender, ServerInfo,
    Version, id,
};
use crate::calibration::BaseFromMocap;
use crate::demonstration::TrackerFrame;
use crate::pose::Pose;

/// How the twin serves.
#[derive(Debug, Clone)]
pub struct NatNetTwinOptions {
    /// Command port on 127.0.0.1 (0: any free one).
    pub command_port: u16,
    /// The bitstream version it speaks.
    pub version: Version,
    /// Names of the interface's and the pipette's rigid bodies.
    pub bodies: [String; 2],
    /// The frame rate it reports, Hz.
    pub rate_hz: f64,
    /// Motive's frame relative to the robot base (what a calibration should recover).
    pub base_from_mocap: BaseFromMocap,
    /// The workspace centre in the base frame, metres.
    pub centre_in_base_m: [f64; 3],
    /// Also send frames to this multicast group and port.
    pub multicast: Option<SocketAddr>,
}

impl Default for NatNetTwinOptions {
    /// A twin for the simulated bench's defaults: any free port, NatNet 4.1, the default rigid
    /// bodies and rate of `[mocap.natnet]`, Motive's frame on the robot base (identity), the
    /// default workspace centre, unicast only.
    fn default() -> Self {
        let bench = crate::config::BenchConfig::default_sim();
        let natnet = &bench.mocap.natnet;
        Self {
            command_port: 0,
            version: Version::new(4, 1),
            bodies: [natnet.interface_body.clone(), natnet.pipette_body.clone()],
            rate_hz: bench.mocap.rate_hz,
            base_from_mocap: BaseFromMocap::IDENTITY,
            centre_in_base_m: bench.workspace.centre_in_base_m,
            multicast: None,
        }
    }
}

struct Shared {
    clients: Mutex<Vec<SocketAddr>>,
    stop: AtomicBool,
}

/// A running NatNet twin; dropping it stops it.
pub struct NatNetTwin {
    socket: UdpSocket,
    address: SocketAddr,
    options: NatNetTwinOptions,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    frame_number: i32,
}

impl std::fmt::Debug for NatNetTwin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NatNetTwin")
            .field("address", &self.address)
            .finish_non_exhaustive()
    }
}

fn err(e: impl std::fmt::Display) -> NatNetError {
    NatNetError::Twin(e.to_string())
}

fn answer(
    socket: &UdpSocket,
    options: &NatNetTwinOptions,
    shared: &Shared,
    datagram: &[u8],
    from: SocketAddr,
) -> NatNetResult<()> {
    let (kind, payload) = codec::split(datagram)?;
    let reply = match kind {
        id::CONNECT => {
            let asked = codec::decode_connect(payload);
            if asked != Version::default() && asked != options.version {
                log::info!(
                    "NatNet twin: a client asked for bitstream {asked}; the twin speaks {}",
                    options.version
                );
            }
            let mut clients = shared
                .clients
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if !clients.contains(&from) {
                clients.push(from);
            }
            Some(
                ServerInfo {
                    sender: Sender {
                        name: "Motive (FABCO twin)".into(),
                        app_version: Version::new(3, 0),
                        natnet_version: options.version,
                    },
                    clock_frequency_hz: Some(1_000_000_000),
                    data_port: Some(options.multicast.map_or(0, |m| m.port())),
                    multicast: Some(options.multicast.is_some()),
                    multicast_group: options.multicast.and_then(|m| match m.ip() {
                        std::net::IpAddr::V4(v4) => Some(v4.octets()),
                        std::net::IpAddr::V6(_) => None,
                    }),
                }
                .encode()?,
            )
        }
        id::REQUEST_MODELDEF => {
            let bodies: Vec<RigidBodyDescription> = options
                .bodies
                .iter()
                .enumerate()
                .map(|(k, name)| RigidBodyDescription {
                    name: name.clone(),
                    id: k as i32 + 1,
                    parent_id: -1,
                    offset_m: [0.0; 3],
                    markers_m: vec![[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.025]],
                })
                .collect();
            Some(codec::encode_model_definitions(&bodies, options.version)?)
        }
        id::REQUEST => {
            let text = String::from_utf8_lossy(payload.split(|b| *b == 0).next().unwrap_or(&[])).into_owned();
            if text == "FrameRate" {
                Some(codec::message(
                    id::RESPONSE,
                    &(options.rate_hz as f32).to_le_bytes(),
                )?)
            } else {
                Some(codec::message(id::UNRECOGNIZED_REQUEST, &[])?)
            }
        }
        id::DISCONNECT => {
            shared
                .clients
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .retain(|c| *c != from);
            None
        }
        id::KEEPALIVE => None,
        _ => Some(codec::message(id::UNRECOGNIZED_REQUEST, &[])?),
    };
    if let Some(r) = reply {
        socket.send_to(&r, from).map_err(err)?;
    }
    Ok(())
}

impl NatNetTwin {
    /// Start answering on the command port.
    pub fn start(options: NatNetTwinOptions) -> NatNetResult<Self> {
        options.version.check()?;
        let socket = UdpSocket::bind(("127.0.0.1", options.command_port)).map_err(err)?;
        let address = socket.local_addr().map_err(err)?;
        let listener = socket.try_clone().map_err(err)?;
        listener
            .set_read_timeout(Some(Duration::from_millis(20)))
            .map_err(err)?;
        let shared = Arc::new(Shared {
            clients: Mutex::new(Vec::new()),
            stop: AtomicBool::new(false),
        });
        let (s, o) = (Arc::clone(&shared), options.clone());
        let thread = std::thread::Builder::new()
            .name("natnet-twin".into())
            .spawn(move || {
                let mut buf = vec![0u8; 65_536];
                while !s.stop.load(Ordering::Relaxed) {
                    if let Ok((n, from)) = listener.recv_from(&mut buf)
                        && let Err(e) = answer(&listener, &o, &s, &buf[..n], from)
                    {
                        log::warn!("NatNet twin: {e}");
                    }
                }
            })
            .map_err(err)?;
        Ok(Self {
            socket,
            address,
            options,
            shared,
            thread: Some(thread),
            frame_number: 0,
        })
    }

    /// The command port's address.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Clients connected so far.
    pub fn clients(&self) -> usize {
        self.shared.clients.lock().map_or(0, |c| c.len())
    }

    fn body(&self, id: i32, pose: Option<&Pose>) -> RigidBodyData {
        match pose {
            Some(p) => {
                let cal = &self.options.base_from_mocap;
                let inverse = cal.rotation().conjugate();
                let in_base = p.position_m + DVec3::from_array(self.options.centre_in_base_m);
                let in_mocap = inverse * (in_base - DVec3::from_array(cal.translation_m));
                let q = (inverse * p.rotation).normalize();
                RigidBodyData {
                    id,
                    position_m: in_mocap.as_vec3().to_array(),
                    orientation_xyzw: q.as_quat().to_array(),
                    mean_error_m: 0.0002,
                    tracking_valid: true,
                }
            }
            // Motive keeps the body in the frame with its tracking-valid bit cleared.
            None => RigidBodyData {
                id,
                position_m: [0.0; 3],
                orientation_xyzw: [0.0; 4],
                mean_error_m: 0.0,
                tracking_valid: false,
            },
        }
    }

    /// Send one tracker frame to every client (and the multicast group).
    pub fn send_frame(&mut self, frame: &TrackerFrame) -> NatNetResult<()> {
        self.frame_number += 1;
        let data = FrameOfData {
            frame_number: self.frame_number,
            rigid_bodies: vec![
                self.body(1, frame.interface.as_ref()),
                self.body(2, frame.pipette.as_ref()),
            ],
            timestamp_secs: frame.time_secs,
        };
        let datagram = codec::encode_frame(&data, self.options.version)?;
        let clients = self.shared.clients.lock().map(|c| c.clone()).unwrap_or_default();
        for c in clients.iter().copied().chain(self.options.multicast) {
            self.socket.send_to(&datagram, c).map_err(err)?;
        }
        Ok(())
    }

    /// Send a datagram of any kind (tests: unknown messages, damaged frames).
    pub fn send_raw(&self, datagram: &[u8]) -> NatNetResult<()> {
        let clients = self.shared.clients.lock().map(|c| c.clone()).unwrap_or_default();
        for c in clients {
            self.socket.send_to(datagram, c).map_err(err)?;
        }
        Ok(())
    }
}

impl Drop for NatNetTwin {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
