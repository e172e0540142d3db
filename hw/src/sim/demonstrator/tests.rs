//! The synthetic demonstrators: the shipped and fresh participants, one demonstration's path and
//! speeds, adaptation with and without feedback.

use std::path::Path;

use rand::SeedableRng;

use super::*;
use crate::config::BenchConfig;
use crate::sim::mocap::MotionSource;
use crate::task::TaskScene;

#[test]
fn shipped_participants_parse_and_differ() {
    let ps = ParticipantConfig::shipped();
    assert_eq!(ps.len(), 4);
    for (i, a) in ps.iter().enumerate() {
        for b in &ps[i + 1..] {
            assert_ne!(a.habits, b.habits, "{} and {}", a.name, b.name);
        }
    }
}

#[test]
fn fresh_participants_parse_and_differ_from_the_shipped_ones() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/participants/fresh");
    let mut fresh = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("assets/participants/fresh") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            fresh.push(ParticipantConfig::load(&path).expect("valid"));
        }
    }
    assert!(fresh.len() >= 3, "{}", fresh.len());
    for f in &fresh {
        for s in ParticipantConfig::shipped() {
            assert_ne!(f.habits, s.habits, "{} copies {}", f.name, s.name);
        }
    }
}

#[test]
fn near_vial_speed_follows_haste_only_as_far_as_coupled() {
    let bench = BenchConfig::default_sim();
    let scene = TaskScene::new(&bench);
    // Time spent in the approach at full haste and at half of it.
    let approach_secs = |coupling: f64, haste: f64| {
        let mut cfg = ParticipantConfig::shipped().remove(1);
        cfg.style.near_vial_haste_coupling = coupling;
        cfg.variability = 0.0;
        let mut p = Participant::new(cfg, &bench);
        let mut traits = p.current();
        traits.haste = haste;
        p.restore(traits).expect("traits");
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let start = scene.random_demonstration_start(&mut rng);
        let m = p.demonstrate(&scene, &start, &mut rng);
        let n = (m.duration_secs() / 0.005) as usize;
        (0..n)
            .filter(|&k| m.phase_at(k as f64 * 0.005) == MotionPhase::Approach)
            .count() as f64
            * 0.005
    };
    let coupled = approach_secs(1.0, 0.5) / approach_secs(1.0, 1.0);
    let decoupled = approach_secs(0.0, 0.5) / approach_secs(0.0, 1.0);
    assert!(coupled > 1.6, "half the haste, {coupled} times the approach time");
    assert!((decoupled - 1.0).abs() < 0.15, "decoupled: {decoupled}");
}

#[test]
fn bad_participant_file_names_the_field() {
    let text = SHIPPED_PARTICIPANTS[0].1.replacen("haste = ", "haste = -", 1);
    let err = ParticipantConfig::from_toml_str(&text, "p.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("p.toml") && err.contains("habits.haste"), "{err}");
}

#[test]
fn demonstration_reaches_into_the_vial_and_adaptation_needs_feedback() {
    let bench = BenchConfig::default_sim();
    let scene = TaskScene::new(&bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    for cfg in ParticipantConfig::shipped() {
        let mut p = Participant::new(cfg, &bench);
        let start = scene.random_demonstration_start(&mut rng);
        let m = p.demonstrate(&scene, &start, &mut rng);
        let (_, tip, _) = m.sample(m.duration_secs());
        let c = scene.opening_centre_m();
        assert!(
            tip.position_m.z < c.z - scene.task.insertion_depth_m,
            "{}: {tip:?}",
            p.config.name
        );
        let before = p.current();
        p.no_feedback();
        assert_eq!(p.current(), before, "no feedback, no change from the habits");
        let times: Vec<f64> = (0..40).map(|k| k as f64 * 0.1).collect();
        let low = vec![0.1; 40];
        let res = vec![[0.01; 6]; 40];
        p.see_feedback(&m, &times, &low, &res);
        assert!(p.current().haste <= before.haste, "{}", p.config.name);
        let high = vec![1.0; 40];
        let after = p.current();
        p.see_feedback(&m, &times, &high, &res);
        assert_eq!(p.current(), after, "feasible feedback leaves the traits");
    }
}
