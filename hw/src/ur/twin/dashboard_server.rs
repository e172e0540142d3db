//! The twin's dashboard server: the commands an operator needs, answered as a controller does.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use super::Shared;
use crate::ur::modes::{RobotMode, SafetyMode};
use crate::ur::program::PROGRAM_NAME;

pub(crate) fn serve(shared: &Arc<Shared>, stream: TcpStream) {
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let Ok(mut writer) = stream.try_clone() else {
        return;
    };
    std::thread::sleep(shared.reply_delay);
    if writer
        .write_all(b"Connected: Universal Robots Dashboard Server\n")
        .is_err()
    {
        return;
    }
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    while !shared.stop.load(Ordering::Relaxed) {
        match reader.read_line(&mut line) {
            Ok(0) => return,
            Ok(_) => {
                let command = line.trim().to_owned();
                line.clear();
                std::thread::sleep(shared.reply_delay);
                let reply = answer(shared, &command);
                if writer.write_all(format!("{reply}\n").as_bytes()).is_err() || command == "quit" {
                    return;
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return,
        }
    }
}

fn answer(shared: &Shared, command: &str) -> String {
    let mut s = shared.lock();
    match command {
        "power on" => {
            if s.robot_mode == RobotMode::PowerOff {
                s.robot_mode = RobotMode::Idle;
            }
            "Powering on".into()
        }
        "power off" => {
            s.stop_program("power off");
            s.arm.halt();
            s.robot_mode = RobotMode::PowerOff;
            "Powering off".into()
        }
        "brake release" => {
            if matches!(s.robot_mode, RobotMode::Idle | RobotMode::PowerOn) {
                s.robot_mode = RobotMode::Running;
            }
            "Brake releasing".into()
        }
        "play" => match s.last_program {
            Some(p) => match s.start_program(p) {
                Ok(()) => "Starting program".into(),
                Err(_) => "Failed to execute: play".into(),
            },
            None => "Failed to execute: play".into(),
        },
        "stop" => {
            s.stop_program("dashboard stop");
            "Stopped".into()
        }
        "unlock protective stop" => {
            if s.safety_mode == SafetyMode::ProtectiveStop {
                s.safety_mode = SafetyMode::Normal;
                s.runtime_state = crate::ur::modes::RuntimeState::Stopped;
            }
            "Protective stop releasing".into()
        }
        "close safety popup" => "closing safety popup".into(),
        "safetystatus" => format!("Safetystatus: {}", s.safety_mode),
        "robotmode" => format!("Robotmode: {}", s.robot_mode),
        "programState" => format!("{} {PROGRAM_NAME}.urp", s.runtime_state),
        "quit" => "Disconnected".into(),
        other => format!("could not understand: '{other}'"),
    }
}
