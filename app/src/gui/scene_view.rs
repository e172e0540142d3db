//! The 3-D view inside egui: the feedback renderer draws offscreen (MSAA + depth) on eframe's
//! wgpu device into a texture registered with egui-wgpu, so the same code runs in the window,
//! under egui_kittest and in PNG export. Pipelines, buffers and the target live across
//! frames; the scene is re-tessellated only when it or the view size changes, the camera
//! uniform is rewritten every frame.
//!
//! Mouse: drag to orbit, right- or middle-drag to pan, scroll to zoom; any of them pauses the
//! auto-rotation, a double-click resumes it.
//!
//! The 3-D pass runs only when something it shows changed (the scene, the size, the camera, the
//! rotation); on a software adapter at a lower resolution and a capped rotation rate
//! ([`ViewQuality`]).

use eframe::egui_wgpu;
use egui::{Pos2, Rect, Sense, Vec2};
use fabco_render::{FrameData, OffscreenTarget, OrbitCamera, Renderer, Scene, offscreen};
use glam::Vec3;

use super::view_quality::ViewQuality;

/// What the view reports back each frame.
#[derive(Debug)]
pub struct SceneResponse {
    /// The widget's response (hover, clicks).
    pub response: egui::Response,
}

/// The long-lived 3-D view.
pub struct SceneView {
    gpu: Option<Gpu>,
    scene: Scene,
    scene_dirty: bool,
    camera: OrbitCamera,
    /// Time on the auto-rotation, seconds (advances only while rotating).
    spin_clock_secs: f32,
    auto_rotate: bool,
    msaa: u32,
    /// Full quality on any adapter (`--full-quality`, the checkbox under the view).
    force_full: bool,
    last_rect: Rect,
    reframe: bool,
    /// What the scene shows (set by the screen that put it there).
    content: &'static str,
    /// Whether a left-drag orbits (off while the drag teleoperates the interface).
    mouse_orbits: bool,
}

struct Gpu {
    renderer: Renderer,
    frame: FrameData,
    target: Option<OffscreenTarget>,
    texture: Option<egui::TextureId>,
    /// The adapter's type, read once.
    device_type: wgpu::DeviceType,
    /// How this adapter draws (made with the renderer; a change of quality makes both again).
    quality: ViewQuality,
    /// What the target shows: the camera and rotation time of the last 3-D pass.
    drawn: Option<(OrbitCamera, f32)>,
    /// Frame time (egui's clock) of the last 3-D pass, seconds.
    drawn_at_secs: f64,
}

impl Gpu {
    /// Pipelines for `quality` on an adapter of `device_type`, drawing into egui's `texture`
    /// once a target is made (a new one registers its texture).
    fn new(
        device: &wgpu::Device,
        device_type: wgpu::DeviceType,
        quality: ViewQuality,
        texture: Option<egui::TextureId>,
    ) -> Self {
        let renderer = Renderer::new(device, offscreen::OFFSCREEN_FORMAT, quality.msaa);
        let frame = renderer.create_frame_data(device);
        Self {
            renderer,
            frame,
            target: None,
            texture,
            device_type,
            quality,
            drawn: None,
            drawn_at_secs: f64::NEG_INFINITY,
        }
    }
}

impl std::fmt::Debug for SceneView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneView")
            .field("auto_rotate", &self.auto_rotate)
            .field("msaa", &self.msaa)
            .finish_non_exhaustive()
    }
}

impl SceneView {
    /// A view drawing with `msaa` samples (1 or 4).
    pub fn new(msaa: u32) -> Self {
        Self {
            gpu: None,
            scene: Scene::new(),
            scene_dirty: true,
            camera: OrbitCamera::framing(
                &fabco_render::Bounds {
                    min: Vec3::splat(-0.3),
                    max: Vec3::splat(0.3),
                },
                16.0 / 9.0,
            ),
            spin_clock_secs: 0.0,
            auto_rotate: false,
            msaa,
            force_full: false,
            last_rect: Rect::NOTHING,
            reframe: true,
            content: "",
            mouse_orbits: true,
        }
    }

