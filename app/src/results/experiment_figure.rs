//! The weighting experiment's figure: success against dose per arm, one panel per loss, habit
//! and phase, the hierarchical-bootstrap interval as a band (plotters bitmap backend).

use fabco_learning::experiment::weighting::{ExperimentSummary, WeightingDesign};
use fabco_render::Image;
use plotters::prelude::*;

/// Okabe–Ito's eight colours and two greys, one per arm in the design's order (unweighted
/// black).
fn colour(k: usize) -> RGBColor {
    const PALETTE: [RGBColor; 10] = [
        RGBColor(0, 0, 0),
        RGBColor(0, 114, 178),
        RGBColor(86, 180, 233),
        RGBColor(230, 159, 0),
        RGBColor(213, 94, 0),
        RGBColor(240, 228, 66),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(120, 120, 120),
        RGBColor(180, 180, 180),
    ];
    PALETTE[k % PALETTE.len()]
}

/// Panels on a grid of at most three columns, each `panel` pixels square-ish.
pub fn success_vs_dose(design: &WeightingDesign, summary: &ExperimentSummary) -> Result<Image, String> {
    let font = crate::figure_font::plotters_font();
    let n = summary.factors.len().max(1);
    let cols = design.factors.len().clamp(1, 3);
    let rows = n.div_ceil(cols);
    let (panel_w, panel_h) = (430u32, 330u32);
    let header = 90u32;
    // At least wide enough for the title and the legend, however few the panels.
    let (width, height) = ((panel_w * cols as u32).max(1000), panel_h * rows as u32 + header);
    let top_dose = design.doses.iter().copied().fold(0.0, f64::max).max(1e-6);
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (title, body) = root.split_vertically(header);
        title
            .draw_text(
                &format!(
                    "Success against dose per arm ({} seeds × {} trials per point; band: 95 % hierarchical bootstrap)",
                    design.seeds.len(),
                    design.trials
                ),
                &(font, 17).into_font().color(&BLACK),
                (12, 10),
            )
            .map_err(|e| e.to_string())?;
        let (mut legend_x, mut legend_y) = (12, 44);
        for (k, arm) in design.arms.iter().enumerate() {
            let c = colour(k);
            let label = arm.to_string();
            let step = 34 + 8 * label.len() as i32;
            if legend_x + step > width as i32 {
                legend_x = 12;
                legend_y += 24;
            }
            title
                .draw(&PathElement::new(
                    vec![(legend_x, legend_y), (legend_x + 22, legend_y)],
                    c.stroke_width(3),
                ))
                .map_err(|e| e.to_string())?;
            title
                .draw_text(
                    &label,
                    &(font, 14).into_font().color(&BLACK),
                    (legend_x + 28, legend_y - 8),
                )
                .map_err(|e| e.to_string())?;
            legend_x += step;
        }
        for (f, area) in summary.factors.iter().zip(body.split_evenly((rows, cols))) {
            let mut chart = ChartBuilder::on(&area)
                .caption(
                    format!("{}, {} loss", f.factor.describe(), f.loss.as_str().to_uppercase()),
                    (font, 16),
                )
                .margin(10)
                .x_label_area_size(38)
                .y_label_area_size(46)
                .build_cartesian_2d(-0.04 * top_dose..top_dose * 1.06, 0.0..1.0)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("dose (share of demonstrations with the habit)")
                .y_desc("success rate")
                .x_labels(design.doses.len().max(2))
                .x_label_formatter(&|x| format!("{:.0} %", x * 100.0))
                .y_label_formatter(&|y| format!("{:.0} %", y * 100.0))
                .label_style((font, 12))
                .axis_desc_style((font, 13))
                .draw()
                .map_err(|e| e.to_string())?;
            let arms = design.arms.len() as f64;
            for (k, &arm) in design.arms.iter().enumerate() {
                let c = colour(k);
                // Each arm a little to the side, so arms with the same success stay visible.
                let dodge = (k as f64 - (arms - 1.0) / 2.0) * 0.008 * top_dose;
                let pts: Vec<(f64, f64, f64, f64)> = design
                    .doses
                    .iter()
                    .filter_map(|&d| {
                        summary
                            .points
                            .iter()
                            .find(|p| {
                                p.factor == f.factor
                                    && p.loss == f.loss
                                    && p.arm == arm
                                    && (p.dose - d).abs() < 1e-12
                            })
                            .filter(|p| p.success.mean.is_finite())
                            .map(|p| {
                                let lo = if p.success.low.is_finite() {
                                    p.success.low
                                } else {
                                    p.success.mean
                                };
                                let hi = if p.success.high.is_finite() {
                                    p.success.high
                                } else {
                                    p.success.mean
                                };
                                (d + dodge, p.success.mean, lo, hi)
                            })
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let band: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|(x, _, _, hi)| (*x, *hi))
                    .chain(pts.iter().rev().map(|(x, _, lo, _)| (*x, *lo)))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(band, c.mix(0.12).filled())))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts.iter().map(|(x, m, _, _)| (*x, *m)).collect::<Vec<_>>(),
                        c.stroke_width(2),
                    )))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(
                        pts.iter()
                            .map(|(x, m, _, _)| Circle::new((*x, *m), 3, c.filled())),
                    )
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    let rgba = rgb.chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
    Ok(Image { width, height, rgba })
}
