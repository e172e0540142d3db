//! Dataset storage, splitting and normalisation.

use fabco_hw::RobotTrajectory;
use fabco_learning::data::CSV_HEADER;
use fabco_learning::dynamics::{Normalization, idm_samples};
use fabco_learning::idm_input::{FdResidualStats, IdmInput};
use fabco_learning::{LearningError, RobotDataset};

fn synthetic(n: usize, len: usize) -> RobotDataset {
    RobotDataset {
        trajectories: (0..n)
            .map(|i| RobotTrajectory {
                poses: (0..len)
                    .map(|t| std::array::from_fn(|k| (i * 100 + t) as f64 * 1e-3 + k as f64))
                    .collect(),
                actions: (0..len)
                    .map(|t| std::array::from_fn(|k| (t as f64 - k as f64) * 0.01))
                    .collect(),
            })
            .collect(),
    }
}

#[test]
fn csv_round_trip_is_exact_enough() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("d.csv");
    let data = synthetic(3, 5);
    data.save_csv(&path).expect("save");
    let back = RobotDataset::load_csv(&path).expect("load");
    assert_eq!(back.trajectories.len(), 3);
    for (a, b) in data.trajectories.iter().zip(&back.trajectories) {
        for (p, q) in a.poses.iter().zip(&b.poses) {
            for k in 0..6 {
                assert!((p[k] - q[k]).abs() <= 1e-8 * p[k].abs().max(1.0));
            }
        }
    }
}

fn write(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    let path = dir.join("bad.csv");
    std::fs::write(&path, format!("{}\n{body}", CSV_HEADER.join(","))).expect("write");
    path
}

#[test]
fn malformed_files_are_clear_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let good_row = "0,0,0,0,0,0,0,0,0,0,0,0,0,0";
    // A NaN value, named with its record and column.
    let p = write(
        dir.path(),
        &format!("{good_row}\n0,1,0,NaN,0,0,0,0,0,0,0,0,0,0\n"),
    );
    let e = RobotDataset::load_csv(&p).unwrap_err().to_string();
    assert!(e.contains("record 2") && e.contains("y_m"), "{e}");
    // Too few fields.
    let p = write(dir.path(), "0,0,1,2\n");
    let e = RobotDataset::load_csv(&p).unwrap_err().to_string();
    assert!(e.contains("record 1"), "{e}");
    // Garbage number.
    let p = write(dir.path(), "0,0,0,0,abc,0,0,0,0,0,0,0,0,0\n");
    assert!(matches!(
        RobotDataset::load_csv(&p),
        Err(LearningError::Malformed { record: 1, .. })
    ));
    // A skipped step.
    let p = write(dir.path(), &format!("{good_row}\n0,2,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    let e = RobotDataset::load_csv(&p).unwrap_err().to_string();
    assert!(e.contains("expected trajectory 0 step 1"), "{e}");
    // Wrong header.
    let path = dir.path().join("h.csv");
    std::fs::write(&path, "a,b\n1,2\n").expect("write");
    let e = RobotDataset::load_csv(&path).unwrap_err().to_string();
    assert!(e.contains("header"), "{e}");
    // Empty file and missing file.
    std::fs::write(&path, "").expect("write");
    assert!(RobotDataset::load_csv(&path).is_err());
    assert!(RobotDataset::load_csv(&dir.path().join("missing.csv")).is_err());
}

#[test]
fn saving_over_a_file_never_leaves_it_half_written() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("d.csv");
    synthetic(2, 4).save_csv(&path).expect("save");
    // Saving into a folder that does not exist fails and leaves the first file intact.
    assert!(synthetic(5, 4).save_csv(&dir.path().join("nope/d.csv")).is_err());
    assert_eq!(RobotDataset::load_csv(&path).expect("load").trajectories.len(), 2);
}

#[test]
fn split_is_by_trajectory_and_seeded() {
    let data = synthetic(25, 4);
    let (tr, va) = data.split(0.2, 7).expect("split");
    assert_eq!((tr.len(), va.len()), (20, 5));
    for v in &va {
        assert!(!tr.contains(v), "a trajectory is in both halves");
    }
    let (tr2, _) = data.split(0.2, 7).expect("split");
    assert_eq!(tr, tr2);
    let (tr3, _) = data.split(0.2, 8).expect("split");
    assert_ne!(tr, tr3);
    assert!(RobotDataset { trajectories: vec![] }.split(0.2, 0).is_err());
    assert!(data.split(1.5, 0).is_err());
}

#[test]
fn normalisation_maps_training_data_inside_unit_interval() {
    let data = synthetic(4, 10);
    let mut norm = Normalization::fit(&data.trajectories).expect("fit");
    norm.fd_residual = Some(FdResidualStats::fit(&data.trajectories, 0.1).expect("residual statistics"));
    for input in IdmInput::ALL {
        let s = idm_samples(&data.trajectories, &norm, input).expect("samples");
        assert_eq!(s.len(), 4 * 8);
        assert!(
            s.inputs.iter().chain(&s.targets).all(|v| (0.0..=1.0).contains(v)),
            "{input:?}"
        );
        // The padding keeps the extremes away from 0 and 1 (sigmoid outputs need not saturate).
        let lo = s.targets.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = s.targets.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        assert!(lo > 0.03 && hi < 0.97, "{input:?}: {lo} {hi}");
    }
}
