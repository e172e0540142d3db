//! Habits injected into recorded demonstrations: the weighting experiment on a lab's own
//! demonstrations (`fabco experiment weighting --demonstrations-from STORE`). A recorded
//! demonstration has no planned motion, so its phases are found on the recorded pipette-tip
//! path, and the habit is added to the recorded poses as the simulated demonstrator adds it to
//! its hand (the same placement and offsets, [`super::habits`]):
//!
//! - the insertion begins at the first step whose tip is at most [`RIM_TOLERANCE_M`] above the
//!   vial's rim and within the opening's radius of its axis;
//! - the approach begins at the first earlier step whose tip is within [`APPROACH_RADIUS_M`] of
//!   the opening's centre (the simulated demonstrators hover 2–6 cm above the rim before the
//!   descent);
//! - the transport is everything before.
//!
//! The habit is placed at the start of its phase, as in the simulation, with a seeded sideways
//! direction. Every pose of the interface moves with the hand; the pipette keeps its recorded
//! offset from the interface (a rigid grasp). A pause repeats the pose at its start for its
//! length (the rest follows later). A demonstration without the phase stays clean.

use glam::DVec3;
use rand::Rng;

use super::habits::{HabitKind, HabitLimits, Injection, InjectionPhase, PlacedInjection};
use crate::config::BenchConfig;
use crate::demonstration::Demonstration;
use crate::error::HwResult;
use crate::pose::Pose;
use crate::task::TaskScene;

/// How far above the rim the tip may be when the insertion begins, metres.
pub const RIM_TOLERANCE_M: f64 = 0.002;
/// How close to the opening's centre the tip is when the approach begins, metres.
pub const APPROACH_RADIUS_M: f64 = 0.08;

/// The first step of each phase of `demo` (transport at 0), `None` when the tip never gets
/// there.
pub fn phase_starts(demo: &Demonstration, scene: &TaskScene) -> [Option<usize>; 3] {
    let centre = scene.opening_centre_m();
    let radius = scene.scene.vial_opening_diameter_m / 2.0;
    let rim = scene.rim_z_m();
    let tip = |t: usize| DVec3::new(demo.pipette[t][0], demo.pipette[t][1], demo.pipette[t][2]);
    let insertion = (0..demo.len()).find(|&t| {
        let p = tip(t);
        p.z <= rim + RIM_TOLERANCE_M && (p - centre).truncate().length() <= radius
    });
    let end = insertion.unwrap_or(demo.len());
    let approach = (0..end).find(|&t| tip(t).distance(centre) <= APPROACH_RADIUS_M);
    [Some(0), approach.or(insertion), insertion]
}

