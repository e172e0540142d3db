//! The dashboard server (port 29999): the few text commands an operator needs.

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

use super::error::{UrError, UrResult};
use super::modes::{RobotMode, SafetyMode};

/// The dashboard port of a UR controller.
pub const DASHBOARD_PORT: u16 = 29999;

/// A connected dashboard client.
#[derive(Debug)]
pub struct Dashboard {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
    /// The server's greeting line.
    pub greeting: String,
}

fn err(reason: impl std::fmt::Display) -> UrError {
    UrError::Dashboard(reason.to_string())
}

impl Dashboard {
    /// Connect and read the greeting.
    pub fn connect(addr: impl ToSocketAddrs, timeout: Duration) -> UrResult<Self> {
        let a: SocketAddr = addr
            .to_socket_addrs()
            .map_err(err)?
            .next()
            .ok_or_else(|| err("the address resolved to nothing"))?;
        let stream =
            TcpStream::connect_timeout(&a, timeout).map_err(|e| err(format!("connecting to {a}: {e}")))?;
        stream.set_read_timeout(Some(timeout)).map_err(err)?;
        let writer = stream.try_clone().map_err(err)?;
        let mut d = Self {
            reader: BufReader::new(stream),
            writer,
            greeting: String::new(),
        };
        d.greeting = d.read_line()?;
        if !d.greeting.contains("Dashboard Server") {
            return Err(err(format!("unexpected greeting {:?}", d.greeting)));
        }
        Ok(d)
    }

    fn read_line(&mut self) -> UrResult<String> {
        let mut line = String::new();
        let n = self.reader.read_line(&mut line).map_err(err)?;
        if n == 0 {
            return Err(err("the dashboard server closed the connection"));
        }
        Ok(line.trim_end().to_owned())
    }

    /// Send one command, return the reply line.
    pub fn command(&mut self, command: &str) -> UrResult<String> {
        if command.contains('\n') {
            return Err(err("a dashboard command is one line"));
        }
        self.writer
            .write_all(format!("{command}\n").as_bytes())
            .map_err(err)?;
        self.read_line()
    }

    fn expect(&mut self, command: &str, reply_starts: &str) -> UrResult<String> {
        let reply = self.command(command)?;
        if reply
            .to_ascii_lowercase()
            .starts_with(&reply_starts.to_ascii_lowercase())
        {
            Ok(reply)
        } else {
            Err(err(format!("`{command}` answered {reply:?}")))
        }
    }

    /// Power the arm on.
    pub fn power_on(&mut self) -> UrResult<()> {
        self.expect("power on", "Powering on").map(|_| ())
    }

    /// Power the arm off.
    pub fn power_off(&mut self) -> UrResult<()> {
        self.expect("power off", "Powering off").map(|_| ())
    }

    /// Release the brakes.
    pub fn brake_release(&mut self) -> UrResult<()> {
        self.expect("brake release", "Brake releasing").map(|_| ())
    }

    /// Play the loaded program.
    pub fn play(&mut self) -> UrResult<()> {
        self.expect("play", "Starting program").map(|_| ())
    }

    /// Stop the running program.
    pub fn stop(&mut self) -> UrResult<()> {
        self.expect("stop", "Stopped").map(|_| ())
    }

    /// Release a protective stop.
    pub fn unlock_protective_stop(&mut self) -> UrResult<()> {
        self.expect("unlock protective stop", "Protective stop releasing")
            .map(|_| ())
    }

    /// Close the safety pop-up on the teach pendant.
    pub fn close_safety_popup(&mut self) -> UrResult<()> {
        self.expect("close safety popup", "closing safety popup")
            .map(|_| ())
    }

    /// The safety status.
    pub fn safety_status(&mut self) -> UrResult<SafetyMode> {
        let reply = self.expect("safetystatus", "Safetystatus:")?;
        let text = reply.split_once(':').map_or("", |(_, t)| t);
        SafetyMode::from_text(text).ok_or_else(|| err(format!("unknown safety status {reply:?}")))
    }

    /// The robot mode.
    pub fn robot_mode(&mut self) -> UrResult<RobotMode> {
        let reply = self.expect("robotmode", "Robotmode:")?;
        let text = reply.split_once(':').map_or("", |(_, t)| t);
        RobotMode::from_text(text).ok_or_else(|| err(format!("unknown robot mode {reply:?}")))
    }
}
