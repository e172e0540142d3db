//! Backend selection in one place: burn's wgpu backend when a hardware GPU adapter is present,
//! its CPU backend (`flex`) otherwise. `FABCO_BACKEND=cpu|wgpu|auto` or a CLI flag forces one.

use std::fmt;
use std::str::FromStr;

use burn::tensor::{Device, DeviceKind};
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};

/// Environment variable that forces a backend.
pub const BACKEND_ENV: &str = "FABCO_BACKEND";

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// wgpu on a hardware GPU if there is one, else the CPU backend.
    #[default]
    Auto,
    /// burn's CPU backend (flex).
    Cpu,
    /// burn's wgpu backend on the best adapter (a software one such as lavapipe if no GPU).
    Wgpu,
}

impl FromStr for BackendChoice {
    type Err = LearningError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(Self::Auto),
            "cpu" | "flex" => Ok(Self::Cpu),
            "wgpu" | "gpu" => Ok(Self::Wgpu),
            other => Err(LearningError::InvalidSetting {
                field: BACKEND_ENV.into(),
                reason: format!("unknown backend `{other}` (use auto, cpu or wgpu)"),
            }),
        }
    }
}

impl fmt::Display for BackendChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Cpu => "cpu",
            Self::Wgpu => "wgpu",
        })
    }
}

/// The backend that runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// burn flex on the CPU.
    Cpu,
    /// burn wgpu.
    Wgpu,
}

/// A selected device with a description for the log.
#[derive(Debug, Clone)]
pub struct SelectedBackend {
    /// The burn device (without autodiff).
    pub device: Device,
    /// Which backend.
    pub kind: BackendKind,
    /// e.g. "wgpu on NVIDIA H100 (DiscreteGpu, Vulkan)".
    pub description: String,
}

/// A graphics adapter as wgpu reports it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// Adapter name.
    pub name: String,
    /// Device type (DiscreteGpu, IntegratedGpu, Cpu, ...).
    pub device_type: String,
    /// Graphics API.
    pub backend: String,
    /// True for real GPUs (not a software rasteriser).
    pub is_hardware: bool,
}

/// List the adapters wgpu can see.
pub fn adapters() -> Vec<AdapterSummary> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY))
        .into_iter()
        .map(|a| {
            let info = a.get_info();
            AdapterSummary {
                name: info.name.clone(),
                device_type: format!("{:?}", info.device_type),
                backend: format!("{:?}", info.backend),
                is_hardware: matches!(
                    info.device_type,
                    wgpu::DeviceType::DiscreteGpu
                        | wgpu::DeviceType::IntegratedGpu
                        | wgpu::DeviceType::VirtualGpu
                ),
            }
        })
        .collect()
}

/// The choice from the environment (`FABCO_BACKEND`), `Auto` when unset.
pub fn choice_from_env() -> LearningResult<BackendChoice> {
    match std::env::var(BACKEND_ENV) {
        Ok(v) => v.parse(),
        Err(_) => Ok(BackendChoice::Auto),
    }
}

/// Resolve a choice to a device and log it.
pub fn select(choice: BackendChoice) -> LearningResult<SelectedBackend> {
    let selected = match choice {
        BackendChoice::Cpu => cpu(),
        BackendChoice::Wgpu => {
            let list = adapters();
            let best = list
                .iter()
                .find(|a| a.is_hardware)
                .or_else(|| list.first())
                .ok_or_else(|| {
                    LearningError::Backend(
                        "wgpu was forced but no graphics adapter is present (install a GPU driver, \
                         or mesa-vulkan-drivers for the lavapipe software rasteriser)"
                            .into(),
                    )
                })?;
            wgpu_on(best)
        }
        BackendChoice::Auto => match adapters().into_iter().find(|a| a.is_hardware) {
            Some(gpu) => wgpu_on(&gpu),
            None => cpu(),
        },
    };
    log::info!("learning backend: {} (choice: {choice})", selected.description);
    Ok(selected)
}

fn cpu() -> SelectedBackend {
    SelectedBackend {
        device: Device::flex(),
        kind: BackendKind::Cpu,
        description: "burn flex on the CPU".into(),
    }
}

fn wgpu_on(adapter: &AdapterSummary) -> SelectedBackend {
    SelectedBackend {
        device: Device::wgpu(DeviceKind::DefaultDevice),
        kind: BackendKind::Wgpu,
        description: format!(
            "burn wgpu on {} ({}, {})",
            adapter.name, adapter.device_type, adapter.backend
        ),
    }
}
