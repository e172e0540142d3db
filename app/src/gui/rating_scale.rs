//! A NASA-TLX rating scale as one focusable widget: a row of tick marks between two anchors,
//! unanswered until set. Mouse: click a tick. Keyboard (when focused with Tab): the arrows step
//! by one (from unanswered, they start at the middle), Home and End jump to the ends.

use egui::{Key, Response, Sense, Ui, Vec2};

use crate::tlx::TlxScale;

/// Draw the scale; returns the response and the new position when the user changed it.
pub fn rating_scale(
    ui: &mut Ui,
    label: &str,
    scale: TlxScale,
    position: Option<u8>,
) -> (Response, Option<u8>) {
    let max = scale.positions() - 1;
    let size = Vec2::new(ui.available_width().min(460.0), 36.0);
    let (rect, response) = ui.allocate_exact_size(size, Sense::click());
    let mut new = None;
    if response.has_focus() {
        ui.memory_mut(|m| {
            m.set_focus_lock_filter(
                response.id,
                egui::EventFilter {
                    horizontal_arrows: true,
                    ..Default::default()
                },
            );
        });
        let (left, right, home, end) = ui.input(|i| {
            (
                i.key_pressed(Key::ArrowLeft),
                i.key_pressed(Key::ArrowRight),
                i.key_pressed(Key::Home),
                i.key_pressed(Key::End),
            )
        });
        let middle = max / 2;
        if home {
            new = Some(0);
        } else if end {
            new = Some(max);
        } else if right {
            new = Some(position.map_or(middle, |p| (p + 1).min(max)));
        } else if left {
            new = Some(position.map_or(middle, |p| p.saturating_sub(1)));
        }
    }
    let x_of = |p: u8| rect.left() + 8.0 + (rect.width() - 16.0) * f32::from(p) / f32::from(max);
    if response.clicked()
        && let Some(pos) = response.interact_pointer_pos()
    {
        let t = ((pos.x - rect.left() - 8.0) / (rect.width() - 16.0)).clamp(0.0, 1.0);
        new = Some((t * f32::from(max)).round() as u8);
    }
    let shown = new.or(position);
    let visuals = ui.style().interact(&response);
    let painter = ui.painter_at(rect.expand(2.0));
    // The ticks in the lower part, the "not answered" note above them.
    let y = rect.center().y + 6.0;
    painter.line_segment(
        [egui::pos2(x_of(0), y), egui::pos2(x_of(max), y)],
        visuals.fg_stroke,
    );
    for p in 0..=max {
        let h = if p % 2 == 0 { 7.0 } else { 4.0 };
        painter.line_segment(
            [egui::pos2(x_of(p), y - h), egui::pos2(x_of(p), y + h)],
            visuals.fg_stroke,
        );
    }
    match shown {
        Some(p) => {
            painter.circle_filled(egui::pos2(x_of(p), y), 7.0, ui.visuals().selection.bg_fill);
        }
        None => {
            painter.text(
                rect.center_top(),
                egui::Align2::CENTER_TOP,
                "not answered",
                egui::FontId::proportional(11.0),
                ui.visuals().warn_fg_color,
            );
        }
    }
    if response.has_focus() {
        painter.rect_stroke(rect, 3.0, ui.visuals().selection.stroke, egui::StrokeKind::Inside);
    }
    let value = shown.map_or(f64::NAN, |p| f64::from(p) * scale.step());
    let label = label.to_owned();
    response.widget_info(|| egui::WidgetInfo::slider(true, value, &label));
    (response, new.filter(|n| Some(*n) != position))
}
