//! Training jobs in the study store: settings, every epoch, the end; bad values refused with
//! nothing stored changed; a job cut off by a closed or killed app is marked interrupted.

use fabco::store::{EpochRow, JobKind, JobState, Store, StoreError};

fn epoch(model: &str, epoch: usize, epochs: usize, val_loss: f64) -> EpochRow {
    EpochRow {
        model: model.into(),
        epoch,
        epochs,
        train_loss: val_loss * 0.9,
        val_loss,
        is_best: true,
        elapsed_s: epoch as f64,
    }
}

#[test]
fn a_job_keeps_its_settings_epochs_and_end_across_a_reopen() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.sqlite3");
    let id = {
        let mut s = Store::open(&path).expect("open");
        let id = s
            .create_training_job(JobKind::Dynamics, r#"{"seed": 3}"#, "flex (CPU)")
            .expect("job");
        for e in 1..=3 {
            s.record_epoch(id, &epoch("IDM", e, 3, 0.1 / e as f64))
                .expect("epoch");
        }
        // The FDM trains after the IDM.
        let fdm = EpochRow {
            elapsed_s: 4.0,
            ..epoch("FDM", 1, 2, 0.05)
        };
        s.record_epoch(id, &fdm).expect("epoch");
        s.end_training_job(id, JobState::Finished, None, Some("models/job1"))
            .expect("end");
        id
    };
    let s = Store::open(&path).expect("reopen");
    let row = s.training_job(id).expect("row");
    assert_eq!(
        (
            row.kind,
            row.state,
            row.backend.as_str(),
            row.model_dir.as_deref()
        ),
        (
            JobKind::Dynamics,
            JobState::Finished,
            "flex (CPU)",
            Some("models/job1")
        )
    );
    assert_eq!(row.settings_json, r#"{"seed": 3}"#);
    assert!(row.ended_at_unix_s.is_some_and(|t| t >= row.started_at_unix_s));
    let epochs = s.training_epochs(id).expect("epochs");
    assert_eq!(epochs.len(), 4);
    assert_eq!(
        epochs[2],
        epoch("IDM", 3, 3, 0.1 / 3.0),
        "in the order they finished"
    );
    assert_eq!(epochs[3].model, "FDM");
    assert_eq!(s.training_jobs().expect("all").len(), 1);
}

#[test]
fn bad_values_are_refused_and_what_was_stored_stays() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut s = Store::open(&dir.path().join("s.sqlite3")).expect("open");
    assert!(matches!(
        s.create_training_job(JobKind::Policies, "not json", "flex"),
        Err(StoreError::Invalid { .. })
    ));
    let id = s
        .create_training_job(JobKind::Policies, "{}", "flex")
        .expect("job");
    s.record_epoch(id, &epoch("FABCO", 1, 2, 0.2)).expect("epoch");
    for bad in [
        epoch("FABCO", 2, 2, f64::NAN),
        epoch("FABCO", 3, 2, 0.1),
        epoch("FABCO", 0, 2, 0.1),
    ] {
        let e = s.record_epoch(id, &bad).unwrap_err();
        assert!(matches!(e, StoreError::Invalid { .. }), "{e}");
    }
    // The same epoch twice is refused by the key.
    assert!(s.record_epoch(id, &epoch("FABCO", 1, 2, 0.2)).is_err());
    // A finished job needs its model folder, and only a finished one has one.
    assert!(s.end_training_job(id, JobState::Finished, None, None).is_err());
    assert!(
        s.end_training_job(id, JobState::Cancelled, None, Some("x"))
            .is_err()
    );
    assert!(s.end_training_job(id, JobState::Running, None, None).is_err());
    s.end_training_job(
        id,
        JobState::Cancelled,
        Some("cancelled after epoch 1 of 2"),
        None,
    )
    .expect("end");
    // An ended job is not ended again.
    assert!(matches!(
        s.end_training_job(id, JobState::Failed, Some("late"), None),
        Err(StoreError::NotFound(_))
    ));
    let row = s.training_job(id).expect("row");
    assert_eq!(row.state, JobState::Cancelled);
    assert_eq!(row.message.as_deref(), Some("cancelled after epoch 1 of 2"));
    assert_eq!(s.training_epochs(id).expect("epochs").len(), 1);
}

#[test]
fn a_job_still_running_when_the_store_is_next_opened_is_marked_interrupted() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.sqlite3");
    let (running, done) = {
        let mut s = Store::open(&path).expect("open");
        let done = s
            .create_training_job(JobKind::Dynamics, "{}", "flex")
            .expect("job");
        s.end_training_job(done, JobState::Failed, Some("boom"), None)
            .expect("end");
        let running = s
            .create_training_job(JobKind::Dynamics, "{}", "flex")
            .expect("job");
        s.record_epoch(running, &epoch("IDM", 1, 5, 0.3)).expect("epoch");
        (running, done)
    };
    let mut s = Store::open(&path).expect("reopen");
    assert_eq!(s.mark_interrupted_jobs().expect("mark"), 1);
    assert_eq!(s.training_job(running).expect("row").state, JobState::Interrupted);
    assert_eq!(s.training_job(done).expect("row").state, JobState::Failed);
    assert_eq!(
        s.training_epochs(running).expect("epochs").len(),
        1,
        "its epochs stay"
    );
    assert_eq!(s.mark_interrupted_jobs().expect("again"), 0);
}
