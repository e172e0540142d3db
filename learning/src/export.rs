//! Models out to PyTorch: an [`Mlp`] as a safetensors file in PyTorch's layout (burn-store's
//! safetensors store with its Burn-to-PyTorch adapter: every `layers.{i}.weight` is `[out,
//! in]`, `layers.{i}.bias` is `[out]`), with the model's own metadata JSON (network shape,
//! normalisation, training history) and the activation rule in the file's metadata.

use std::path::Path;

use burn::store::{BurnToPyTorchAdapter, ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Tensor, TensorData};
use serde::Serialize;

use crate::error::{LearningError, LearningResult};
use crate::mlp::Mlp;

/// Metadata key of the model's JSON metadata.
pub const META_KEY: &str = "fabco.meta";
/// Metadata key of the model kind (`idm`, `fdm`, `policy`).
pub const KIND_KEY: &str = "fabco.kind";
/// Metadata key of the layout rule.
pub const LAYOUT_KEY: &str = "fabco.layout";
/// How to run the network from the tensors.
pub const LAYOUT: &str = "y = x; for each i: y = y @ layers.{i}.weight.T + layers.{i}.bias, ReLU between layers; \
sigmoid on the output when mlp.sigmoid_output; inputs and outputs normalised as in fabco.meta";

/// Write `net` to `out` (written whole, then renamed).
pub fn export_safetensors(net: &Mlp, kind: &str, meta_json: &str, out: &Path) -> LearningResult<()> {
    let partial = out.with_extension("safetensors.partial");
    let mut store = SafetensorsStore::from_file(&partial)
        .with_to_adapter(BurnToPyTorchAdapter)
        .metadata(KIND_KEY, kind)
        .metadata(META_KEY, meta_json)
        .metadata(LAYOUT_KEY, LAYOUT)
        .overwrite(true);
    net.save_into(&mut store).map_err(|e| LearningError::Model {
        path: out.display().to_string(),
        reason: format!("writing safetensors: {e}"),
    })?;
    std::fs::rename(&partial, out).map_err(crate::error::io_err(out))
}

/// A network's outputs on fixed inputs, to check a reader of the exported file against.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Probe {
    /// Rows of input.
    pub rows: usize,
    /// The inputs, `rows x input_dim`, row after row, in the normalised units the network takes.
    pub inputs: Vec<f32>,
    /// The network's outputs, `rows x output_dim`, row after row.
    pub outputs: Vec<f32>,
}

/// Run `net` on `rows` fixed inputs spread over [0, 1] (the normalised range).
pub fn probe(net: &Mlp, rows: usize, device: &Device) -> LearningResult<Probe> {
    let width = net.input_dim();
    let inputs: Vec<f32> = (0..rows * width)
        .map(|k| ((k * 37 % 101) as f32) / 100.0)
        .collect();
    let outputs = net
        .forward(Tensor::<2>::from_data(
            TensorData::new(inputs.clone(), [rows, width]),
            device,
        ))
        .into_data()
        .try_into_vec::<f32>()
        .map_err(|e| LearningError::Model {
            path: "probe".into(),
            reason: format!("reading the outputs: {e:?}"),
        })?;
    Ok(Probe {
        rows,
        inputs,
        outputs,
    })
}
