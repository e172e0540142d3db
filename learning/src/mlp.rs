//! A multilayer perceptron: Linear + ReLU hidden layers, optional sigmoid output.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

/// Shape of an [`Mlp`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MlpConfig {
    /// Width of the input.
    pub input_dim: usize,
    /// Widths of the hidden layers.
    pub hidden: Vec<usize>,
    /// Width of the output.
    pub output_dim: usize,
    /// Apply a sigmoid to the output (targets normalised to [0, 1]).
    pub sigmoid_output: bool,
}

impl MlpConfig {
    /// Initialise the network on `device` (PyTorch-style uniform init; seed the device first).
    pub fn init(&self, device: &Device) -> Mlp {
        let mut widths = vec![self.input_dim];
        widths.extend(&self.hidden);
        widths.push(self.output_dim);
        let layers = widths
            .windows(2)
            .map(|w| LinearConfig::new(w[0], w[1]).init(device))
            .collect();
        Mlp {
            layers,
            sigmoid_output: self.sigmoid_output,
        }
    }

    /// Number of trainable parameters.
    pub fn num_params(&self) -> usize {
        let mut widths = vec![self.input_dim];
        widths.extend(&self.hidden);
        widths.push(self.output_dim);
        widths.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
    }
}

/// The network.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
    #[module(skip)]
    sigmoid_output: bool,
}

impl Mlp {
    /// Width of the input.
    pub fn input_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.weight.dims()[0])
    }

    /// Feed every parameter into `hasher`: each layer's weight, then its bias, as little-endian
    /// f32 (the same numbers give the same digest whatever backend or file they came from).
    pub fn digest_parameters(&self, hasher: &mut sha2::Sha256) -> crate::error::LearningResult<()> {
        use sha2::Digest;
        let mut feed = |data: burn::tensor::TensorData| -> crate::error::LearningResult<()> {
            let values = data.convert::<f32>();
            let values = values.as_slice::<f32>().map_err(|e| {
                crate::error::LearningError::Backend(format!("reading a parameter failed: {e:?}"))
            })?;
            for v in values {
                hasher.update(v.to_le_bytes());
            }
            Ok(())
        };
        for layer in &self.layers {
            feed(layer.weight.val().into_data())?;
            if let Some(b) = &layer.bias {
                feed(b.val().into_data())?;
            }
        }
        Ok(())
    }

    /// Forward pass on a `[batch, input_dim]` tensor.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        let mut h = x;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(h);
            if i < last {
                h = relu(h);
            }
        }
        if self.sigmoid_output { sigmoid(h) } else { h }
    }
}

/// The error of a model file.
fn model_err(path: &std::path::Path, reason: &impl std::fmt::Display) -> crate::error::LearningError {
    crate::error::LearningError::Model {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Save `net` as a burnpack `record` and `meta` as pretty JSON beside it (the layout of every
/// model the project saves: the IDM, the FDM, the policies).
pub fn save_model(
    net: &Mlp,
    record: &std::path::Path,
    meta_path: &std::path::Path,
    meta: &impl Serialize,
) -> crate::error::LearningResult<()> {
    if let Some(dir) = record.parent() {
        std::fs::create_dir_all(dir).map_err(crate::error::io_err(dir))?;
    }
    net.clone().save_file(record).map_err(|e| model_err(record, &e))?;
    let json = serde_json::to_string_pretty(meta).map_err(|e| model_err(meta_path, &e))?;
    std::fs::write(meta_path, json).map_err(crate::error::io_err(meta_path))
}

/// Read the JSON metadata `meta_path` of a model; a missing or malformed file is an error naming it.
pub fn read_model_meta<M: serde::de::DeserializeOwned>(
    meta_path: &std::path::Path,
) -> crate::error::LearningResult<M> {
    let text = std::fs::read_to_string(meta_path).map_err(crate::error::io_err(meta_path))?;
    serde_json::from_str(&text).map_err(|e| model_err(meta_path, &e))
}

impl MlpConfig {
    /// A network of this shape with the weights of the burnpack `record` (an error naming the
    /// file when it is missing, corrupt or of another shape).
    pub fn load(&self, record: &std::path::Path, device: &Device) -> crate::error::LearningResult<Mlp> {
        self.init(device)
            .try_load_file(record)
            .map_err(|e| model_err(record, &e))
    }
}
