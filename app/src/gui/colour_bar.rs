//! The feasibility colour bar beside the 3-D view (drawn by egui, so it is text people and
//! accessibility tools can read, and absent in the condition without feedback).

use egui::{Color32, Rect, Sense, Stroke, Vec2};
use fabco_render::ColorMap;

/// Title of the colour bar (tests look for it).
pub const COLOUR_BAR_TITLE: &str = "Feasibility w";

/// Draw a vertical colour bar of `map` over [0, 1] with its title and ticks.
pub fn colour_bar_ui(ui: &mut egui::Ui, map: &ColorMap, height: f32) {
    ui.vertical(|ui| {
        ui.label(egui::RichText::new(COLOUR_BAR_TITLE).strong());
        let bar_w = 18.0;
        // Room for the tick labels right of the bar and half a line above and below it.
        let margin_y = 8.0;
        let (rect, _) =
            ui.allocate_exact_size(Vec2::new(bar_w + 84.0, height + 2.0 * margin_y), Sense::hover());
        let bar = Rect::from_min_size(rect.min + Vec2::new(0.0, margin_y), Vec2::new(bar_w, height));
        let painter = ui.painter_at(rect);
        let bands = 48;
        for i in 0..bands {
            let top = 1.0 - i as f32 / bands as f32;
            let c = map.srgb8(top - 0.5 / bands as f32);
            let y0 = bar.top() + i as f32 * bar.height() / bands as f32;
            let y1 = bar.top() + (i + 1) as f32 * bar.height() / bands as f32;
            painter.rect_filled(
                Rect::from_min_max(egui::pos2(bar.left(), y0), egui::pos2(bar.right(), y1 + 0.5)),
                0.0,
                Color32::from_rgb(c[0], c[1], c[2]),
            );
        }
        painter.rect_stroke(
            bar,
            0.0,
            Stroke::new(1.0, ui.visuals().text_color()),
            egui::StrokeKind::Outside,
        );
        for (t, text) in [(1.0, "1 feasible"), (0.5, "0.5"), (0.0, "0 infeasible")] {
            let y = bar.bottom() - t * bar.height();
            painter.line_segment(
                [egui::pos2(bar.right(), y), egui::pos2(bar.right() + 4.0, y)],
                Stroke::new(1.0, ui.visuals().text_color()),
            );
            painter.text(
                egui::pos2(bar.right() + 6.0, y),
                egui::Align2::LEFT_CENTER,
                text,
                egui::FontId::proportional(11.0),
                ui.visuals().text_color(),
            );
        }
    });
}
