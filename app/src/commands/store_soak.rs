//! `fabco store-soak` (hidden): accept synthetic demonstrations into a store one by one and
//! print `ACK <id>` after each commit. The durability test kills it with SIGKILL at a random
//! moment and checks that every acknowledged demonstration is in the store.

use std::io::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_hw::sim::ParticipantConfig;
use fabco_learning::FeasibilitySettings;
use fabco_learning::backend::{self, BackendChoice};

use crate::bench_session::{BenchSession, Phase};
use crate::cli::StoreSoakArgs;
use crate::demonstrate::{SyntheticSource, TeleopInput};
use crate::domain::Condition;
use crate::dynamics_models::{self, ModelSet};
use crate::store::{NewParticipant, Store};

/// Run it.
pub fn run(bench: &BenchConfig, a: &StoreSoakArgs, choice: BackendChoice, store_path: &Path) -> Result<()> {
    let mut store = Store::open(store_path)?;
    let backend = backend::select(choice)?;
    let set = ModelSet {
        dir: a.models.clone(),
        made_by: "fabco store-soak".into(),
        summary: String::new(),
    };
    let models =
        dynamics_models::load_and_register(&set, &backend, FeasibilitySettings::default(), &mut store)?;
    let cfg = ParticipantConfig::shipped().remove(1);
    let code = format!("soak-{}", std::process::id());
    let participant = store.create_participant(&NewParticipant {
        code,
        name: None,
        notes: "fabco store-soak".into(),
        synthetic_profile_toml: toml::to_string(&cfg).ok(),
    })?;
    let source = Box::new(SyntheticSource::new(cfg, bench, None)?);
    let mut session = BenchSession::open(
        &mut store,
        bench,
        participant,
        Condition::WithFeedback,
        a.count,
        source,
        models,
    )?;
    let mut out = std::io::stdout().lock();
    let input = TeleopInput::default();
    for _ in 0..a.count {
        // Simulated time: the take plays as fast as it can be computed.
        session.start(0.0)?;
        let mut t = 0.0;
        while matches!(session.phase, Phase::Recording { .. }) {
            t += 0.05;
            session.tick(t, &input)?;
        }
        let saved = if session
            .review()
            .is_some_and(crate::bench_session::Review::is_rejected)
        {
            session.redo(&mut store)?
        } else {
            session.accept(&mut store)?
        };
        writeln!(out, "ACK {} {}", saved.demonstration_id, saved.status.as_str()).context("stdout")?;
        out.flush().context("stdout")?;
    }
    Ok(())
}
