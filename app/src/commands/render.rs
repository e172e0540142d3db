//! `fabco render`: the feedback view of a pose sequence to PNG or an animated turntable.

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_render::{OffscreenTarget, OrbitCamera, RenderContext, Renderer, export};

use crate::cli::RenderArgs;
use crate::feedback_scene::{ViewOptions, feedback_scene};
use crate::path_file::ScalarSequence;

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("size `{s}` is not WIDTHxHEIGHT"))?;
    let w: u32 = w.trim().parse().with_context(|| format!("width in `{s}`"))?;
    let h: u32 = h.trim().parse().with_context(|| format!("height in `{s}`"))?;
    if w == 0 || h == 0 {
        bail!("size `{s}` must be positive");
    }
    Ok((w, h))
}

/// Run it.
pub fn run(bench: &BenchConfig, a: &RenderArgs) -> Result<()> {
    if ![1, 4].contains(&a.msaa) {
        bail!("--msaa must be 1 or 4, got {}", a.msaa);
    }
    let (w, h) = parse_size(&a.size)?;
    let seq = ScalarSequence::load(&a.input, a.trajectory, bench)?;
    let opts = ViewOptions {
        pipette_step: a.pipette_step,
        axes_every: a.axes_every,
    };
    let scene = feedback_scene(bench, &seq, &[], opts);
    let bounds = scene.bounds().context("nothing to draw")?;
    let camera = OrbitCamera::framing(&bounds, w as f32 / h as f32);
    let ctx = RenderContext::headless()?;
    let renderer = Renderer::new(&ctx.device, fabco_render::offscreen::OFFSCREEN_FORMAT, a.msaa);
    let mut target = OffscreenTarget::new(&ctx.device, w, h, a.msaa)?;
    match a.turntable {
        None => {
            let img = target.render(&ctx, &renderer, &scene, &camera, a.time)?;
            export::save_png(&img, &a.out)?;
            println!(
                "wrote {} ({w}x{h}, t = {} s, {} poses) on {}",
                a.out.display(),
                a.time,
                seq.positions_m.len(),
                ctx.adapter_info.name
            );
        }
        Some(0) => bail!("--turntable needs at least one frame"),
        Some(n) => {
            let period_secs = std::f32::consts::TAU / camera.spin_radps;
            let frame_secs = period_secs / n as f32;
            let frames = (0..n)
                .map(|k| target.render(&ctx, &renderer, &scene, &camera, a.time + k as f32 * frame_secs))
                .collect::<Result<Vec<_>, _>>()?;
            export::save_apng(&frames, frame_secs, &a.out)?;
            println!(
                "wrote {} ({n}-frame turntable, {w}x{h}, {frame_secs:.2} s per frame)",
                a.out.display()
            );
        }
    }
    Ok(())
}
