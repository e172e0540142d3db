//! A twin of the RH-P12-RN(A) on a pseudo-terminal: it answers ping, read and write of its
//! control table as the gripper does (status packets with CRC; a damaged packet gets a CRC
//! error status; the EEPROM area is written only with the torque off) and moves its present
//! position toward the goal while torque is on. The EEPROM holds what a bus scan and the
//! driver read: model number, firmware version, id, baud rate, return delay, operating mode,
//! protocol type, temperature and position limits.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use super::dynamixel::{self, Packet};
use super::rh_p12_rn::{
    BAUD_RATE_ADDR, EEPROM_END, FIRMWARE_VERSION_ADDR, GOAL_POSITION, ID_ADDR, MAX_POSITION_LIMIT_ADDR,
    MIN_POSITION_LIMIT_ADDR, MODEL_NUMBER_ADDR, OPERATING_MODE_ADDR, PRESENT_POSITION, PROTOCOL_TYPE_ADDR,
    RETURN_DELAY_ADDR, TEMPERATURE_LIMIT_ADDR, TORQUE_ENABLE,
};
use super::{GripperError, GripperResult};
use crate::serial::PtyMaster;

/// Model number the twin reports (that of the RH-P12-RN(A)).
pub const MODEL_NUMBER: u16 = 35_073;
/// Firmware version the twin reports (in the ping status and at address 6).
pub const FIRMWARE_VERSION: u8 = 1;
/// The twin's position limits, ticks (the fingers' range: open 0, closed 1150).
pub const POSITION_LIMITS: (i32, i32) = (0, 1150);
/// How fast the twin's fingers move, ticks per second.
pub const SPEED_TICKS_PER_S: f64 = 2000.0;

/// The control table at power-on: the EEPROM filled, the RAM zero.
fn initial_table(id: u8) -> Vec<u8> {
    let mut b = vec![0u8; 1024];
    let mut put = |a: u16, bytes: &[u8]| b[a as usize..a as usize + bytes.len()].copy_from_slice(bytes);
    put(MODEL_NUMBER_ADDR, &MODEL_NUMBER.to_le_bytes());
    put(FIRMWARE_VERSION_ADDR, &[FIRMWARE_VERSION]);
    put(ID_ADDR, &[id]);
    put(BAUD_RATE_ADDR, &[1]);
    put(RETURN_DELAY_ADDR, &[250]);
    put(OPERATING_MODE_ADDR, &[5]);
    put(PROTOCOL_TYPE_ADDR, &[2]);
    put(TEMPERATURE_LIMIT_ADDR, &[80]);
    put(MAX_POSITION_LIMIT_ADDR, &POSITION_LIMITS.1.to_le_bytes());
    put(MIN_POSITION_LIMIT_ADDR, &POSITION_LIMITS.0.to_le_bytes());
    b
}

struct Table {
    bytes: Vec<u8>,
    moved_at: Instant,
    position: f64,
}

impl Table {
    fn i32_at(&self, a: u16) -> i32 {
        let a = a as usize;
        i32::from_le_bytes([
            self.bytes[a],
            self.bytes[a + 1],
            self.bytes[a + 2],
            self.bytes[a + 3],
        ])
    }

    fn advance(&mut self) {
        let dt = self.moved_at.elapsed().as_secs_f64();
        self.moved_at = Instant::now();
        if self.bytes[TORQUE_ENABLE as usize] == 1 {
            let goal = f64::from(self.i32_at(GOAL_POSITION));
            let step = SPEED_TICKS_PER_S * dt;
            self.position += (goal - self.position).clamp(-step, step);
        }
        let p = (self.position.round() as i32).to_le_bytes();
        let a = PRESENT_POSITION as usize;
        self.bytes[a..a + 4].copy_from_slice(&p);
    }
}

/// A running gripper twin.
pub struct GripperTwin {
    slave: std::path::PathBuf,
    stop: Arc<AtomicBool>,
    table: Arc<Mutex<Table>>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for GripperTwin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GripperTwin")
            .field("slave", &self.slave)
            .finish_non_exhaustive()
    }
}

