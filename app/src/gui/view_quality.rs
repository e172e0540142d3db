//! How the 3-D view draws on the adapter it runs on. A hardware GPU gets full quality (the
//! window's resolution, the MSAA asked for, a redraw every frame). A software adapter (Mesa's
//! lavapipe or llvmpipe, Microsoft's WARP: a laptop without a GPU driver, a VM, a remote
//! desktop) rasterises on the CPU, where the 3-D pass is most of a frame: there the view draws
//! at half the resolution without MSAA, scaled into its rect, and while it auto-rotates it
//! redraws at most [`SOFTWARE_REDRAW_HZ`] times a second; between redraws egui shows the last
//! image. `fabco app --full-quality` (or the checkbox under the view) forces full quality.

/// Redraws a second of an auto-rotating view on a software adapter.
pub const SOFTWARE_REDRAW_HZ: f32 = 20.0;

/// Internal resolution of the view on a software adapter, as a fraction of its rect's pixels.
pub const SOFTWARE_RESOLUTION_SCALE: f32 = 0.5;

/// How the view draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewQuality {
    /// MSAA samples (1 or 4).
    pub msaa: u32,
    /// Internal resolution as a fraction of the rect's pixels, in (0, 1].
    pub resolution_scale: f32,
    /// At most this many redraws a second while only the auto-rotation moves (`None`: every
    /// frame).
    pub max_redraw_hz: Option<f32>,
    /// The adapter rasterises on the CPU.
    pub software: bool,
}

impl ViewQuality {
    /// The quality for an adapter of `device_type`, with the `msaa` asked for; `force_full`
    /// gives full quality on any adapter.
    pub fn for_adapter(device_type: wgpu::DeviceType, msaa: u32, force_full: bool) -> Self {
        let software = device_type == wgpu::DeviceType::Cpu;
        if software && !force_full {
            Self {
                msaa: 1,
                resolution_scale: SOFTWARE_RESOLUTION_SCALE,
                max_redraw_hz: Some(SOFTWARE_REDRAW_HZ),
                software,
            }
        } else {
            Self {
                msaa,
                resolution_scale: 1.0,
                max_redraw_hz: None,
                software,
            }
        }
    }

    /// The internal size of a view of `w` × `h` pixels.
    pub fn internal_size(&self, w: u32, h: u32) -> (u32, u32) {
        let scale = |v: u32| ((v as f32 * self.resolution_scale).round() as u32).max(1);
        (scale(w), scale(h))
    }

    /// In words, for the log and the view's tooltip.
    pub fn describe(&self) -> String {
        if self.resolution_scale < 1.0 {
            format!(
                "software renderer: {:.0} % resolution, MSAA {}, rotation redrawn at {:.0} Hz",
                self.resolution_scale * 100.0,
                self.msaa,
                self.max_redraw_hz.unwrap_or(0.0)
            )
        } else {
            format!("full quality: MSAA {}", self.msaa)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_software_adapter_draws_smaller_without_msaa_unless_full_quality_is_forced() {
        let gpu = ViewQuality::for_adapter(wgpu::DeviceType::DiscreteGpu, 4, false);
        assert_eq!(
            (gpu.msaa, gpu.resolution_scale, gpu.max_redraw_hz),
            (4, 1.0, None)
        );
        assert_eq!(gpu.internal_size(1280, 720), (1280, 720));
        let cpu = ViewQuality::for_adapter(wgpu::DeviceType::Cpu, 4, false);
        assert!(cpu.software && cpu.msaa == 1 && cpu.max_redraw_hz.is_some());
        assert_eq!(cpu.internal_size(1280, 720), (640, 360));
        assert_eq!(cpu.internal_size(1, 1), (1, 1), "never an empty target");
        let forced = ViewQuality::for_adapter(wgpu::DeviceType::Cpu, 4, true);
        assert_eq!((forced.msaa, forced.resolution_scale), (4, 1.0));
        assert!(forced.software);
    }
}
