//! Adam as one loop over each parameter's values instead of a dozen tensor operations, each of
//! which allocates a new buffer on the CPU backend. Same update as burn's `Adam` (bias-corrected
//! moments, epsilon added to the corrected root), used by [`crate::train`] on the CPU backend
//! when the configuration has no weight decay, AMSGrad or gradient clipping (burn's `Adam`
//! otherwise).
//!
//! Measured by `cargo bench -p fabco-learning --bench idm_train_step` (the manual's speeds chapter): about +12 % train
//! steps/s on the paper's IDM on 2 cores, no change on the policy network.

use burn::optim::{
    AdamConfig, LearningRate, ModuleOptimizer, Optimizer, RecordState, StateSink, StateSource,
};
use burn::tensor::{Device, Tensor, TensorData};

/// The moments of one parameter.
#[derive(Debug, Clone)]
pub struct FusedAdamState<const D: usize> {
    /// First moment.
    pub moment_1: Tensor<D>,
    /// Second moment.
    pub moment_2: Tensor<D>,
    /// Steps taken.
    pub time: usize,
}

impl<const D: usize> RecordState for FusedAdamState<D> {
    fn state_flatten(&self, prefix: &str, out: &mut StateSink) {
        out.push_tensor(prefix, "moment_1", self.moment_1.to_data());
        out.push_tensor(prefix, "moment_2", self.moment_2.to_data());
        // The step count as a one-value tensor (exact in f32 up to 2^24 steps).
        out.push_tensor(prefix, "time", TensorData::new(vec![self.time as f32], [1]));
    }

    fn state_unflatten(prefix: &str, src: &mut StateSource, device: &Device) -> Option<Self> {
        let moment_1 = Tensor::from_data(src.take_tensor(prefix, "moment_1")?, device);
        let moment_2 = Tensor::from_data(src.take_tensor(prefix, "moment_2")?, device);
        let time = src
            .take_tensor(prefix, "time")?
            .convert::<f32>()
            .try_into_vec::<f32>()
            .ok()?;
        Some(Self {
            moment_1,
            moment_2,
            time: *time.first()? as usize,
        })
    }
}

/// Adam in one pass per parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedAdam {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
}

impl FusedAdam {
    /// The fused form of `config`, or `None` when it uses something the fused loop does not
    /// (weight decay, AMSGrad, gradient clipping).
    pub fn from_config(config: &AdamConfig) -> Option<Self> {
        let v = serde_json::to_value(config).ok()?;
        let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64).map(|x| x as f32);
        let plain = v.get("amsgrad").and_then(serde_json::Value::as_bool) == Some(false)
            && v.get("weight_decay").is_none_or(serde_json::Value::is_null)
            && v.get("grad_clipping").is_none_or(serde_json::Value::is_null);
        plain.then_some(Self {
            beta_1: f("beta_1")?,
            beta_2: f("beta_2")?,
            epsilon: f("epsilon")?,
        })
    }
}

/// The optimiser [`crate::train`] uses for `config` on `device`: fused on the CPU backend when
/// the configuration allows it, burn's Adam otherwise (on a GPU the fused loop would read every
/// parameter back to the host each step).
pub fn adam_optimizer(config: &AdamConfig, device: &Device) -> ModuleOptimizer {
    match FusedAdam::from_config(config) {
        Some(f) if *device == Device::flex() => ModuleOptimizer::from(f),
        _ => config.init(),
    }
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .expect("a float tensor converted to f32 reads back as f32")
}

impl Optimizer for FusedAdam {
    type State<const D: usize> = FusedAdamState<D>;

    fn step<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        let device = tensor.device();
        let shape = tensor.shape();
        let mut p = values(tensor);
        let g = values(grad);
        let (mut m, mut v, time) = match state {
            Some(s) => (values(s.moment_1), values(s.moment_2), s.time + 1),
            None => (vec![0.0; g.len()], vec![0.0; g.len()], 1),
        };
        let (b1, b2) = (self.beta_1, self.beta_2);
        let t = time as i32;
        let bc1 = 1.0 - b1.powi(t);
        let bc2_sqrt = (1.0 - b2.powi(t)).sqrt();
        let step = lr as f32 * bc2_sqrt / bc1;
        let eps = self.epsilon * bc2_sqrt;
        for i in 0..p.len().min(g.len()).min(m.len()).min(v.len()) {
            // Moments below the smallest normal float are flushed to zero: a parameter whose
            // gradient is zero (a dead ReLU) has its first moment decay by beta_1 every step into
            // subnormal numbers within a few hundred steps, and arithmetic on subnormals takes a
            // slow microcode path on x86 (it made the Adam step a third of an IDM epoch). The
            // flushed values are below 1.2e-38: the update is unchanged to f32 precision.
            let mi = b1 * m[i] + (1.0 - b1) * g[i];
            let vi = b2 * v[i] + (1.0 - b2) * g[i] * g[i];
            m[i] = if mi.abs() < f32::MIN_POSITIVE { 0.0 } else { mi };
            v[i] = if vi < f32::MIN_POSITIVE { 0.0 } else { vi };
            p[i] -= step * m[i] / (v[i].sqrt() + eps);
        }
        let make = |x: Vec<f32>| Tensor::<D>::from_data(TensorData::new(x, shape.clone()), &device);
        (
            make(p),
            Some(FusedAdamState {
                moment_1: make(m),
                moment_2: make(v),
                time,
            }),
        )
    }

    fn to_device<const D: usize>(mut state: Self::State<D>, device: &Device) -> Self::State<D> {
        state.moment_1 = state.moment_1.to_device(device);
        state.moment_2 = state.moment_2.to_device(device);
        state
    }
}
