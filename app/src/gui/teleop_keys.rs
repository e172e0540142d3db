//! Keyboard and mouse to interface velocities, for teleoperating the simulated interface.
//!
//! W/S: ±y, A/D: ∓x, Q/E: down/up, I/K: tilt about x, J/L: tilt about y, U/O: yaw; Shift:
//! a third of the speed. Dragging the view with the left button moves the interface in the
//! horizontal plane (screen up = +y), the scroll wheel moves it up and down.

use egui::{Key, Vec2};
use glam::DVec3;

use crate::demonstrate::TeleopInput;

/// Linear speed of a held key, m/s.
pub const KEY_SPEED_MPS: f64 = 0.12;
/// Angular speed of a held key, rad/s (30°/s).
pub const KEY_SPEED_RADPS: f64 = std::f64::consts::FRAC_PI_6;
/// Interface travel per dragged pixel, m.
const DRAG_M_PER_PX: f64 = 0.0005;

/// The velocities asked for this frame (`drag_px`: the view's drag this frame, `dt_secs`).
pub fn teleop_input(input: &egui::InputState, drag_px: Vec2, dt_secs: f32) -> TeleopInput {
    let axis = |pos: Key, neg: Key| f64::from(i8::from(input.key_down(pos)) - i8::from(input.key_down(neg)));
    let scale = if input.modifiers.shift { 1.0 / 3.0 } else { 1.0 };
    let mut linear =
        DVec3::new(axis(Key::D, Key::A), axis(Key::W, Key::S), axis(Key::E, Key::Q)) * KEY_SPEED_MPS * scale;
    let angular = DVec3::new(axis(Key::I, Key::K), axis(Key::L, Key::J), axis(Key::O, Key::U))
        * KEY_SPEED_RADPS
        * scale;
    let dt = f64::from(dt_secs.max(1e-3));
    linear += DVec3::new(f64::from(drag_px.x), -f64::from(drag_px.y), 0.0) * DRAG_M_PER_PX / dt;
    linear.z += f64::from(input.smooth_scroll_delta.y) * 0.0002 / dt;
    TeleopInput {
        linear_mps: linear,
        angular_radps: angular,
    }
}