fn answer(id: u8, p: &Packet, table: &mut Table) -> Option<Packet> {
    if p.id != id || p.instruction == dynamixel::STATUS {
        return None;
    }
    table.advance();
    let addr = |p: &Packet| {
        p.params
            .get(..2)
            .map(|a| u16::from_le_bytes([a[0], a[1]]) as usize)
    };
    Some(match p.instruction {
        dynamixel::PING => Packet::status(
            id,
            0,
            vec![
                MODEL_NUMBER.to_le_bytes()[0],
                MODEL_NUMBER.to_le_bytes()[1],
                FIRMWARE_VERSION,
            ],
        ),
        dynamixel::READ => match (addr(p), p.params.get(2..4)) {
            (Some(a), Some(l)) => {
                let n = u16::from_le_bytes([l[0], l[1]]) as usize;
                match table.bytes.get(a..a + n) {
                    Some(data) => Packet::status(id, 0, data.to_vec()),
                    None => Packet::status(id, 7, Vec::new()),
                }
            }
            _ => Packet::status(id, 5, Vec::new()),
        },
        dynamixel::WRITE => match addr(p) {
            // The EEPROM is locked while the torque is on (an access error, as the unit answers).
            Some(a) if a < EEPROM_END as usize && table.bytes[TORQUE_ENABLE as usize] == 1 => {
                Packet::status(id, 7, Vec::new())
            }
            Some(a) if a + p.params.len() - 2 <= table.bytes.len() => {
                table.bytes[a..a + p.params.len() - 2].copy_from_slice(&p.params[2..]);
                Packet::status(id, 0, Vec::new())
            }
            Some(_) => Packet::status(id, 7, Vec::new()),
            None => Packet::status(id, 5, Vec::new()),
        },
        _ => Packet::status(id, 2, Vec::new()),
    })
}

impl GripperTwin {
    /// Start a twin answering as DYNAMIXEL `id`.
    pub fn start(id: u8) -> GripperResult<Self> {
        let mut pty = PtyMaster::open()?;
        let slave = pty.slave_path().to_path_buf();
        let stop = Arc::new(AtomicBool::new(false));
        let table = Arc::new(Mutex::new(Table {
            bytes: initial_table(id),
            moved_at: Instant::now(),
            position: 0.0,
        }));
        let (s, t) = (Arc::clone(&stop), Arc::clone(&table));
        let thread = std::thread::Builder::new()
            .name("gripper-twin".into())
            .spawn(move || {
                let mut pending = Vec::new();
                let mut buf = [0u8; 256];
                while !s.load(Ordering::Relaxed) {
                    match pty.read_some(&mut buf) {
                        Ok(n) => pending.extend_from_slice(&buf[..n]),
                        Err(e) => {
                            log::warn!("gripper twin: {e}");
                            return;
                        }
                    }
                    loop {
                        let (decoded, used) = dynamixel::decode(&pending);
                        pending.drain(..used);
                        let reply = match decoded {
                            Ok(Some(p)) => {
                                let mut table = t.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                                answer(id, &p, &mut table)
                            }
                            Ok(None) => break,
                            Err(_) => Some(Packet::status(id, 3, Vec::new())),
                        };
                        if let Some(r) = reply
                            && pty.write_all(&r.encode()).is_err()
                        {
                            return;
                        }
                    }
                }
            })
            .map_err(|e| GripperError::Twin(format!("spawning its thread: {e}")))?;
        Ok(Self {
            slave,
            stop,
            table,
            thread: Some(thread),
        })
    }

    /// The path the driver opens.
    pub fn port(&self) -> &std::path::Path {
        &self.slave
    }

    /// The twin's goal register, ticks.
    pub fn goal_position(&self) -> i32 {
        self.table.lock().map_or(0, |t| t.i32_at(GOAL_POSITION))
    }
}

impl Drop for GripperTwin {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
