//! The floor of the app's frame time on this machine: an eframe window with the app's
//! renderer (wgpu) and size, drawing nothing but one label, repainting as fast as it can.
//! Whatever this measures, no screen of the app can be faster.
//!
//! `xvfb-run -a -s "-screen 0 1280x800x24" cargo run --example empty_window_fps -- [seconds] [WIDTHxHEIGHT]`

use std::time::{Duration, Instant};

use fabco::gui::frame_stats::FrameStats;

struct Empty {
    stats: FrameStats,
    started: Instant,
    warm_up: Duration,
    measure: Duration,
}

impl eframe::App for Empty {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        ui.label(format!("{} frames", self.stats.len()));
        let ctx = ui.ctx().clone();
        let t = self.started.elapsed();
        if t > self.warm_up {
            self.stats.frame();
        }
        if t > self.warm_up + self.measure {
            println!("{}", self.stats.summary());
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
    }
}

fn main() -> eframe::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let (w, h) = args
        .get(2)
        .and_then(|s| s.split_once('x'))
        .and_then(|(w, h)| Some((w.parse::<f32>().ok()?, h.parse::<f32>().ok()?)))
        .unwrap_or((1280.0, 720.0));
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([w, h]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "empty window",
        options,
        Box::new(move |_| {
            Ok(Box::new(Empty {
                stats: FrameStats::start(format!("empty eframe window {w}x{h}")),
                started: Instant::now(),
                warm_up: Duration::from_secs(2),
                measure: Duration::from_secs_f64(seconds),
            }))
        }),
    )
}
