//! `fabco gpu-check`: the measurements of the GPU check (scripts/gpu/check.sh) that need the
//! binary: the adapter, training steps per second on wgpu and on the CPU, the feedback view's
//! frame time offscreen, and the reference images redrawn and compared with the goldens. Each
//! step is one row of the table; a step that fails is a row saying so, and the rest still run.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use fabco_hw::sim::{Participant, ParticipantConfig};
use fabco_hw::{BenchConfig, TaskScene};
use fabco_learning::MlpConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::pipeline::simulated_take;
use fabco_learning::policy::{PAPER_POLICY_HIDDEN, STATE_DIM};
use fabco_learning::presets::PAPER_DYNAMICS_HIDDEN;
use fabco_learning::speed::train_steps_per_sec;
use fabco_render::compare::{ImageTolerance, compare_images};
use fabco_render::{OffscreenTarget, OrbitCamera, RenderContext, Renderer, offscreen};
use glam::DVec3;
use rand::SeedableRng;

use crate::cli::GpuCheckArgs;
use crate::feedback_scene::demonstration_scene;

/// One row of the table.
struct Row {
    step: &'static str,
    backend: String,
    result: String,
    detail: String,
}

/// Run it: every step, then the table; an error only when no step could run at all.
pub fn run(bench: &BenchConfig, a: &GpuCheckArgs) -> Result<()> {
    let mut rows = Vec::new();
    let mut push = |step: &'static str, backend: &str, r: Result<(String, String)>| {
        let (result, detail) = match r {
            Ok(ok) => ok,
            Err(e) => ("FAILED".to_owned(), format!("{e:#}")),
        };
        println!("{step}\t{backend}\t{result}\t{detail}");
        rows.push(Row {
            step,
            backend: backend.to_owned(),
            result,
            detail,
        });
    };
    push("adapter", "wgpu", adapter());
    let idm_hidden = if a.smoke {
        vec![64, 64]
    } else {
        PAPER_DYNAMICS_HIDDEN.to_vec()
    };
    for (step, input_dim, hidden) in [
        ("idm train", 18, idm_hidden),
        ("policy train", STATE_DIM, PAPER_POLICY_HIDDEN.to_vec()),
    ] {
        let config = MlpConfig {
            input_dim,
            hidden,
            output_dim: 6,
            sigmoid_output: true,
        };
        for choice in [BackendChoice::Wgpu, BackendChoice::Cpu] {
            if a.smoke && choice == BackendChoice::Wgpu {
                // On a software rasteriser the first wgpu fit compiles its kernels for minutes.
                push(
                    step,
                    "wgpu",
                    Ok((
                        "SKIPPED".into(),
                        "smoke: wgpu training is measured on a GPU".into(),
                    )),
                );
                continue;
            }
            let steps = a.steps.unwrap_or(match (a.smoke, choice) {
                (true, _) => 3,
                (false, BackendChoice::Cpu) => 10,
                (false, _) => 50,
            });
            push(step, &choice.to_string(), train_speed(&config, choice, steps));
        }
    }
    let frames = if a.smoke { 5 } else { a.frames.max(1) };
    push(
        "feedback view 1280x720 MSAA 4",
        "wgpu",
        frame_times(bench, frames),
    );
    match &a.goldens {
        Some(dir) => push("goldens", "wgpu", goldens(dir)),
        None => push("goldens", "wgpu", Err(anyhow!("no --goldens folder given"))),
    }
    if let Some(path) = &a.table {
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening {}", path.display()))?;
        for r in &rows {
            writeln!(
                f,
                "{}\t{}\t{}\t{}",
                r.step,
                r.backend,
                r.result,
                r.detail.replace('\t', " ")
            )
            .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    if rows.iter().all(|r| r.result == "FAILED") {
        anyhow::bail!("every step of the GPU check failed");
    }
    Ok(())
}

/// The adapter the renderer and burn's wgpu backend pick, and every adapter wgpu sees.
fn adapter() -> Result<(String, String)> {
    let ctx = RenderContext::headless().context("no wgpu adapter")?;
    let i = &ctx.adapter_info;
    let others: Vec<String> = backend::adapters()
        .iter()
        .map(|a| format!("{} ({}, {})", a.name, a.device_type, a.backend))
        .collect();
    Ok((
        format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend),
        format!(
            "driver {} {}; training picks {}; all adapters: {}",
            i.driver,
            i.driver_info,
            backend::select(BackendChoice::Wgpu)?.description,
            others.join("; ")
        ),
    ))
}

