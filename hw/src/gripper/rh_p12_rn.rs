//! The ROBOTIS RH-P12-RN(A) gripper on DYNAMIXEL Protocol 2.0: torque, goal and present
//! position. Addresses from the RH-P12-RN(A) control table of the ROBOTIS e-manual (check them
//! against the unit's firmware before the first run): torque enable 512 (1 byte), goal position
//! 564 (4 bytes), present position 580 (4 bytes); model number at 0.

use std::path::Path;
use std::time::{Duration, Instant};

use super::dynamixel::{self, Packet};
use super::{Gripper, GripperConfig, GripperError, GripperResult};
use crate::serial::SerialLine;

/// Model number, 2 bytes (EEPROM).
pub const MODEL_NUMBER_ADDR: u16 = 0;
/// Firmware version, 1 byte (EEPROM).
pub const FIRMWARE_VERSION_ADDR: u16 = 6;
/// ID, 1 byte (EEPROM).
pub const ID_ADDR: u16 = 7;
/// Baud rate code, 1 byte (EEPROM; 1 = 57600 bps).
pub const BAUD_RATE_ADDR: u16 = 8;
/// Return delay time, 1 byte, units of 2 µs (EEPROM).
pub const RETURN_DELAY_ADDR: u16 = 9;
/// Operating mode, 1 byte (EEPROM; 5 = current-based position control).
pub const OPERATING_MODE_ADDR: u16 = 11;
/// Protocol type, 1 byte (EEPROM; 2 = Protocol 2.0).
pub const PROTOCOL_TYPE_ADDR: u16 = 13;
/// Temperature limit, 1 byte, °C (EEPROM).
pub const TEMPERATURE_LIMIT_ADDR: u16 = 31;
/// Max position limit, 4 bytes, ticks (EEPROM).
pub const MAX_POSITION_LIMIT_ADDR: u16 = 48;
/// Min position limit, 4 bytes, ticks (EEPROM).
pub const MIN_POSITION_LIMIT_ADDR: u16 = 52;
/// End of the EEPROM area: it is written only with the torque off.
pub const EEPROM_END: u16 = 64;
/// Torque enable, 1 byte.
pub const TORQUE_ENABLE: u16 = 512;
/// Goal position, 4 bytes, ticks.
pub const GOAL_POSITION: u16 = 564;
/// Present position, 4 bytes, ticks.
pub const PRESENT_POSITION: u16 = 580;

/// What the EEPROM says about the unit (read as a bus scan reads it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GripperIdentity {
    /// Model number (35073 for the RH-P12-RN(A)).
    pub model_number: u16,
    /// Firmware version.
    pub firmware_version: u8,
    /// DYNAMIXEL id.
    pub id: u8,
    /// Baud rate code.
    pub baud_rate_code: u8,
    /// Operating mode.
    pub operating_mode: u8,
    /// Position limits, ticks: (min, max).
    pub position_limits: (i32, i32),
}

fn unexpected(what: String) -> GripperError {
    GripperError::UnexpectedStatus(what)
}

/// The gripper driver.
#[derive(Debug)]
pub struct RhP12Rn {
    line: SerialLine,
    cfg: GripperConfig,
    name: String,
    pending: Vec<u8>,
}

impl RhP12Rn {
    /// Open the serial line and ping the gripper.
    pub fn open(cfg: &GripperConfig) -> GripperResult<Self> {
        cfg.validate()?;
        let line = SerialLine::open(
            Path::new(&cfg.port),
            cfg.baud,
            Duration::from_secs_f64(cfg.timeout_secs),
        )?;
        let mut g = Self {
            name: format!("RH-P12-RN(A) id {} on {}", cfg.id, cfg.port),
            line,
            cfg: cfg.clone(),
            pending: Vec::new(),
        };
        g.line.flush_input()?;
        g.ping()?;
        Ok(g)
    }