/// `demo` with `injection` added (see the module docs) and the habit tag of every step of
/// the result; `rng` draws the sideways direction.
pub fn inject_into_recorded(
    demo: &Demonstration,
    scene: &TaskScene,
    bench: &BenchConfig,
    injection: &Injection,
    rng: &mut impl Rng,
) -> HwResult<(Demonstration, Vec<Option<HabitKind>>)> {
    demo.validate()?;
    let angle = rng.random_range(0.0..std::f64::consts::TAU);
    let side = DVec3::new(angle.cos(), angle.sin(), 0.0);
    let phase = match injection.phase {
        InjectionPhase::Transport => 0,
        InjectionPhase::Approach => 1,
        InjectionPhase::Insertion => 2,
    };
    let Some(k0) = phase_starts(demo, scene)[phase] else {
        return Ok((demo.clone(), vec![None; demo.len()]));
    };
    let t_start = demo.time_secs[0];
    let t0 = demo.time_secs[k0] - t_start;
    let grip0 = Pose::from_pose6(&demo.interface[k0])?;
    let placed = PlacedInjection::place(injection, t0, &grip0, side, &HabitLimits::of_bench(bench));
    let mut out = demo.clone();
    let mut tags = vec![None; demo.len()];
    if injection.kind == HabitKind::Pause {
        let dt = demo.control_period_secs;
        let copies = (placed.window_secs / dt).round() as usize;
        let at = k0 + 1;
        for v in [&mut out.interface, &mut out.pipette] {
            let held = v[k0];
            v.splice(at..at, std::iter::repeat_n(held, copies));
        }
        let opening = out.gripper_opening_m[k0];
        out.gripper_opening_m
            .splice(at..at, std::iter::repeat_n(opening, copies));
        let tracked = out.tracked[k0];
        out.tracked.splice(at..at, std::iter::repeat_n(tracked, copies));
        out.time_secs = (0..out.interface.len())
            .map(|i| t_start + i as f64 * dt)
            .collect();
        tags.splice(at..at, std::iter::repeat_n(Some(HabitKind::Pause), copies));
        out.validate()?;
        return Ok((out, tags));
    }
    for t in 0..demo.len() {
        let time = demo.time_secs[t] - t_start;
        if !placed.changes(time) {
            continue;
        }
        let before = Pose::from_pose6(&demo.interface[t])?;
        let pipette = Pose::from_pose6(&demo.pipette[t])?;
        let mut after = before;
        placed.apply(time, &mut after);
        // The pipette rides on the hand: the same rotation about the grip, then its offset.
        let turn = after.rotation * before.rotation.inverse();
        let moved = Pose {
            position_m: after.position_m + turn * (pipette.position_m - before.position_m),
            rotation: (turn * pipette.rotation).normalize(),
        };
        out.interface[t] = after.to_pose6();
        out.pipette[t] = moved.to_pose6();
        tags[t] = Some(injection.kind);
    }
    crate::pose::unwrap_angles(&mut out.interface);
    crate::pose::unwrap_angles(&mut out.pipette);
    out.validate()?;
    Ok((out, tags))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{HabitSizes, Participant, ParticipantConfig, capture_take};
    use rand::SeedableRng;

    fn recorded(seed: u64) -> (Demonstration, TaskScene, BenchConfig) {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let person = Participant::new(ParticipantConfig::shipped().remove(0), &bench);
        let start = scene.random_demonstration_start(&mut rng);
        let motion = person.demonstrate(&scene, &start, &mut rng);
        let (_, demo) = capture_take(&motion, &bench, seed).expect("capture");
        (demo.expect("tracked"), scene, bench)
    }

    #[test]
    fn the_phases_of_a_recorded_demonstration_follow_each_other() {
        let (demo, scene, _) = recorded(3);
        let [transport, approach, insertion] = phase_starts(&demo, &scene);
        let (a, i) = (approach.expect("approach"), insertion.expect("insertion"));
        assert!(
            transport == Some(0) && 0 < a && a < i && i < demo.len(),
            "{a} {i} of {}",
            demo.len()
        );
    }

    #[test]
    fn a_jump_moves_the_hand_and_the_pipette_together_on_its_tagged_steps_only() {
        let (demo, scene, bench) = recorded(4);
        let inj = Injection {
            kind: HabitKind::Jump,
            phase: InjectionPhase::Approach,
            sizes: HabitSizes::default(),
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let (out, tags) = inject_into_recorded(&demo, &scene, &bench, &inj, &mut rng).expect("inject");
        assert_eq!(out.len(), demo.len());
        assert!(tags.iter().any(Option::is_some));
        for t in 0..demo.len() {
            let moved_i = (0..3)
                .map(|k| (out.interface[t][k] - demo.interface[t][k]).abs())
                .fold(0.0, f64::max);
            let moved_p = (0..3)
                .map(|k| (out.pipette[t][k] - demo.pipette[t][k]).abs())
                .fold(0.0, f64::max);
            if tags[t].is_some() {
                assert!(
                    moved_i > 0.01 && (moved_i - moved_p).abs() < 1e-9,
                    "step {t}: {moved_i} {moved_p}"
                );
            } else {
                assert!(moved_i == 0.0 && moved_p == 0.0, "untagged step {t} moved");
            }
        }
    }

    #[test]
    fn a_pause_lengthens_the_recording_by_its_length() {
        let (demo, scene, bench) = recorded(5);
        let inj = Injection {
            kind: HabitKind::Pause,
            phase: InjectionPhase::Approach,
            sizes: HabitSizes::default(),
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let (out, tags) = inject_into_recorded(&demo, &scene, &bench, &inj, &mut rng).expect("inject");
        let added = out.len() - demo.len();
        assert_eq!(
            added,
            (HabitSizes::default().pause_secs / demo.control_period_secs).round() as usize
        );
        assert_eq!(tags.iter().filter(|t| t.is_some()).count(), added);
        assert_eq!(tags.len(), out.len());
    }
}
