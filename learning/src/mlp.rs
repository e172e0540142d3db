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
