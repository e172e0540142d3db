//! The paper's figures from the store: the feasibility transition over the demonstrations
//! (mean over participants with a ± SD band, per condition; plotters bitmap backend) and the
//! trajectory figure (a participant's accepted demonstrations with and without feedback in 3-D,
//! coloured by w; the project's own renderer, headless).

use anyhow::{Context, Result};
use fabco_hw::{BenchConfig, Pose6};
use fabco_render::scene::{Legend, Path as ScenePath};
use fabco_render::{ColorMap, Image, OffscreenTarget, OrbitCamera, RenderContext, Renderer};
use plotters::prelude::*;

use fabco_learning::report::TransitionPoint;

use crate::domain::Condition;
use crate::feedback_scene::{bench_scene, interface_points};
use crate::store::Store;

const WITH_FEEDBACK: RGBColor = RGBColor(0, 114, 178);
const WITHOUT_FEEDBACK: RGBColor = RGBColor(230, 159, 0);

/// Draw the transition figure ([`transition_chart`], [`super::TRANSITION_SIZE_PX`]) into the
/// PNG file `path` (`fabco report` and `fabco study` alike).
pub fn write_transition_png(
    points: &[TransitionPoint],
    path: &std::path::Path,
) -> Result<std::path::PathBuf> {
    let (w, h) = super::TRANSITION_SIZE_PX;
    let img = transition_chart(points, w, h).map_err(anyhow::Error::msg)?;
    fabco_render::export::save_png(&img, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(path.to_path_buf())
}

/// The transition figure as an RGBA image.
pub fn transition_chart(points: &[TransitionPoint], width: u32, height: u32) -> Result<Image, String> {
    let font = crate::figure_font::plotters_font();
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let n = points.len().max(1) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Feasibility over the demonstrations (mean over participants, ± SD band)",
                (font, 20),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(0.5..n + 0.5, 0.0..1.0)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("accepted demonstration")
            // Demonstrations are counted: labels at whole numbers only.
            .x_labels((points.len() + 1).min(12))
            .x_label_formatter(&|x| {
                if x.fract().abs() < 1e-9 && *x >= 1.0 {
                    format!("{}", x.round() as i64)
                } else {
                    String::new()
                }
            })
            .y_desc("mean feasibility w")
            .label_style((font, 13))
            .axis_desc_style((font, 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (colour, name, with) in [
            (WITH_FEEDBACK, "with feedback", true),
            (WITHOUT_FEEDBACK, "without feedback", false),
        ] {
            let side = |p: &TransitionPoint| if with { p.with_feedback } else { p.without_feedback };
            let present: Vec<(f64, f64, f64)> = points
                .iter()
                .filter(|p| side(p).2 > 0 && side(p).0.is_finite())
                .map(|p| {
                    let (m, sd, _) = side(p);
                    (p.index as f64, m, if sd.is_finite() { sd } else { 0.0 })
                })
                .collect();
            if present.is_empty() {
                continue;
            }
            let band: Vec<(f64, f64)> = present
                .iter()
                .map(|(x, m, sd)| (*x, (m + sd).min(1.0)))
                .chain(present.iter().rev().map(|(x, m, sd)| (*x, (m - sd).max(0.0))))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, colour.mix(0.2).filled())))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    present.iter().map(|(x, m, _)| (*x, *m)).collect::<Vec<_>>(),
                    colour.stroke_width(3),
                )))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3)));
        }
        chart
            .configure_series_labels()
            .label_font((font, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    let rgba = rgb.chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
    Ok(Image { width, height, rgba })
}

/// One participant's accepted demonstrations of one condition: the interface path and its
/// per-step w.
fn demonstrations_of(
    store: &Store,
    participant: i64,
    condition: Condition,
) -> Result<Vec<(Vec<Pose6>, Vec<f64>)>> {
    let mut out = Vec::new();
    for (_, d) in store
        .accepted_demonstrations(participant)?
        .into_iter()
        .filter(|(c, _)| *c == condition)
    {
        let stored = store.load_demonstration(d.id)?;
        let poses: Vec<Pose6> = stored.steps.iter().map(|st| st.interface).collect();
        let w: Vec<f64> = stored.steps.iter().map(|st| st.w.unwrap_or(f64::NAN)).collect();
        out.push((poses, w));
    }
    Ok(out)
}

/// The trajectory figure of `participant`: with feedback (left) and without (right), every
/// accepted demonstration coloured by w through viridis, from the same camera; `panel` is the
/// size of one side in pixels.
pub fn trajectory_figure(
    store: &Store,
    bench: &BenchConfig,
    participant: i64,
    panel: (u32, u32),
    ctx: &RenderContext,
) -> Result<Image> {
    let renderer = Renderer::new(&ctx.device, fabco_render::offscreen::OFFSCREEN_FORMAT, 4);
    let mut target = OffscreenTarget::new(&ctx.device, panel.0, panel.1, 4)?;
    let base = bench_scene(bench);
    let camera = OrbitCamera::framing(
        &base.bounds().context("the bench scene is empty")?,
        panel.0 as f32 / panel.1 as f32,
    );
    let mut sides = Vec::new();
    for condition in [Condition::WithFeedback, Condition::WithoutFeedback] {
        let mut scene = base.clone();
        if condition == Condition::WithoutFeedback {
            scene.legend = Some(Legend {
                title: "FEASIBILITY W".into(),
                map: ColorMap::VIRIDIS,
            });
        }
        for (poses, w) in demonstrations_of(store, participant, condition)? {
            let mut path =
                ScenePath::primary(interface_points(&poses), w.iter().map(|v| *v as f32).collect());
            path.width_px = 3.0;
            scene.paths.push(path);
        }
        sides.push(target.render(ctx, &renderer, &scene, &camera, 0.0)?);
    }
    let code = store.participant(participant)?.code;
    let mut figure = side_by_side(&sides[0], &sides[1]);
    titles(
        &mut figure,
        &[
            (0, format!("{code}: with feedback")),
            (panel.0, format!("{code}: without feedback")),
        ],
    )
    .map_err(anyhow::Error::msg)?;
    Ok(figure)
}

/// Write each (x, text) at the top of `img`, over what is there.
fn titles(img: &mut Image, texts: &[(u32, String)]) -> Result<(), String> {
    let font = crate::figure_font::plotters_font();
    let (w, h) = (img.width, img.height);
    let mut rgb: Vec<u8> = img.rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        for (x, text) in texts {
            root.draw(&Text::new(
                text.clone(),
                (*x as i32 + 16, 12),
                (font, 22).into_font().color(&BLACK),
            ))
            .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    for (dst, src) in img.rgba.chunks_mut(4).zip(rgb.chunks(3)) {
        dst[..3].copy_from_slice(src);
    }
    Ok(())
}

/// Two images of one height next to each other.
fn side_by_side(a: &Image, b: &Image) -> Image {
    let (w, h) = (a.width + b.width, a.height.max(b.height));
    let mut rgba = vec![255u8; (w * h * 4) as usize];
    for (img, x0) in [(a, 0), (b, a.width)] {
        for y in 0..img.height {
            let src = (y * img.width * 4) as usize;
            let dst = ((y * w + x0) * 4) as usize;
            rgba[dst..dst + (img.width * 4) as usize]
                .copy_from_slice(&img.rgba[src..src + (img.width * 4) as usize]);
        }
    }
    Image {
        width: w,
        height: h,
        rgba,
    }
}