    /// Show `scene`, which shows `content` (a name the screens compare). `reframe`: point the
    /// camera at it anew (a new path); otherwise the camera stays (a live trail growing).
    pub fn set_scene(&mut self, scene: Scene, content: &'static str, reframe: bool) {
        self.scene = scene;
        self.content = content;
        self.scene_dirty = true;
        self.reframe |= reframe;
    }

    /// What the current scene shows.
    pub fn content(&self) -> &'static str {
        self.content
    }

    /// Let a left-drag orbit the camera (on by default).
    pub fn set_mouse_orbits(&mut self, on: bool) {
        self.mouse_orbits = on;
    }

    /// The scene shown.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Start or stop the auto-rotation (a new feedback view starts it from its first angle).
    pub fn set_auto_rotate(&mut self, on: bool, restart: bool) {
        self.auto_rotate = on;
        if restart {
            self.spin_clock_secs = 0.0;
        }
    }

    /// True while auto-rotating.
    pub fn is_auto_rotating(&self) -> bool {
        self.auto_rotate
    }

    /// The camera as drawn this frame.
    pub fn camera(&self) -> &OrbitCamera {
        &self.camera
    }

    /// Where a world point appears on screen in the last frame (`None` behind the camera).
    pub fn project(&self, world: Vec3) -> Option<Pos2> {
        let rect = self.last_rect;
        if !rect.is_positive() {
            return None;
        }
        let aspect = rect.width() / rect.height();
        let clip = self.camera.view_proj(aspect, self.spin_clock_secs) * world.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(Pos2::new(
            rect.left() + (ndc.x * 0.5 + 0.5) * rect.width(),
            rect.top() + (0.5 - ndc.y * 0.5) * rect.height(),
        ))
    }

    /// Force full quality on any adapter (or not: the adapter decides).
    pub fn set_force_full_quality(&mut self, on: bool) {
        self.force_full = on;
    }

    /// The quality the view draws with (`None` before its first frame).
    pub fn quality(&self) -> Option<ViewQuality> {
        self.gpu.as_ref().map(|g| g.quality)
    }

    /// Draw the view into the space available in `ui` (at least `min_size`).
    pub fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, min_size: Vec2) -> SceneResponse {
        let size = ui.available_size().max(min_size);
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.handle_input(ui, &response, rect);
        let dt = ui.input(|i| i.stable_dt).min(0.1);
        if self.auto_rotate {
            self.spin_clock_secs += dt;
            // On a software adapter the rotation is redrawn at a capped rate: ask for the next
            // frame then, not at once.
            match self.quality().and_then(|q| q.max_redraw_hz) {
                Some(hz) => ui
                    .ctx()
                    .request_repaint_after(std::time::Duration::from_secs_f32(1.0 / hz)),
                None => ui.ctx().request_repaint(),
            }
        }
        self.last_rect = rect;
        let Some(render_state) = frame.wgpu_render_state() else {
            ui.put(rect, egui::Label::new("The 3-D view needs the wgpu renderer."));
            return SceneResponse { response };
        };
        let ppp = ui.ctx().pixels_per_point();
        let w = ((rect.width() * ppp).round() as u32).max(1);
        let h = ((rect.height() * ppp).round() as u32).max(1);
        let now_secs = ui.input(|i| i.time);
        match self.draw(render_state, w, h, rect.width() / rect.height(), now_secs) {
            Ok(texture) => {
                ui.painter().image(
                    texture,
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    egui::Color32::WHITE,
                );
            }
            Err(e) => {
                ui.put(rect, egui::Label::new(format!("3-D view unavailable: {e}")));
            }
        }
        SceneResponse { response }
    }

    fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response, rect: Rect) {
        if response.double_clicked() {
            self.auto_rotate = true;
            return;
        }
        let delta = response.drag_delta();
        if self.mouse_orbits && response.dragged_by(egui::PointerButton::Primary) && delta != Vec2::ZERO {
            self.camera.orbit(delta.x, delta.y);
            self.auto_rotate = false;
        } else if (response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle))
            && delta != Vec2::ZERO
        {
            self.camera
                .pan(delta.x, delta.y, rect.height(), self.spin_clock_secs);
            self.auto_rotate = false;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll.abs() > 0.0 {
                self.camera.zoom(scroll / 50.0);
                self.auto_rotate = false;
            }
        }
    }

    /// Draw into the target when what it shows changed, and return its texture; a view of `w`
    /// × `h` pixels (drawn at the quality's internal size) at egui time `now_secs`.
    fn draw(
        &mut self,
        rs: &egui_wgpu::RenderState,
        w: u32,
        h: u32,
        aspect: f32,
        now_secs: f64,
    ) -> Result<egui::TextureId, fabco_render::RenderError> {
        let (device, queue) = (&rs.device, &rs.queue);
        let (msaa, force_full) = (self.msaa, self.force_full);
        if let Some((device_type, texture, drawn_with)) =
            self.gpu.as_ref().map(|g| (g.device_type, g.texture, g.quality))
        {
            let quality = ViewQuality::for_adapter(device_type, msaa, force_full);
            if drawn_with != quality {
                // Another quality (the checkbox): new pipelines and target, the same texture id.
                self.gpu = Some(Gpu::new(device, device_type, quality, texture));
                self.scene_dirty = true;
            }
        }
        let gpu = self.gpu.get_or_insert_with(|| {
            let device_type = rs.adapter.get_info().device_type;
            let quality = ViewQuality::for_adapter(device_type, msaa, force_full);
            log::info!("3-D view: {}", quality.describe());
            Gpu::new(device, device_type, quality, None)
        });
        let quality = gpu.quality;
        let (w, h) = quality.internal_size(w, h);
        let resized = gpu.target.as_ref().is_none_or(|t| t.size_px() != (w, h));
        if resized {
            let target = OffscreenTarget::new(device, w, h, quality.msaa)?;
            let view = target.display_view();
            let mut egui_renderer = rs.renderer.write();
            match gpu.texture {
                Some(id) => egui_renderer.update_egui_texture_from_wgpu_texture(
                    device,
                    &view,
                    wgpu::FilterMode::Linear,
                    id,
                ),
                None => {
                    gpu.texture =
                        Some(egui_renderer.register_native_texture(device, &view, wgpu::FilterMode::Linear));
                }
            }
            gpu.target = Some(target);
        }
        if self.reframe
            && let Some(b) = self.scene.bounds()
        {
            let keep_spin = self.camera.spin_radps;
            self.camera = OrbitCamera::framing(&b, aspect);
            self.camera.spin_radps = keep_spin;
            self.reframe = false;
        }
        let scene_changed = self.scene_dirty || resized;
        if scene_changed {
            gpu.renderer
                .upload_scene(device, queue, &mut gpu.frame, &self.scene, w, h);
            self.scene_dirty = false;
        }
        let (Some(target), Some(texture)) = (&gpu.target, gpu.texture) else {
            return Err(fabco_render::RenderError::Readback("no target".into()));
        };
        // The 3-D pass only when what it shows changed; an auto-rotation alone at most at the
        // quality's rate (a camera the mouse moved is drawn at once).
        let camera_moved = gpu.drawn.is_none_or(|(c, _)| c != self.camera);
        let spun = gpu
            .drawn
            .is_none_or(|(_, t)| t.to_bits() != self.spin_clock_secs.to_bits());
        let spin_due = gpu
            .quality
            .max_redraw_hz
            .is_none_or(|hz| now_secs - gpu.drawn_at_secs >= 1.0 / f64::from(hz) - 1e-3);
        if scene_changed || camera_moved || (spun && spin_due) {
            gpu.renderer
                .upload_camera(queue, &gpu.frame, &self.camera, self.spin_clock_secs, w, h);
            target.draw(device, queue, &gpu.renderer, &gpu.frame);
            gpu.drawn = Some((self.camera, self.spin_clock_secs));
            gpu.drawn_at_secs = now_secs;
        }
        Ok(texture)
    }

    /// Read the last drawn image back (PNG export, tests).
    pub fn read_image(&self, rs: &egui_wgpu::RenderState) -> Option<fabco_render::Image> {
        let gpu = self.gpu.as_ref()?;
        gpu.target.as_ref()?.read_image(&rs.device, &rs.queue).ok()
    }
}
