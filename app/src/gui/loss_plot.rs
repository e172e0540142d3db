//! Training curves with egui_plot: per network the training loss (dashed) and the validation
//! loss (solid) per epoch on a log scale, the kept checkpoint (best validation) marked.

use egui::Color32;
use egui_plot::{GridInput, GridMark, HoverPosition, Legend, Line, LineStyle, MarkerShape, Plot, Points};

use crate::jobs::Curve;

/// Colours of the networks, in the order they appear (IDM, FDM, then policies).
const COLOURS: [Color32; 6] = [
    Color32::from_rgb(31, 119, 180),
    Color32::from_rgb(214, 39, 40),
    Color32::from_rgb(44, 160, 44),
    Color32::from_rgb(148, 103, 189),
    Color32::from_rgb(255, 127, 14),
    Color32::from_rgb(23, 190, 207),
];

/// log10 of a loss for the plot (losses are positive; a zero is drawn at 1e-9).
fn log10(loss: f64) -> f64 {
    loss.max(1e-9).log10()
}

/// A loss written for the axis: 0.01, 0.003, 2e-4.
fn format_loss(loss: f64) -> String {
    if (1e-3..1e3).contains(&loss) {
        let digits = (-loss.log10().floor()).max(0.0) as usize;
        format!("{loss:.digits$}")
    } else {
        format!("{loss:.0e}")
    }
}

/// Grid lines of a log axis (the plot's y is log10 of the loss): thick at the decades, thin at
/// 2..9 times a decade.
fn log_axis_marks(input: &GridInput) -> Vec<GridMark> {
    let (low, high) = input.bounds;
    if !(low.is_finite() && high.is_finite()) || high <= low {
        return Vec::new();
    }
    let mut marks = Vec::new();
    for decade in (low.floor() as i32)..=(high.ceil() as i32) {
        for m in 1..=9 {
            let value = f64::from(decade) + f64::from(m).log10();
            if (low..=high).contains(&value) {
                marks.push(GridMark {
                    value,
                    step_size: if m == 1 { 1.0 } else { 0.1 },
                });
            }
        }
    }
    marks
}

/// Epoch-axis lines are at least this many times the plot's minimum grid spacing apart (8
/// points by default, so 64).
const EPOCH_GRID_SPACING_FACTOR: f64 = 8.0;

/// Grid lines of the epoch axis: one level of lines at a round step (1, 2 or 5 times a power of
/// ten, at least one epoch) that keeps them well apart. egui_plot's default spacer draws three
/// levels, so every tenth epoch carries two or three lines on top of each other; on a software
/// rasteriser each long line costs six triangles over every block it crosses, and the one
/// level raised the Training screen from 20.6-21.4 to 24.4-26.1 fps beside a training
/// (lavapipe, six runs, the manual's speeds chapter).
fn epoch_axis_marks(input: &GridInput) -> Vec<GridMark> {
    let (low, high) = input.bounds;
    if !(low.is_finite() && high.is_finite() && input.base_step_size.is_finite()) || high <= low {
        return Vec::new();
    }
    let wanted = (input.base_step_size * EPOCH_GRID_SPACING_FACTOR).max(1.0);
    // 1, 2, 5, 10, 20, 50, ...
    let mut k = 0u32;
    let mut step = 1.0;
    while step < wanted {
        k += 1;
        step = [1.0, 2.0, 5.0][(k % 3) as usize] * 10f64.powi((k / 3) as i32);
    }
    let first = (low / step).ceil() as i64;
    let last = (high / step).floor() as i64;
    (first..=last)
        .map(|i| GridMark {
            value: i as f64 * step,
            step_size: step,
        })
        .collect()
}

/// The axis label of a mark: at 1, 2 and 5 times a decade (others stay unlabelled).
fn log_axis_label(mark: GridMark) -> String {
    let loss = 10f64.powf(mark.value);
    let mantissa = loss / 10f64.powf(mark.value.floor());
    if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6) {
        format_loss(loss)
    } else {
        String::new()
    }
}

/// An app plot `height` points high, with a legend and no background of its own: the grid
/// marks the plot area, and on a software rasteriser (lavapipe) the fill of a large plot costs
/// more than the rest of the Training screen (measured: 44.8 vs 29.0 ms a frame beside a
/// training).
pub fn app_plot(id: &str, height: f32) -> Plot<'static> {
    Plot::new(id)
        .show_background(false)
        .height(height)
        .legend(Legend::default())
}

