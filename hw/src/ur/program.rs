//! The project's control program (URScript) and its register protocol.
//!
//! The host writes RTDE input registers every cycle; the program, running on the controller,
//! reads them and moves the arm. The registers are in the upper half (24-47), the range
//! meant for external RTDE clients.
//!
//! | register | direction | meaning |
//! |---|---|---|
//! | `input_int_register_24` | host → arm | sequence counter, advanced by the host every cycle |
//! | `input_int_register_25` | host → arm | mode: 0 stop, 1 velocity (`speedl`), 2 move to a pose (`movel`) |
//! | `input_int_register_26` | host → arm | move id: a move runs once per new id |
//! | `input_double_register_24..29` | host → arm | twist (m/s, rad/s, base frame) or target pose (base frame, rotation vector) |
//! | `output_int_register_24` | arm → host | program state: 1 running, 4 stopped by the watchdog |
//! | `output_int_register_25` | arm → host | the counter the program last saw |
//! | `output_int_register_26` | arm → host | id of the last finished move |
//!
//! Watchdog: when the counter has not advanced for `WATCHDOG_S`, the program calls `stopl`
//! with its bounded deceleration, sets its state to 4 and ends; the host must send the program
//! again (re-arm) before the arm moves again.

use crate::config::ArmConfig;

/// First register of the protocol.
pub const REGISTER_BASE: usize = 24;
/// Name of the program's function, which the twin recognises it by.
pub const PROGRAM_NAME: &str = "fabco_velocity_control";

/// `output_int_register_24` while the program runs.
pub const STATE_RUNNING: i32 = 1;
/// `output_int_register_24` after the watchdog stopped the arm.
pub const STATE_WATCHDOG: i32 = 4;

/// Mode register values.
pub mod mode {
    /// Hold still (`stopl`).
    pub const STOP: i32 = 0;
    /// Follow the twist in the double registers (`speedl`).
    pub const VELOCITY: i32 = 1;
    /// Move to the pose in the double registers (`movel`), once per move id.
    pub const MOVE: i32 = 2;
}

/// The RTDE input variables the host writes, in recipe order.
pub fn input_variables() -> Vec<String> {
    let b = REGISTER_BASE;
    let mut v = vec![
        format!("input_int_register_{b}"),
        format!("input_int_register_{}", b + 1),
        format!("input_int_register_{}", b + 2),
    ];
    v.extend((0..6).map(|k| format!("input_double_register_{}", b + k)));
    v
}

/// The RTDE output variables the host reads, in recipe order.
pub fn output_variables() -> Vec<String> {
    let b = REGISTER_BASE;
    let mut v: Vec<String> = [
        "timestamp",
        "actual_TCP_pose",
        "actual_TCP_speed",
        "actual_q",
        "robot_mode",
        "safety_mode",
        "runtime_state",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    v.extend((0..3).map(|k| format!("output_int_register_{}", b + k)));
    v
}

/// The program's settings, written into its text as constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramParams {
    /// Stop when the counter has not advanced for this long, seconds.
    pub watchdog_secs: f64,
    /// Linear acceleration bound of `speedl` / `stopl`, m/s².
    pub accel_mps2: f64,
    /// Angular acceleration bound of `speedl`, rad/s².
    pub angular_accel_radps2: f64,
    /// Speed of `movel`, m/s.
    pub move_speed_mps: f64,
}

impl ProgramParams {
    /// The settings for an arm: the bench's acceleration limits, a gentle `movel`.
    pub fn for_arm(arm: &ArmConfig, watchdog_secs: f64) -> Self {
        Self {
            watchdog_secs,
            accel_mps2: arm.tcp_accel_limit_mps2,
            angular_accel_radps2: arm.tcp_angular_accel_limit_radps2,
            move_speed_mps: 0.5 * arm.tcp_speed_limit_mps,
        }
    }
}