    /// One instruction, its status back (checked: id, error byte).
    fn transact(&mut self, p: &Packet) -> GripperResult<Packet> {
        self.line.write_all(&p.encode())?;
        let deadline = Instant::now() + Duration::from_secs_f64(self.cfg.timeout_secs);
        let mut buf = [0u8; 256];
        loop {
            let (decoded, used) = dynamixel::decode(&self.pending);
            self.pending.drain(..used);
            match decoded {
                Ok(Some(s)) if s.instruction == dynamixel::STATUS && s.id == self.cfg.id => {
                    if s.error & 0x7F != 0 {
                        return Err(GripperError::Status(dynamixel::error_text(s.error)));
                    }
                    return Ok(s);
                }
                Ok(Some(_)) => continue,
                Ok(None) => {}
                Err(e) => return Err(e),
            }
            if Instant::now() > deadline {
                return Err(GripperError::NoStatus {
                    id: self.cfg.id,
                    port: self.cfg.port.clone(),
                    timeout_secs: self.cfg.timeout_secs,
                });
            }
            let n = self.line.read_some(&mut buf)?;
            self.pending.extend_from_slice(&buf[..n]);
        }
    }

    /// Ping: the model number.
    pub fn ping(&mut self) -> GripperResult<u16> {
        let s = self.transact(&Packet::instruction(self.cfg.id, dynamixel::PING, Vec::new()))?;
        match s.params.as_slice() {
            [lo, hi, ..] => Ok(u16::from_le_bytes([*lo, *hi])),
            _ => Err(unexpected("a ping status without the model number".into())),
        }
    }

    /// Goal position in ticks; outside the configured bounds it is refused and nothing is sent.
    pub fn set_goal_position(&mut self, ticks: i32) -> GripperResult<()> {
        let (lo, hi) = (self.cfg.open_position, self.cfg.closed_position);
        if !(lo..=hi).contains(&ticks) {
            return Err(GripperError::Refused(format!(
                "goal position {ticks} is outside [{lo}, {hi}]"
            )));
        }
        self.transact(&dynamixel::write(
            self.cfg.id,
            GOAL_POSITION,
            &ticks.to_le_bytes(),
        ))
        .map(|_| ())
    }

    /// The EEPROM's identity and limits, in one read of its first 56 bytes.
    pub fn identity(&mut self) -> GripperResult<GripperIdentity> {
        let s = self.transact(&dynamixel::read(self.cfg.id, MODEL_NUMBER_ADDR, 56))?;
        let b = s.params.as_slice();
        if b.len() != 56 {
            return Err(unexpected(format!(
                "an EEPROM read of {} bytes instead of 56",
                b.len()
            )));
        }
        let u8_at = |a: u16| b[a as usize];
        let i32_at = |a: u16| {
            let a = a as usize;
            i32::from_le_bytes([b[a], b[a + 1], b[a + 2], b[a + 3]])
        };
        Ok(GripperIdentity {
            model_number: u16::from_le_bytes([b[0], b[1]]),
            firmware_version: u8_at(FIRMWARE_VERSION_ADDR),
            id: u8_at(ID_ADDR),
            baud_rate_code: u8_at(BAUD_RATE_ADDR),
            operating_mode: u8_at(OPERATING_MODE_ADDR),
            position_limits: (i32_at(MIN_POSITION_LIMIT_ADDR), i32_at(MAX_POSITION_LIMIT_ADDR)),
        })
    }

    /// Present position, ticks.
    pub fn present_position(&mut self) -> GripperResult<i32> {
        let s = self.transact(&dynamixel::read(self.cfg.id, PRESENT_POSITION, 4))?;
        match s.params.as_slice() {
            [a, b, c, d] => Ok(i32::from_le_bytes([*a, *b, *c, *d])),
            other => Err(unexpected(format!("present position of {} bytes", other.len()))),
        }
    }
}

impl Gripper for RhP12Rn {
    fn name(&self) -> &str {
        &self.name
    }

    fn set_torque(&mut self, on: bool) -> GripperResult<()> {
        self.transact(&dynamixel::write(self.cfg.id, TORQUE_ENABLE, &[u8::from(on)]))
            .map(|_| ())
    }

    fn set_closure(&mut self, closure: f64) -> GripperResult<()> {
        if !(0.0..=1.0).contains(&closure) {
            return Err(GripperError::Refused(format!(
                "closure {closure} is outside [0, 1]"
            )));
        }
        let (lo, hi) = (
            f64::from(self.cfg.open_position),
            f64::from(self.cfg.closed_position),
        );
        self.set_goal_position((lo + closure * (hi - lo)).round() as i32)
    }

    fn closure(&mut self) -> GripperResult<f64> {
        let (lo, hi) = (
            f64::from(self.cfg.open_position),
            f64::from(self.cfg.closed_position),
        );
        Ok(((f64::from(self.present_position()?) - lo) / (hi - lo)).clamp(0.0, 1.0))
    }
}
