//! The workload figure: one pair of bars per measure (with feedback, without), the height the
//! mean, the error bar ± one SD; drawn with plotters into an RGB buffer and written as PNG by
//! fabco-render. Text uses the Ubuntu font egui ships (`figure_font`), so no system font is
//! needed.

use plotters::prelude::*;

use super::TlxScale;
use super::analysis::WorkloadRow;

/// The two conditions' colours (colour-blind safe: blue and orange).
const WITH_FEEDBACK: RGBColor = RGBColor(0, 114, 178);
const WITHOUT_FEEDBACK: RGBColor = RGBColor(230, 159, 0);

/// Draw the figure of `rows` on `scale` as an RGBA image of `width` x `height` pixels.
pub fn workload_chart(
    rows: &[WorkloadRow],
    scale: TlxScale,
    width: u32,
    height: u32,
) -> Result<fabco_render::Image, String> {
    let font = crate::figure_font::plotters_font();
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let n = rows.len().max(1) as f64;
        let top = scale.max_value();
        let mut chart = ChartBuilder::on(&root)
            .caption("NASA-TLX: mean ± SD per subscale", (font, 22))
            .margin(12)
            .x_label_area_size(70)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n, 0.0..top)
            .map_err(|e| e.to_string())?;
        let labels: Vec<String> = rows.iter().map(|r| r.measure.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(rows.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let k = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 1e-6 {
                    labels.get(k).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .x_label_style((font, 13))
            .y_label_style((font, 13))
            .y_desc(format!("rating ({})", scale.name()))
            .axis_desc_style((font, 14))
            .draw()
            .map_err(|e| e.to_string())?;
        for (offset, colour, name, with_feedback) in [
            (0.12, WITH_FEEDBACK, "with feedback", true),
            (0.52, WITHOUT_FEEDBACK, "without feedback", false),
        ] {
            let bars = rows.iter().enumerate().filter_map(|(k, r)| {
                let ((mean, _), count) = r.side(with_feedback);
                (count > 0 && mean.is_finite()).then(|| {
                    let x0 = k as f64 + offset;
                    Rectangle::new([(x0, 0.0), (x0 + 0.36, mean)], colour.filled())
                })
            });
            chart
                .draw_series(bars)
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
            let errors = rows.iter().enumerate().filter_map(|(k, r)| {
                let ((mean, sd), count) = r.side(with_feedback);
                (count > 1 && sd.is_finite()).then(|| {
                    let x = k as f64 + offset + 0.18;
                    ErrorBar::new_vertical(
                        x,
                        (mean - sd).max(0.0),
                        mean,
                        (mean + sd).min(top),
                        BLACK.filled(),
                        8,
                    )
                })
            });
            chart.draw_series(errors).map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .label_font((font, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    let rgba = rgb.chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
    Ok(fabco_render::Image { width, height, rgba })
}