/// The URScript program text.
pub fn script(p: &ProgramParams) -> String {
    let b = REGISTER_BASE;
    let regs = |first: usize| -> String {
        (0..6)
            .map(|k| format!("read_input_float_register({})", first + k))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "def {PROGRAM_NAME}():\n\
         \x20 # FABCO bench velocity control; register protocol in hw/src/ur/program.rs\n\
         \x20 WATCHDOG_S = {wd:?}\n\
         \x20 ACCEL_MPS2 = {acc:?}\n\
         \x20 ANGULAR_ACCEL_RADPS2 = {aacc:?}\n\
         \x20 MOVE_SPEED_MPS = {mv:?}\n\
         \x20 last_counter = read_input_integer_register({b})\n\
         \x20 done_move = read_input_integer_register({b2})\n\
         \x20 stale_s = 0.0\n\
         \x20 write_output_integer_register({b2}, done_move)\n\
         \x20 write_output_integer_register({b}, {running})\n\
         \x20 while True:\n\
         \x20   counter = read_input_integer_register({b})\n\
         \x20   if counter != last_counter:\n\
         \x20     last_counter = counter\n\
         \x20     stale_s = 0.0\n\
         \x20   else:\n\
         \x20     stale_s = stale_s + get_steptime()\n\
         \x20   end\n\
         \x20   if stale_s >= WATCHDOG_S:\n\
         \x20     stopl(ACCEL_MPS2)\n\
         \x20     write_output_integer_register({b}, {watchdog})\n\
         \x20     break\n\
         \x20   end\n\
         \x20   write_output_integer_register({b1}, counter)\n\
         \x20   mode = read_input_integer_register({b1})\n\
         \x20   if mode == {velocity}:\n\
         \x20     speedl([{twist}], ACCEL_MPS2, get_steptime(), ANGULAR_ACCEL_RADPS2)\n\
         \x20   elif mode == {moving}:\n\
         \x20     move_id = read_input_integer_register({b2})\n\
         \x20     if move_id != done_move:\n\
         \x20       movel(p[{twist}], a=ACCEL_MPS2, v=MOVE_SPEED_MPS)\n\
         \x20       done_move = move_id\n\
         \x20       write_output_integer_register({b2}, done_move)\n\
         \x20     end\n\
         \x20     sync()\n\
         \x20   else:\n\
         \x20     speedl([0, 0, 0, 0, 0, 0], ACCEL_MPS2, get_steptime())\n\
         \x20   end\n\
         \x20 end\n\
         end\n",
        wd = p.watchdog_secs,
        acc = p.accel_mps2,
        aacc = p.angular_accel_radps2,
        mv = p.move_speed_mps,
        b1 = b + 1,
        b2 = b + 2,
        running = STATE_RUNNING,
        watchdog = STATE_WATCHDOG,
        velocity = mode::VELOCITY,
        moving = mode::MOVE,
        twist = regs(b),
    )
}

/// Read the settings back from a program text: `None` unless it is this project's program.
/// The twin uses it to run what was sent; it does not interpret URScript in general.
pub fn parse_script(text: &str) -> Option<ProgramParams> {
    if !text.trim_start().starts_with(&format!("def {PROGRAM_NAME}():")) {
        return None;
    }
    let constant = |name: &str| -> Option<f64> {
        text.lines().find_map(|line| {
            let (lhs, rhs) = line.split_once('=')?;
            (lhs.trim() == name)
                .then(|| rhs.trim().parse::<f64>().ok())
                .flatten()
        })
    };
    let p = ProgramParams {
        watchdog_secs: constant("WATCHDOG_S")?,
        accel_mps2: constant("ACCEL_MPS2")?,
        angular_accel_radps2: constant("ANGULAR_ACCEL_RADPS2")?,
        move_speed_mps: constant("MOVE_SPEED_MPS")?,
    };
    let valid = [
        p.watchdog_secs,
        p.accel_mps2,
        p.angular_accel_radps2,
        p.move_speed_mps,
    ]
    .iter()
    .all(|v| v.is_finite() && *v > 0.0);
    valid.then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BenchConfig;

    #[test]
    fn the_program_reads_back_its_settings_and_other_text_is_not_ours() {
        let cfg = BenchConfig::default_sim();
        let p = ProgramParams::for_arm(&cfg.arm, 0.1);
        let text = script(&p);
        assert_eq!(parse_script(&text), Some(p));
        assert!(text.contains("speedl(") && text.contains("stopl(ACCEL_MPS2)"));
        assert!(text.trim_end().ends_with("end"));
        assert_eq!(parse_script("def other():\n  WATCHDOG_S = 0.1\nend\n"), None);
        assert_eq!(
            parse_script(&text.replace("WATCHDOG_S = 0.1", "WATCHDOG_S = nan")),
            None
        );
    }
}
