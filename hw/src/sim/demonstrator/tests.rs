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

mod habits {
    use super::*;
    use crate::pose::Pose;

    fn pair(kind: HabitKind, phase: InjectionPhase, seed: u64) -> (HandMotion, HandMotion) {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        let person = Participant::new(ParticipantConfig::shipped().remove(1), &bench);
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let start = scene.random_demonstration_start(&mut rng);
        let injection = Injection {
            kind,
            phase,
            sizes: HabitSizes::default(),
        };
        let clean =
            person.demonstrate_with(&scene, &start, &mut rand::rngs::StdRng::seed_from_u64(seed), None);
        let with = person.demonstrate_with(
            &scene,
            &start,
            &mut rand::rngs::StdRng::seed_from_u64(seed),
            Some(&injection),
        );
        (clean, with)
    }

    /// Any difference at all: the same computation gives the same bits.
    fn moved(a: &Pose, b: &Pose) -> bool {
        a.position_m != b.position_m || a.rotation != b.rotation
    }

    /// Row times at the bench's control period over the whole motion.
    fn rows(m: &HandMotion) -> Vec<f64> {
        let n = (m.duration_secs() / 0.1).floor() as usize;
        (0..=n).map(|k| k as f64 * 0.1 + 0.013).collect()
    }

    #[test]
    fn each_habit_tags_exactly_the_rows_it_changes() {
        for kind in HabitKind::ALL {
            for phase in InjectionPhase::ALL {
                let (clean, with) = pair(kind, phase, 21);
                assert!(
                    clean.habit_tags(&rows(&clean)).iter().all(Option::is_none),
                    "a clean motion tags nothing"
                );
                assert_eq!(with.injected_habit(), Some(kind));
                let times = rows(&with);
                let tags = with.habit_tags(&times);
                let tagged = tags.iter().filter(|t| t.is_some()).count();
                assert!(tagged > 0, "{kind:?} in {phase:?} tags no row");
                assert!(tags.iter().flatten().all(|&t| t == kind));
                if kind == HabitKind::Pause {
                    // Tagged rows hold still; the rest is the clean motion, later by the pause.
                    let pause = HabitSizes::default().pause_secs;
                    let first = times
                        .iter()
                        .zip(&tags)
                        .find(|(_, t)| t.is_some())
                        .map(|(t, _)| *t);
                    let held = with.sample(first.unwrap_or(0.0)).0;
                    for (&t, tag) in times.iter().zip(&tags) {
                        let (g, _, _) = with.sample(t);
                        match tag {
                            Some(_) => assert!(!moved(&g, &held), "a pause row moved at {t}"),
                            None => {
                                let t_clean = if first.is_some_and(|f| t > f) {
                                    t - pause
                                } else {
                                    t
                                };
                                assert!(
                                    !moved(&g, &clean.sample(t_clean).0),
                                    "untagged row changed at {t}"
                                );
                            }
                        }
                    }
                } else {
                    for (&t, tag) in times.iter().zip(&tags) {
                        let changed = moved(&with.sample(t).0, &clean.sample(t).0);
                        assert_eq!(
                            changed,
                            tag.is_some(),
                            "{kind:?} in {phase:?} at {t}: changed {changed}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn spatial_habits_leave_the_limits_and_the_pause_does_not() {
        let bench = BenchConfig::default_sim();
        let limits = crate::limits::PoseLimits::from_config(&bench);
        for (kind, leaves) in [
            (HabitKind::WristBeyondLimit, true),
            (HabitKind::LeaveWorkspace, true),
            (HabitKind::Pause, false),
        ] {
            let (_, with) = pair(kind, InjectionPhase::Approach, 5);
            let outside = rows(&with).iter().any(|&t| !limits.contains(&with.sample(t).0));
            assert_eq!(outside, leaves, "{kind:?}");
        }
    }

    #[test]
    fn a_file_without_injected_habits_plans_the_same_motion_as_before() {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        for cfg in ParticipantConfig::shipped() {
            assert!(cfg.injected_habits.is_none());
            let person = Participant::new(cfg, &bench);
            let mut a = rand::rngs::StdRng::seed_from_u64(3);
            let mut b = rand::rngs::StdRng::seed_from_u64(3);
            let start = scene.random_demonstration_start(&mut a);
            let _ = scene.random_demonstration_start(&mut b);
            let m1 = person.demonstrate(&scene, &start, &mut a);
            let m2 = person.demonstrate_with(&scene, &start, &mut b, None);
            assert_eq!(m1.duration_secs().to_bits(), m2.duration_secs().to_bits());
            assert!(
                rand::Rng::random::<u64>(&mut a) == rand::Rng::random::<u64>(&mut b),
                "no extra draw"
            );
        }
    }

    #[test]
    fn bad_injected_habits_are_refused_with_the_field_named() {
        let text = ParticipantConfig::shipped_text(0);
        for (extra, field) in [
            (
                "[injected_habits]\njump_share = 1.5\n",
                "injected_habits.jump_share",
            ),
            (
                "[injected_habits]\njump_share = 0.6\npause_share = 0.6\n",
                "injected_habits",
            ),
            (
                "[injected_habits.sizes]\njump_m = -1.0\n",
                "injected_habits.sizes.jump_m",
            ),
            ("[injected_habits]\nphase = \"hover\"\n", "phase"),
        ] {
            let e = ParticipantConfig::from_toml_str(&format!("{text}\n{extra}"), "t.toml")
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains(field), "{extra}: {e}");
        }
        let ok = ParticipantConfig::from_toml_str(
            &format!("{text}\n[injected_habits]\nphase = \"insertion\"\nwrist_beyond_limit_share = 0.25\n"),
            "t.toml",
        )
        .expect("valid");
        assert_eq!(ok.injected_habits.phase, InjectionPhase::Insertion);
        assert!((ok.injected_habits.share(HabitKind::WristBeyondLimit) - 0.25).abs() < 1e-12);
    }
}
