//! The NatNet client behind [`PoseTracker`]: connect on the command channel, read the server's
//! description and the model definitions (rigid-body names to ids), ask the frame rate, then
//! take frames of data (unicast on the command socket, or multicast on the data port), map the
//! two rigid bodies through the calibration into the workspace frame. An untracked body is a
//! dropout (`None`), never a pose at the origin.

use std::net::{Ipv4Addr, SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};

use super::codec::{
    self, FrameOfData, NatNetError, NatNetResult, RigidBodyData, Sender, ServerInfo, Version, id,
};
use super::config::NatNetConfig;
use crate::config::BenchConfig;
use crate::demonstration::{PoseTracker, TrackerFrame};
use crate::error::HwResult;
use crate::pose::Pose;

const MAX_DATAGRAM: usize = 65_536;

fn err(e: impl std::fmt::Display) -> NatNetError {
    NatNetError::Connection(e.to_string())
}

/// What the client knows of the stream, for the live view.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackingStatus {
    /// Frames taken.
    pub frames: u64,
    /// Frames in which the interface was not tracked.
    pub interface_dropouts: u64,
    /// Frames in which the pipette was not tracked.
    pub pipette_dropouts: u64,
    /// Whether each body was tracked in the newest frame.
    pub seen: [bool; 2],
    /// Datagrams skipped (other message types, or frames that failed to decode).
    pub skipped: u64,
}

/// A NatNet client.
#[derive(Debug)]
pub struct NatNetClient {
    name: String,
    cfg: NatNetConfig,
    centre_in_base_m: DVec3,
    command: UdpSocket,
    data: Option<UdpSocket>,
    server: SocketAddr,
    info: ServerInfo,
    version: Version,
    ids: [i32; 2],
    rate_hz: f64,
    last_keepalive: Instant,
    status: TrackingStatus,
    buf: Vec<u8>,
}

impl NatNetClient {
    /// Connect to the Motive named in `bench.mocap.natnet`.
    pub fn connect(bench: &BenchConfig) -> NatNetResult<Self> {
        let cfg = bench.mocap.natnet.clone();
        cfg.validate()?;
        let timeout = Duration::from_secs_f64(cfg.timeout_secs);
        let server = (cfg.server.as_str(), cfg.command_port)
            .to_socket_addrs()
            .map_err(|e| err(format!("resolving {}: {e}", cfg.server)))?
            .next()
            .ok_or_else(|| err(format!("{} resolved to nothing", cfg.server)))?;
        let local: SocketAddr = format!("{}:0", cfg.local_address)
            .parse()
            .map_err(|e| err(format!("mocap.natnet.local_address: {e}")))?;
        let command = UdpSocket::bind(local).map_err(|e| err(format!("binding the command socket: {e}")))?;
        command.set_read_timeout(Some(timeout)).map_err(err)?;
        let mut c = Self {
            name: format!("OptiTrack NatNet at {}", cfg.server),
            centre_in_base_m: DVec3::from_array(bench.workspace.centre_in_base_m),
            data: None,
            server,
            info: ServerInfo {
                sender: Sender {
                    name: String::new(),
                    app_version: Version::default(),
                    natnet_version: Version::default(),
                },
                clock_frequency_hz: None,
                data_port: None,
                multicast: None,
                multicast_group: None,
            },
            version: Version::default(),
            ids: [0; 2],
            rate_hz: bench.mocap.rate_hz,
            last_keepalive: Instant::now(),
            status: TrackingStatus::default(),
            buf: vec![0; MAX_DATAGRAM],
            command,
            cfg,
        };
        let me = Sender {
            name: "FABCO bench".into(),
            app_version: Version::new(0, 1),
            natnet_version: Version::new(4, 1),
        };
        c.send(&codec::encode_connect(&me, Version::default())?)?;
        let info = c.await_reply(id::SERVERINFO)?;
        c.info = ServerInfo::decode(&info)?;
        c.version = c.info.sender.natnet_version;
        c.version.check()?;
        c.send(&codec::message(id::REQUEST_MODELDEF, &[])?)?;
        let defs = c.await_reply(id::MODELDEF)?;
        let bodies = codec::decode_model_definitions(&defs, c.version)?;
        for (k, name) in [&c.cfg.interface_body, &c.cfg.pipette_body]
            .into_iter()
            .enumerate()
        {
            c.ids[k] = bodies.iter().find(|b| &b.name == name).map(|b| b.id).ok_or_else(|| {
                err(format!(
                    "Motive streams no rigid body named `{name}` (it has: {}); name it so in Motive or in mocap.natnet",
                    bodies.iter().map(|b| b.name.as_str()).collect::<Vec<_>>().join(", ")
                ))
            })?;
        }
        let mut request = b"FrameRate".to_vec();
        request.push(0);
        c.send(&codec::message(id::REQUEST, &request)?)?;
        if let Ok(r) = c.await_reply(id::RESPONSE)
            && r.len() == 4
        {
            let hz = f32::from_le_bytes([r[0], r[1], r[2], r[3]]);
            if hz.is_finite() && hz > 0.0 {
                c.rate_hz = f64::from(hz);
            }
        }
        if c.cfg.multicast {
            c.join_multicast(timeout)?;
        }
        Ok(c)
    }

