//! Benchmark of the bench workflow's hot paths (`cargo bench -p fabco --bench feedback_latency`):
//!
//! * one streaming feasibility update (the newest transition through the IDM and FDM), for
//!   the starter, quick and paper network sizes;
//! * the stop of a take to the coloured path in the view: resample the take, score it whole,
//!   build the scene, upload it and draw one 1280x720 MSAA 4x frame (waiting for the GPU by
//!   reading it back), for a ~50-step demonstration.
//!
//! The networks are trained for one epoch on a few trajectories: the timing depends on their
//! size only. `FABCO_BENCH_REPS` (default 200) sets the repetitions.
// A benchmark times the stages themselves (one-epoch networks of chosen sizes), so it calls the
// functions the app reaches only through `fabco_learning::pipeline` (app/clippy.toml).
#![expect(
    clippy::disallowed_methods,
    reason = "the benchmark times the stages' own functions"
)]

use std::time::Instant;

use fabco::demonstrate::LiveRecording;
use fabco::domain::StopReason;
use fabco::feedback_scene::demonstration_scene;
use fabco_hw::sim::{Participant, ParticipantConfig, SimTracker};
use fabco_hw::{BenchConfig, PoseTracker, RandomMotion, TaskScene, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::dynamics::{DynamicsSettings, FdmTarget};
use fabco_learning::keep_training;
use fabco_learning::presets::PAPER_DYNAMICS_HIDDEN;
use fabco_learning::{DynamicsKind, DynamicsModel, FeasibilitySettings, Scorer, TrainSettings};
use fabco_render::{OffscreenTarget, OrbitCamera, RenderContext, Renderer, offscreen};
use glam::DVec3;
use rand::SeedableRng;

fn median_ms(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let reps: usize = std::env::var("FABCO_BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let bench = BenchConfig::default_sim();
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let mut arm = sim_bench(&bench).expect("sim");
    let data =
        collect_random_motion(&mut arm, &RandomMotion::new(&bench), 12, 0, &mut |_| {}).expect("collect");
    let (train, val) = data.split(0.25, 0).expect("split");
    let model = |hidden: &[usize]| {
        let s = |seed| DynamicsSettings {
            hidden: hidden.to_vec(),
            train: TrainSettings {
                epochs: 1,
                seed,
                ..TrainSettings::default()
            },
            fdm_target: FdmTarget::Delta,
            idm_input: fabco_learning::IdmInput::FdResidual,
            control_period_secs: fabco_learning::dynamics::default_control_period_secs(),
        };
        let idm = DynamicsModel::train(DynamicsKind::Idm, &train, &val, &s(1), &cpu, &mut keep_training)
            .expect("idm");
        let fdm = DynamicsModel::train(DynamicsKind::Fdm, &train, &val, &s(2), &cpu, &mut keep_training)
            .expect("fdm");
        Scorer::new(idm, fdm, FeasibilitySettings::default()).expect("scorer")
    };
    // One synthetic take, its frames kept.
    let scene = TaskScene::new(&bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let person = Participant::new(ParticipantConfig::shipped().remove(1), &bench);
    let start = scene.random_demonstration_start(&mut rng);
    let motion = person.demonstrate(&scene, &start, &mut rng);
    let mut tracker =
        SimTracker::new(&motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(4)).expect("tracker");
    let mut frames = Vec::new();
    while let Some(f) = tracker.next_frame().expect("frame") {
        frames.push(f);
    }
    let ctx = RenderContext::headless().expect("adapter");
    let (w, h, msaa) = (1280, 720, 4);
    let renderer = Renderer::new(&ctx.device, offscreen::OFFSCREEN_FORMAT, msaa);
    let mut frame = renderer.create_frame_data(&ctx.device);
    let target = OffscreenTarget::new(&ctx.device, w, h, msaa).expect("target");
    for (name, hidden) in [
        ("starter 128-128-128", vec![128, 128, 128]),
        ("quick 256-256-256", vec![256, 256, 256]),
        ("paper 256-1024-2048-1024-256", PAPER_DYNAMICS_HIDDEN.to_vec()),
    ] {
        let scorer = model(&hidden);
        let p: Vec<[f64; 6]> = val[0].poses.clone();
        let n = if name.starts_with("paper") { reps / 4 } else { reps }.max(5);
        let mut stream = Vec::with_capacity(n);
        for k in 0..n {
            let i = 1 + k % (p.len() - 2);
            let t = Instant::now();
            std::hint::black_box(
                scorer
                    .score_transition(&p[i - 1], &p[i], &p[i + 1])
                    .expect("score"),
            );
            stream.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let mut stop = Vec::with_capacity(n / 4 + 1);
        let mut steps = 0;
        for _ in 0..(n / 4).max(3) {
            let mut rec = LiveRecording::new(&bench, "sim", bench.mocap.rate_hz);
            rec.push_frames(&frames, None).expect("frames");
            let t = Instant::now();
            let take = rec.finish(StopReason::SourceEnded, &bench);
            let scored = take.score(&scorer).expect("score");
            let demo = scored.take.demonstration.as_ref().expect("tracked");
            let report = scored.report.as_ref().expect("report");
            steps = demo.len();
            let tip = demo.pipette.last().map(|q| DVec3::new(q[0], q[1], q[2]));
            let s = demonstration_scene(&bench, &demo.interface, tip, Some(&report.pose_w));
            let cam = OrbitCamera::framing(&s.bounds().expect("bounds"), w as f32 / h as f32);
            renderer.upload_scene(&ctx.device, &ctx.queue, &mut frame, &s, w, h);
            renderer.upload_camera(&ctx.queue, &frame, &cam, 0.0, w, h);
            target.draw(&ctx.device, &ctx.queue, &renderer, &frame);
            std::hint::black_box(target.read_image(&ctx.device, &ctx.queue).expect("readback"));
            stop.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "{name}: streaming feasibility update {:.3} ms (median of {n}); stop -> coloured path drawn ({steps} steps, {w}x{h} MSAA {msaa}, incl. readback) {:.2} ms (median of {})",
            median_ms(stream),
            median_ms(stop.clone()),
            stop.len()
        );
    }
    println!(
        "on {} ({:?})",
        ctx.adapter_info.name, ctx.adapter_info.device_type
    );
}