/// Draw `curves` into `ui`, `height` points high.
pub fn loss_plot(ui: &mut egui::Ui, id: &str, curves: &[Curve], height: f32) {
    app_plot(id, height)
        .x_axis_label("epoch")
        .y_axis_label("L1 loss (normalised units, log scale)")
        .x_grid_spacer(|input| epoch_axis_marks(&input))
        .y_grid_spacer(|input| log_axis_marks(&input))
        .y_axis_formatter(|mark, _| log_axis_label(mark))
        .label_formatter(|hover| {
            let (name, p) = match hover {
                HoverPosition::NearDataPoint {
                    plot_name, position, ..
                } => (format!("{plot_name}\n"), position),
                HoverPosition::Elsewhere { position } => (String::new(), position),
            };
            Some(format!(
                "{name}epoch {:.0}: {}",
                p.x,
                format_loss(10f64.powf(p.y))
            ))
        })
        .allow_scroll(false)
        .show(ui, |plot| {
            for (i, c) in curves.iter().enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                let series = |f: fn(&fabco_learning::EpochReport) -> f64| -> Vec<[f64; 2]> {
                    c.epochs.iter().map(|e| [e.epoch as f64, log10(f(e))]).collect()
                };
                plot.line(
                    Line::new(format!("{} training", c.model), series(|e| e.train_loss))
                        .color(colour)
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                );
                plot.line(
                    Line::new(format!("{} validation", c.model), series(|e| e.val_loss))
                        .color(colour)
                        .width(2.0),
                );
                if let Some(best) = c.best() {
                    plot.points(
                        Points::new(
                            format!("{} kept checkpoint (epoch {})", c.model, best.epoch),
                            vec![[best.epoch as f64, log10(best.val_loss)]],
                        )
                        .shape(MarkerShape::Diamond)
                        .radius(6.0)
                        .filled(true)
                        .color(colour),
                    );
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::{GridInput, epoch_axis_marks, format_loss, log_axis_label, log_axis_marks};

    #[test]
    fn losses_are_written_with_the_digits_they_need() {
        assert_eq!(format_loss(0.01), "0.01");
        assert_eq!(format_loss(0.035), "0.04");
        assert_eq!(format_loss(2.0), "2");
        assert_eq!(format_loss(2e-4), "2e-4");
    }

    #[test]
    fn the_epoch_axis_has_one_level_of_round_steps() {
        let values = |bounds: (f64, f64), base_step_size: f64| -> (Vec<f64>, Vec<f64>) {
            let marks = epoch_axis_marks(&GridInput {
                bounds,
                base_step_size,
            });
            (
                marks.iter().map(|m| m.value).collect(),
                marks.iter().map(|m| m.step_size).collect(),
            )
        };
        // 15 epochs over ~1100 points: 8 points are 0.11 epochs, lines want 0.87 -> every epoch.
        let (v, steps) = values((0.3, 15.4), 0.11);
        assert_eq!(v, (1..=15).map(f64::from).collect::<Vec<_>>());
        assert!(steps.iter().all(|s| (s - 1.0).abs() < 1e-12));
        // 150 epochs: 1.1 epochs per 8 points, lines want 8.8 -> every 10th; 300: 20; 600: 50.
        assert_eq!(values((0.0, 150.0), 1.1).0.len(), 16);
        assert_eq!(
            values((0.0, 150.0), 2.2).0,
            [0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0]
        );
        assert_eq!(values((-1.0, 151.0), 5.0).0, [0.0, 50.0, 100.0, 150.0]);
        // No duplicates, nothing for an empty or broken range.
        let (v, _) = values((0.0, 1000.0), 0.5);
        assert!(v.windows(2).all(|w| w[1] > w[0]));
        assert!(values((3.0, 3.0), 0.1).0.is_empty());
        assert!(values((0.0, f64::NAN), 0.1).0.is_empty());
    }

    #[test]
    fn the_log_axis_marks_decades_and_labels_one_two_five() {
        let marks = log_axis_marks(&GridInput {
            bounds: (-2.0, 0.0),
            base_step_size: 0.01,
        });
        // 0.01 .. 0.09 and 0.1 .. 0.9 and 1.
        assert_eq!(marks.len(), 19);
        let labels: Vec<String> = marks
            .iter()
            .map(|m| log_axis_label(*m))
            .filter(|l| !l.is_empty())
            .collect();
        assert_eq!(labels, ["0.01", "0.02", "0.05", "0.1", "0.2", "0.5", "1"]);
    }
}