    fn join_multicast(&mut self, timeout: Duration) -> NatNetResult<()> {
        let group: Ipv4Addr = self
            .cfg
            .multicast_group
            .parse()
            .map_err(|e| err(format!("mocap.natnet.multicast_group: {e}")))?;
        let local: Ipv4Addr = self
            .cfg
            .local_address
            .parse()
            .map_err(|e| err(format!("mocap.natnet.local_address: {e}")))?;
        let port = self
            .info
            .data_port
            .filter(|p| *p != 0)
            .unwrap_or(self.cfg.data_port);
        let s = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, port))
            .map_err(|e| err(format!("binding the data port {port}: {e}")))?;
        s.join_multicast_v4(&group, &local)
            .map_err(|e| err(format!("joining {group} on {local}: {e}")))?;
        s.set_read_timeout(Some(timeout)).map_err(err)?;
        self.data = Some(s);
        Ok(())
    }

    fn send(&self, datagram: &[u8]) -> NatNetResult<()> {
        self.command
            .send_to(datagram, self.server)
            .map(|_| ())
            .map_err(|e| err(format!("sending to {}: {e}", self.server)))
    }

    /// The next datagram of type `want` on the command socket (frames in between are skipped).
    fn await_reply(&mut self, want: u16) -> NatNetResult<Vec<u8>> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.cfg.timeout_secs);
        loop {
            let n = match self.command.recv_from(&mut self.buf) {
                Ok((n, _)) => n,
                Err(e) => return Err(err(format!("no answer from Motive at {} ({e})", self.server))),
            };
            match codec::split(&self.buf[..n]) {
                Ok((got, payload)) if got == want => return Ok(payload.to_vec()),
                Ok((id::UNRECOGNIZED_REQUEST, _)) if want == id::RESPONSE => {
                    return Err(err("Motive did not recognise the request"));
                }
                _ => self.status.skipped += 1,
            }
            if Instant::now() > deadline {
                return Err(err(format!("Motive did not answer message {want}")));
            }
        }
    }

    /// The server's description.
    pub fn server_info(&self) -> &ServerInfo {
        &self.info
    }

    /// The bitstream version in use.
    pub fn version(&self) -> Version {
        self.version
    }

    /// The streaming ids of the interface and the pipette.
    pub fn body_ids(&self) -> [i32; 2] {
        self.ids
    }

    /// What the stream looked like so far.
    pub fn status(&self) -> &TrackingStatus {
        &self.status
    }

    /// Discard every datagram already waiting (frames from before a move), returning how many.
    pub fn drain(&mut self) -> NatNetResult<usize> {
        let socket = self.data.as_ref().unwrap_or(&self.command);
        socket.set_nonblocking(true).map_err(err)?;
        let mut n = 0;
        while socket.recv_from(&mut self.buf).is_ok() {
            n += 1;
        }
        socket.set_nonblocking(false).map_err(err)?;
        Ok(n)
    }

    /// The next frame of data, decoded.
    pub fn next_data_frame(&mut self) -> NatNetResult<FrameOfData> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.cfg.timeout_secs);
        loop {
            if !self.cfg.multicast && self.last_keepalive.elapsed() > Duration::from_secs(1) {
                self.send(&codec::message(id::KEEPALIVE, &[])?)?;
                self.last_keepalive = Instant::now();
            }
            let socket = self.data.as_ref().unwrap_or(&self.command);
            let n = match socket.recv_from(&mut self.buf) {
                Ok((n, _)) => n,
                Err(e) => {
                    return Err(err(format!(
                        "no frame from Motive for {:.1} s ({e}): is it streaming?",
                        self.cfg.timeout_secs
                    )));
                }
            };
            let frame = codec::split(&self.buf[..n]).and_then(|(kind, payload)| match kind {
                id::FRAMEOFDATA => codec::decode_frame(payload, self.version).map(Some),
                _ => Ok(None),
            });
            match frame {
                Ok(Some(f)) => return Ok(f),
                Ok(None) => self.status.skipped += 1,
                Err(e) => {
                    self.status.skipped += 1;
                    log::warn!("{}: skipped a datagram: {e}", self.name);
                }
            }
            if Instant::now() > deadline {
                return Err(err("Motive sends no frame of data"));
            }
        }
    }

    fn workspace_pose(&self, b: &RigidBodyData) -> Option<Pose> {
        if !b.tracking_valid {
            return None;
        }
        let p = DVec3::new(
            f64::from(b.position_m[0]),
            f64::from(b.position_m[1]),
            f64::from(b.position_m[2]),
        );
        let [x, y, z, w] = b.orientation_xyzw.map(f64::from);
        let q = DQuat::from_xyzw(x, y, z, w);
        let cal = &self.cfg.base_from_mocap;
        let pose = Pose {
            position_m: cal.apply(p) - self.centre_in_base_m,
            rotation: (cal.rotation() * q).normalize(),
        };
        // A NaN or zero quaternion is an untracked body, not a pose.
        let unit = (q.length() - 1.0).abs() < 1e-3;
        (unit && pose.validate().is_ok()).then_some(pose)
    }

    /// A decoded frame as the bench's tracker frame.
    pub fn tracker_frame(&mut self, f: &FrameOfData) -> TrackerFrame {
        let find = |id: i32| f.rigid_bodies.iter().find(|b| b.id == id);
        let interface = find(self.ids[0]).and_then(|b| self.workspace_pose(b));
        let pipette = find(self.ids[1]).and_then(|b| self.workspace_pose(b));
        self.status.frames += 1;
        self.status.seen = [interface.is_some(), pipette.is_some()];
        self.status.interface_dropouts += u64::from(interface.is_none());
        self.status.pipette_dropouts += u64::from(pipette.is_none());
        TrackerFrame {
            time_secs: f.timestamp_secs,
            interface,
            pipette,
            // The finger opening comes from the interface's encoder, not from Motive.
            gripper_opening_m: None,
        }
    }
}

impl PoseTracker for NatNetClient {
    fn name(&self) -> &str {
        &self.name
    }

    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn next_frame(&mut self) -> HwResult<Option<TrackerFrame>> {
        let f = self.next_data_frame()?;
        Ok(Some(self.tracker_frame(&f)))
    }
}

impl Drop for NatNetClient {
    fn drop(&mut self) {
        if let Ok(bye) = codec::message(id::DISCONNECT, &[]) {
            let _ = self.command.send_to(&bye, self.server);
        }
    }
}