fn train_speed(config: &MlpConfig, choice: BackendChoice, steps: usize) -> Result<(String, String)> {
    let selected = backend::select(choice)?;
    let sps = train_steps_per_sec(config, &selected, steps, 3)?;
    let widths: Vec<String> = std::iter::once(config.input_dim)
        .chain(config.hidden.iter().copied())
        .chain([config.output_dim])
        .map(|w| w.to_string())
        .collect();
    Ok((
        format!("{sps:.2} steps/s"),
        format!(
            "{} ({} parameters), batch 256, Adam, L1, {steps} steps after 3 of warm-up, on {}",
            widths.join("-"),
            config.num_params(),
            selected.description
        ),
    ))
}

/// A synthetic participant's take on the simulated bench, drawn as the feedback view shows it
/// (the path coloured by a ramp of w: the time does not depend on the colours), `frames` times
/// on the auto-rotation at 30 frames a second, each frame read back (so the GPU has finished).
fn frame_times(bench: &BenchConfig, frames: usize) -> Result<(String, String)> {
    let scene = TaskScene::new(bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let person = Participant::new(
        ParticipantConfig::shipped()
            .into_iter()
            .next()
            .context("no shipped participant")?,
        bench,
    );
    // The simulated motion capture's take, through the bench's own capture checks.
    let demo = simulated_take(
        &scene,
        bench,
        &mut rng,
        &mut |start, rng| person.demonstrate(&scene, start, rng),
        &mut |_| {},
    )?
    .demonstration;
    let n = demo.len().max(2);
    let w: Vec<f64> = (0..demo.len()).map(|i| i as f64 / (n - 1) as f64).collect();
    let tip = demo.pipette.last().map(|q| DVec3::new(q[0], q[1], q[2]));
    let s = demonstration_scene(bench, &demo.interface, tip, Some(&w));
    let ctx = RenderContext::headless()?;
    let (width, height, msaa) = (1280, 720, 4);
    let renderer = Renderer::new(&ctx.device, offscreen::OFFSCREEN_FORMAT, msaa);
    let mut frame = renderer.create_frame_data(&ctx.device);
    let target = OffscreenTarget::new(&ctx.device, width, height, msaa)?;
    let cam = OrbitCamera::framing(
        &s.bounds().context("an empty feedback scene")?,
        width as f32 / height as f32,
    );
    renderer.upload_scene(&ctx.device, &ctx.queue, &mut frame, &s, width, height);
    let mut ms = Vec::with_capacity(frames);
    for k in 0..=frames {
        let t = Instant::now();
        renderer.upload_camera(&ctx.queue, &frame, &cam, k as f32 / 30.0, width, height);
        target.draw(&ctx.device, &ctx.queue, &renderer, &frame);
        std::hint::black_box(target.read_image(&ctx.device, &ctx.queue)?);
        if k > 0 {
            // The first frame builds pipelines: not a steady frame.
            ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let mean = ms.iter().sum::<f64>() / ms.len() as f64;
    ms.sort_by(f64::total_cmp);
    let p95 = ms[((ms.len() as f64 * 0.95).ceil() as usize).clamp(1, ms.len()) - 1];
    Ok((
        format!("mean {mean:.2} ms, p95 {p95:.2} ms"),
        format!(
            "{frames} frames of a {}-step demonstration with read-back, median {:.2} ms, on {}",
            demo.len(),
            ms[ms.len() / 2],
            ctx.adapter_info.name
        ),
    ))
}

/// The reference images redrawn here against the goldens in `dir` (lavapipe's), under the
/// snapshots' tolerance.
fn goldens(dir: &Path) -> Result<(String, String)> {
    let ctx = RenderContext::headless()?;
    let tol = ImageTolerance::SNAPSHOT;
    let mut worst = 0.0_f64;
    let mut failed = Vec::new();
    let mut names = Vec::new();
    for (name, img) in fabco_render::reference::reference_images(&ctx)? {
        let path = dir.join(format!("{name}.png"));
        let golden =
            fabco_render::export::load_png(&path).with_context(|| format!("reading {}", path.display()))?;
        let d = compare_images(&golden, &img, &tol);
        worst = worst.max(d.differing_fraction);
        if !d.within {
            failed.push(format!("{name} ({:.3} %)", d.differing_fraction * 100.0));
        }
        names.push(name);
    }
    let verdict = if failed.is_empty() {
        format!("{} of {} within tolerance", names.len(), names.len())
    } else {
        format!(
            "{} of {} DIFFER: {}",
            failed.len(),
            names.len(),
            failed.join(", ")
        )
    };
    Ok((
        verdict,
        format!(
            "{} against {} (a pixel differs past {} per channel; at most {:.1} % may); worst {:.3} %; on {}",
            names.join(", "),
            dir.display(),
            tol.channel_tolerance,
            tol.max_differing_fraction * 100.0,
            worst * 100.0,
            ctx.adapter_info.name
        ),
    ))
}
