//! What the egui_kittest tests of the app share: a folder with a fixed name, the app's options
//! on the simulated bench, the harness around the real `FabcoApp`, and its snapshot.
//!
//! Each test binary uses part of this module, so unused items are allowed here.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use egui_kittest::Harness;
use fabco::gui::{AppOptions, AppState, FabcoApp};
use fabco_hw::BenchConfig;
use fabco_learning::backend::BackendChoice;
use fabco_tests::snapshot::assert_snapshot;

/// A folder with a fixed name (the top bar shows the store's path, and the snapshots must not
/// depend on a random temporary name), emptied when made and removed when dropped.
pub struct FixedDir(PathBuf);

impl FixedDir {
    pub fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(name);
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create test folder");
        Self(p)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for FixedDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The app's options for a store in `dir` on `bench`, CPU backend, no script.
pub fn options(dir: &Path, bench: BenchConfig, model_roots: Vec<PathBuf>) -> AppOptions {
    AppOptions {
        store_path: dir.join("study.sqlite3"),
        bench,
        model_roots,
        models_dir: dir.join("app-models"),
        backend: BackendChoice::Cpu,
        msaa: 1,
        script: None,
        frame_stats: false,
        // The goldens are drawn at full quality (lavapipe is a software adapter).
        full_quality: true,
    }
}

/// The real app in a harness of `size` points with simulated time (0.05 s a step). `wgpu`
/// renders through lavapipe (needed for snapshots); the light theme is used for those.
pub fn harness(state: AppState, size: [f32; 2], wgpu: bool) -> Harness<'static, FabcoApp> {
    let result = Arc::new(Mutex::new(None));
    let builder = Harness::builder()
        .with_size(size)
        .with_step_dt(0.05)
        .with_max_steps(20);
    if wgpu {
        builder
            .with_theme(egui::Theme::Light)
            .wgpu()
            .build_eframe(move |cc| FabcoApp::new(cc, state, result))
    } else {
        builder.build_eframe(move |cc| FabcoApp::new(cc, state, result))
    }
}

/// Render the harness and compare with the golden `name` (the project's one snapshot function).
pub fn snapshot(h: &mut Harness<'static, FabcoApp>, name: &str) {
    let img = h.render().expect("render");
    let (width, height) = (img.width(), img.height());
    assert_snapshot(
        name,
        &fabco_render::Image {
            width,
            height,
            rgba: img.into_raw(),
        },
    );
}

/// Replace the text of the screen's (only) text field with `text`, as a person does: focus,
/// select all, type.
pub fn retype_the_text_field(h: &mut Harness<'static, FabcoApp>, text: &str) {
    use egui_kittest::kittest::Queryable;
    h.get_by_role(egui::accesskit::Role::TextInput).focus();
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_role(egui::accesskit::Role::TextInput).type_text(text);
    h.run_steps(2);
}
