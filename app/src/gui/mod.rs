//! The bench app: an eframe window (wgpu renderer) with one screen per step of the bench
//! workflow behind the [`screens::Screen`] trait, the 3-D view as a native texture, a
//! scripted session for smoke tests and measurements.

pub mod app;
pub mod bench_selector;
pub mod bench_task;
pub mod colour_bar;
pub mod frame_stats;
pub mod loss_plot;
pub mod operator_window;
pub mod rating_scale;
pub mod scene_view;
pub mod screens;
pub mod script;
pub mod state;
pub mod teleop_keys;
pub mod view_quality;

use std::process::ExitCode;
use std::sync::{Arc, Mutex};

use anyhow::Result;

pub use app::FabcoApp;
pub use state::{AppOptions, AppState};

/// The one line printed when there is no display.
pub const NO_DISPLAY_MESSAGE: &str = "fabco: no display to open the app window on (neither DISPLAY nor WAYLAND_DISPLAY is set); for headless work run `fabco study --preset smoke` (see `fabco --help`), or give the app a virtual display: `xvfb-run -a fabco`";

/// True when a display server is named in the environment.
pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// Open the window and run the app until it closes. Exits non-zero without a display, and
/// when a scripted session fails.
pub fn run(options: AppOptions) -> Result<ExitCode> {
    if !display_available() {
        eprintln!("{NO_DISPLAY_MESSAGE}");
        return Ok(ExitCode::from(2));
    }
    // Open the store and find the models before the window: a store that cannot be opened is
    // reported here, in the terminal, and left untouched.
    let mut state = AppState::new(options)?;
    state.window_clears_background = true;
    let outcome: Arc<Mutex<Option<Result<(), String>>>> = Arc::new(Mutex::new(None));
    let outcome_in_app = Arc::clone(&outcome);
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("FABCO bench")
            .with_inner_size([1280.0, 720.0])
            .with_min_inner_size([900.0, 560.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let result = eframe::run_native(
        "FABCO bench",
        native,
        Box::new(move |cc| Ok(Box::new(FabcoApp::new(cc, state, outcome_in_app)))),
    );
    if let Err(e) = result {
        let text = e.to_string();
        if text.contains("display") || text.contains("Display") || text.contains("XOpenDisplay") {
            eprintln!("{NO_DISPLAY_MESSAGE} ({text})");
            return Ok(ExitCode::from(2));
        }
        anyhow::bail!("the app window failed: {text}");
    }
    let script_outcome = outcome.lock().map(|o| o.clone()).unwrap_or(None);
    match script_outcome {
        Some(Err(why)) => {
            eprintln!("fabco: scripted session failed: {why}");
            Ok(ExitCode::from(1))
        }
        _ => Ok(ExitCode::SUCCESS),
    }
}
