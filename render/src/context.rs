//! A wgpu device that works with or without a window: a hardware adapter when there is one,
//! a software one (lavapipe) otherwise, and a clear error when there is none.

use crate::RenderError;

/// Adapter, device and queue.
#[derive(Debug)]
pub struct RenderContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says of itself.
    pub adapter_info: wgpu::AdapterInfo,
}

/// Rank adapters: discrete, integrated, virtual GPUs, then software (CPU) ones.
fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl RenderContext {
    /// A context without a window (offscreen rendering).
    pub fn headless() -> Result<Self, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
        if adapters.is_empty() {
            // Fall back to GL (for example a machine with only a software OpenGL driver).
            adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::GL));
        }
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let adapter = adapters.into_iter().next().ok_or_else(|| {
            RenderError::NoAdapter(
                "no graphics adapter found; install a GPU driver or Debian's mesa-vulkan-drivers \
                 (the lavapipe software rasteriser)"
                    .into(),
            )
        })?;
        Self::from_adapter(&adapter)
    }

    /// A context on a given adapter.
    pub fn from_adapter(adapter: &wgpu::Adapter) -> Result<Self, RenderError> {
        let adapter_info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("fabco-render"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        log::info!(
            "render adapter: {} ({:?}, {:?})",
            adapter_info.name,
            adapter_info.device_type,
            adapter_info.backend
        );
        Ok(Self {
            device,
            queue,
            adapter_info,
        })
    }

    /// True for a software rasteriser.
    pub fn is_software(&self) -> bool {
        self.adapter_info.device_type == wgpu::DeviceType::Cpu
    }
}
