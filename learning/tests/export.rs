//! A network exported as safetensors in PyTorch's layout runs to the same outputs when the
//! tensors are read back by the `safetensors` crate and multiplied by hand (what
//! `torch.nn.Linear` does: `y = x W^T + b`).

use burn::tensor::{Tensor, TensorData};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::export::{KIND_KEY, LAYOUT_KEY, META_KEY, export_safetensors};
use fabco_learning::mlp::MlpConfig;
use safetensors::SafeTensors;

fn tensor_f32(st: &SafeTensors<'_>, name: &str) -> (Vec<usize>, Vec<f32>) {
    let t = st.tensor(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(t.dtype(), safetensors::Dtype::F32, "{name}");
    let values = t
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    (t.shape().to_vec(), values)
}

#[test]
fn the_exported_network_reproduces_the_rust_prediction() {
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let cfg = MlpConfig {
        input_dim: 12,
        hidden: vec![16, 8],
        output_dim: 6,
        sigmoid_output: true,
    };
    let net = cfg.init(&cpu.device);
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("idm.safetensors");
    let meta = r#"{"mlp": {"input_dim": 12, "hidden": [16, 8], "output_dim": 6, "sigmoid_output": true}}"#;
    export_safetensors(&net, "idm", meta, &out).expect("export");
    let bytes = std::fs::read(&out).expect("read");
    let (_, header) = SafeTensors::read_metadata(&bytes).expect("header");
    let md = header.metadata().as_ref().expect("metadata");
    assert_eq!(md.get(KIND_KEY).map(String::as_str), Some("idm"));
    assert_eq!(md.get(META_KEY).map(String::as_str), Some(meta));
    assert!(md.get(LAYOUT_KEY).is_some_and(|l| l.contains("ReLU")));
    let st = SafeTensors::deserialize(&bytes).expect("tensors");
    let mut names: Vec<String> = st.names().into_iter().map(str::to_owned).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "layers.0.bias",
            "layers.0.weight",
            "layers.1.bias",
            "layers.1.weight",
            "layers.2.bias",
            "layers.2.weight"
        ]
    );
    // Fixed inputs in [0, 1] (the normalised range).
    let n = 8;
    let x: Vec<f32> = (0..n * 12).map(|k| ((k * 37 % 101) as f32) / 100.0).collect();
    let rust = net
        .forward(Tensor::<2>::from_data(
            TensorData::new(x.clone(), [n, 12]),
            &cpu.device,
        ))
        .into_data()
        .try_into_vec::<f32>()
        .expect("output");
    let mut h: Vec<Vec<f32>> = x.chunks(12).map(<[f32]>::to_vec).collect();
    for layer in 0..3 {
        let (ws, w) = tensor_f32(&st, &format!("layers.{layer}.weight"));
        let (bs, b) = tensor_f32(&st, &format!("layers.{layer}.bias"));
        let (outs, ins) = (ws[0], ws[1]);
        assert_eq!(bs, vec![outs], "PyTorch's layout: weight [out, in], bias [out]");
        h = h
            .iter()
            .map(|row| {
                assert_eq!(row.len(), ins);
                (0..outs)
                    .map(|o| {
                        let y = b[o] + (0..ins).map(|i| w[o * ins + i] * row[i]).sum::<f32>();
                        if layer < 2 {
                            y.max(0.0)
                        } else {
                            1.0 / (1.0 + (-y).exp())
                        }
                    })
                    .collect()
            })
            .collect();
    }
    let by_hand: Vec<f32> = h.into_iter().flatten().collect();
    let worst = rust
        .iter()
        .zip(&by_hand)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    println!("largest difference, Rust vs the exported tensors by hand: {worst:e}");
    // For a check by hand with Python's `safetensors` package: keep the file, the inputs and
    // the Rust outputs where FABCO_EXPORT_CHECK_DIR says.
    if let Some(keep) = std::env::var_os("FABCO_EXPORT_CHECK_DIR") {
        let keep = std::path::PathBuf::from(keep);
        std::fs::create_dir_all(&keep).expect("folder");
        std::fs::copy(&out, keep.join("idm.safetensors")).expect("copy");
        let io = serde_json::json!({ "inputs": x, "rows": n, "rust_outputs": rust });
        std::fs::write(keep.join("io.json"), io.to_string()).expect("write");
    }
    assert!(worst < 1e-5, "{worst}");
}
