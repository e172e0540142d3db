//! A digital twin of the UR5e's controller on loopback: an RTDE server, a script-port
//! listener and a dashboard server backed by [`crate::SimArm`], so that [`crate::ur::UrArm`]
//! runs end to end without a robot (`fabco twin` runs one; tests start one per test on free
//! ports).
//!
//! What it is and is not:
//! * RTDE: protocol version 2 only; the outputs it knows are `timestamp`, `actual_TCP_pose`,
//!   `actual_TCP_speed`, `actual_q`, `robot_mode`, `safety_mode`, `runtime_state`,
//!   `speed_scaling` and the 48 integer and double registers of each kind; any other name is
//!   refused with `NOT_FOUND`, as the controller does. Inputs: the integer and double input
//!   registers; a second client writing inputs gets `IN_USE`. Data packages come at the
//!   simulator's servo rate whatever frequency is asked (a text message says so).
//! * The script port runs only this project's control program
//!   ([`crate::ur::program`]), by its register protocol: it does not interpret URScript. Any
//!   other program is ignored (logged). `movel` is instant in the twin.
//! * Clock: [`TwinClock::RealTime`] ticks the arm every servo period on its own thread (what
//!   `fabco twin` runs); [`TwinClock::Stepped`] ticks once per input package, so a client that
//!   answers each data package with its inputs sees a deterministic, simulated-time arm.
//! * Faults to inject: a protective stop (or any safety mode), dropped connections, a powered
//!   off arm; the watchdog runs as the program's does.

mod dashboard_server;
mod rtde_server;
mod script_port;
pub mod state;

use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub use state::TwinState;

use crate::config::BenchConfig;
use crate::error::{HwError, HwResult};
use crate::ur::UrError;
use crate::ur::modes::SafetyMode;
use crate::ur::rtde::ControllerVersion;

/// How the twin's time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwinClock {
    /// One servo tick per servo period of wall-clock time.
    RealTime,
    /// One servo tick per input data package (deterministic, for tests).
    Stepped,
}

/// Where and how the twin serves.
#[derive(Debug, Clone)]
pub struct TwinOptions {
    /// Address to bind (loopback by default).
    pub host: IpAddr,
    /// RTDE port; 0 picks a free one.
    pub rtde_port: u16,
    /// Script port; 0 picks a free one.
    pub script_port: u16,
    /// Dashboard port; 0 picks a free one.
    pub dashboard_port: u16,
    /// The clock (default: stepped, deterministic).
    pub clock: TwinClock,
    /// The version the twin reports.
    pub controller_version: ControllerVersion,
    /// How long every dashboard reply (its greeting included) and every RTDE handshake reply
    /// waits: a slow controller or network, for testing that callers do not block on it.
    pub reply_delay: Duration,
}

impl Default for TwinOptions {
    fn default() -> Self {
        Self {
            host: IpAddr::V4(Ipv4Addr::LOCALHOST),
            rtde_port: 0,
            script_port: 0,
            dashboard_port: 0,
            clock: TwinClock::Stepped,
            controller_version: ControllerVersion {
                major: 5,
                minor: 15,
                bugfix: 0,
                build: 0,
            },
            reply_delay: Duration::ZERO,
        }
    }
}

impl TwinOptions {
    /// Loopback, free ports, the real-time clock (what a benchmark of timing needs).
    pub fn default_real_time() -> Self {
        Self {
            clock: TwinClock::RealTime,
            ..Self::default()
        }
    }
}

/// The addresses the twin listens on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TwinAddresses {
    /// RTDE.
    pub rtde: SocketAddr,
    /// Script port.
    pub script: SocketAddr,
    /// Dashboard.
    pub dashboard: SocketAddr,
}

/// What the server threads share.
#[derive(Debug)]
pub(crate) struct Shared {
    pub(crate) state: Mutex<TwinState>,
    pub(crate) ticked: Condvar,
    pub(crate) stop: AtomicBool,
    /// Bumped to drop every RTDE connection.
    pub(crate) drop_generation: AtomicU64,
    pub(crate) next_connection: AtomicU64,
    pub(crate) clock: TwinClock,
    pub(crate) version: ControllerVersion,
    pub(crate) reply_delay: Duration,
}

