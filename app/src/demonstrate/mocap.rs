//! Demonstrations from the real motion capture (OptiTrack over NatNet): a named thread reads
//! frames continuously, so the window shows which bodies are tracked before a take starts;
//! during a take the frames go to the recording with their times rebased to its start. When
//! the bench has the interface's finger encoder, a second thread reads it and every frame
//! carries its newest opening.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};

use fabco_hw::calibration::BaseFromMocap;
use fabco_hw::natnet::NatNetClient;
use fabco_hw::{BenchConfig, Demonstration, HwError, PoseTracker, TaskStart, TrackerFrame};
use fabco_learning::FeasibilityReport;

use super::source::{DemonstrationSource, LiveTracking, SourceError, TeleopInput};

/// Frames waiting for the UI at most (a few seconds at 120 Hz).
const QUEUE_FRAMES: usize = 2048;

/// The live motion-capture source.
pub struct MocapSource {
    name: String,
    rate_hz: f64,
    base_from_mocap: BaseFromMocap,
    frames: Receiver<TrackerFrame>,
    recording: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    tracking: Arc<Mutex<LiveTracking>>,
    t0: Option<f64>,
}

impl std::fmt::Debug for MocapSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MocapSource")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl MocapSource {
    /// Connect to Motive as the bench configuration says and start reading.
    pub fn connect(bench: &BenchConfig) -> Result<Self, SourceError> {
        let mut client = NatNetClient::connect(bench).map_err(HwError::from)?;
        let opening = Arc::new(Mutex::new(None::<f64>));
        if bench.encoder.enabled {
            let mut encoder =
                fabco_hw::encoder::FingerEncoder::open(&bench.encoder).map_err(HwError::from)?;
            let latest = Arc::clone(&opening);
            std::thread::Builder::new()
                .name("encoder-reader".into())
                .spawn(move || {
                    loop {
                        let r = encoder.next_reading();
                        let Ok(mut o) = latest.lock() else { return };
                        match r {
                            Ok(r) => *o = Some(r.opening_m),
                            // No encoder line for a while: no opening rather than a stale one.
                            Err(e) => {
                                log::warn!("finger encoder: {e}");
                                *o = None;
                            }
                        }
                    }
                })
                .map_err(|e| SourceError::Unavailable(format!("starting the encoder reader: {e}")))?;
        }
        let name = client.name().to_owned();
        let rate_hz = client.rate_hz();
        let (tx, rx) = sync_channel(QUEUE_FRAMES);
        let recording = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let tracking = Arc::new(Mutex::new(LiveTracking::default()));
        let (r, s, t) = (Arc::clone(&recording), Arc::clone(&stop), Arc::clone(&tracking));
        let o = Arc::clone(&opening);
        std::thread::Builder::new()
            .name("natnet-reader".into())
            .spawn(move || {
                while !s.load(Ordering::Relaxed) {
                    let frame = client.next_frame();
                    let mut live = t.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    match frame {
                        Ok(Some(mut f)) => {
                            f.gripper_opening_m = o.lock().ok().and_then(|v| *v);
                            let st = client.status();
                            live.seen = st.seen;
                            live.frames = st.frames;
                            live.dropouts = [st.interface_dropouts, st.pipette_dropouts];
                            live.error = None;
                            drop(live);
                            if r.load(Ordering::Relaxed) {
                                match tx.try_send(f) {
                                    Ok(()) | Err(TrySendError::Full(_)) => {}
                                    Err(TrySendError::Disconnected(_)) => return,
                                }
                            }
                        }
                        Ok(None) => return,
                        Err(e) => {
                            live.seen = [false, false];
                            live.error = Some(e.to_string());
                        }
                    }
                }
            })
            .map_err(|e| SourceError::Unavailable(format!("starting the motion-capture reader: {e}")))?;
        Ok(Self {
            name,
            rate_hz,
            base_from_mocap: bench.mocap.natnet.base_from_mocap,
            frames: rx,
            recording,
            stop,
            tracking,
            t0: None,
        })
    }
}

impl DemonstrationSource for MocapSource {
    fn label(&self) -> String {
        format!("motion capture ({})", self.name)
    }

    fn tracker_name(&self) -> &str {
        &self.name
    }

    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn begin(&mut self, _start: &TaskStart, _seed: u64) -> Result<(), SourceError> {
        // A person starts where they are: the start pose is the simulator's business.
        while self.frames.try_recv().is_ok() {}
        self.t0 = None;
        self.recording.store(true, Ordering::Relaxed);
        Ok(())
    }

    fn poll(&mut self, _t_secs: f64, _input: &TeleopInput) -> Result<Vec<TrackerFrame>, SourceError> {
        let mut out = Vec::new();
        while let Ok(mut f) = self.frames.try_recv() {
            let t0 = *self.t0.get_or_insert(f.time_secs);
            f.time_secs -= t0;
            out.push(f);
        }
        Ok(out)
    }

    fn ended(&self) -> bool {
        false
    }

    fn after_decision(&mut self, _demonstration: &Demonstration, _shown: Option<&FeasibilityReport>) {
        self.recording.store(false, Ordering::Relaxed);
    }

    fn tracking(&self) -> Option<LiveTracking> {
        self.tracking.lock().ok().map(|t| t.clone())
    }

    fn base_from_mocap(&self) -> Option<BaseFromMocap> {
        Some(self.base_from_mocap)
    }
}

impl Drop for MocapSource {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