impl Shared {
    pub(crate) fn lock(&self) -> MutexGuard<'_, TwinState> {
        // A panicked server thread must not take the twin down with it.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// A running twin; dropping it stops its threads.
#[derive(Debug)]
pub struct UrTwin {
    addresses: TwinAddresses,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
}

fn bind(host: IpAddr, port: u16, what: &str) -> HwResult<TcpListener> {
    let l = TcpListener::bind((host, port)).map_err(|e| {
        HwError::Ur(UrError::Connection(format!(
            "twin: binding the {what} port {host}:{port}: {e}"
        )))
    })?;
    l.set_nonblocking(true)
        .map_err(|e| HwError::Ur(UrError::Connection(format!("twin: {what} listener: {e}"))))?;
    Ok(l)
}

fn spawn(name: &str, f: impl FnOnce() + Send + 'static) -> HwResult<JoinHandle<()>> {
    std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(f)
        .map_err(|e| HwError::Ur(UrError::Connection(format!("twin: spawning {name}: {e}"))))
}

/// Accept connections until the twin stops; each one is served on its own thread.
pub(crate) fn accept_loop(
    shared: &Arc<Shared>,
    listener: &TcpListener,
    what: &'static str,
    serve: fn(&Arc<Shared>, std::net::TcpStream),
) {
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                log::debug!("UR twin: {what} connection from {peer}");
                let _ = stream.set_nonblocking(false);
                let s = Arc::clone(shared);
                let name = format!("ur-twin-{what}-conn");
                if let Err(e) = std::thread::Builder::new()
                    .name(name)
                    .spawn(move || serve(&s, stream))
                {
                    log::warn!("UR twin: cannot serve a {what} connection: {e}");
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(2))
            }
            Err(e) => {
                log::warn!("UR twin: {what} accept: {e}");
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
}

impl UrTwin {
    /// Start the twin's servers (and, in real time, its clock).
    pub fn start(bench: &BenchConfig, options: &TwinOptions) -> HwResult<Self> {
        let shared = Arc::new(Shared {
            state: Mutex::new(TwinState::new(bench)?),
            ticked: Condvar::new(),
            stop: AtomicBool::new(false),
            drop_generation: AtomicU64::new(0),
            next_connection: AtomicU64::new(1),
            clock: options.clock,
            version: options.controller_version,
            reply_delay: options.reply_delay,
        });
        let rtde = bind(options.host, options.rtde_port, "RTDE")?;
        let script = bind(options.host, options.script_port, "script")?;
        let dashboard = bind(options.host, options.dashboard_port, "dashboard")?;
        let local = |l: &TcpListener| {
            l.local_addr()
                .map_err(|e| HwError::Ur(UrError::Connection(format!("twin: local address: {e}"))))
        };
        let addresses = TwinAddresses {
            rtde: local(&rtde)?,
            script: local(&script)?,
            dashboard: local(&dashboard)?,
        };
        let mut threads = Vec::new();
        let s = Arc::clone(&shared);
        threads.push(spawn("ur-twin-rtde", move || {
            accept_loop(&s, &rtde, "rtde", rtde_server::serve)
        })?);
        let s = Arc::clone(&shared);
        threads.push(spawn("ur-twin-script", move || {
            accept_loop(&s, &script, "script", script_port::serve)
        })?);
        let s = Arc::clone(&shared);
        threads.push(spawn("ur-twin-dashboard", move || {
            accept_loop(&s, &dashboard, "dashboard", dashboard_server::serve)
        })?);
        if options.clock == TwinClock::RealTime {
            let s = Arc::clone(&shared);
            threads.push(spawn("ur-twin-clock", move || real_time_clock(&s))?);
        }
        Ok(Self {
            addresses,
            shared,
            threads,
        })
    }

    /// Where it listens.
    pub fn addresses(&self) -> TwinAddresses {
        self.addresses
    }

    /// A bench configuration that points the UR driver at this twin.
    pub fn bench_config(&self, bench: &BenchConfig) -> BenchConfig {
        let mut b = bench.clone();
        b.robot.kind = crate::config::RobotKind::Ur5e;
        let u = &mut b.robot.ur5e;
        u.host = self.addresses.rtde.ip().to_string();
        u.rtde_port = self.addresses.rtde.port();
        u.script_port = self.addresses.script.port();
        u.dashboard_port = self.addresses.dashboard.port();
        u.rtde_frequency_hz = (1.0 / bench.arm.servo_period_secs).min(500.0);
        b
    }

    /// Look at or change the controller's state.
    pub fn with_state<T>(&self, f: impl FnOnce(&mut TwinState) -> T) -> T {
        f(&mut self.shared.lock())
    }

    /// Inject a protective stop (or any other safety mode).
    pub fn inject_safety_stop(&self, mode: SafetyMode) {
        self.shared.lock().safety_stop(mode);
    }

    /// Drop every RTDE connection (a cable pulled).
    pub fn drop_connections(&self) {
        self.shared.drop_generation.fetch_add(1, Ordering::SeqCst);
    }
}

fn real_time_clock(shared: &Shared) {
    let period = Duration::from_secs_f64(shared.lock().servo_period_secs());
    let start = Instant::now();
    let mut ticks: u32 = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        ticks = ticks.wrapping_add(1);
        let due = start + period * ticks;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        shared.lock().tick();
        shared.ticked.notify_all();
    }
}

impl Drop for UrTwin {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.drop_connections();
        self.shared.ticked.notify_all();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
