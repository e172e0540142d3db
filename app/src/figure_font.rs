//! The font of every plotters figure (the workload bars, the feasibility transition, the
//! titles of the trajectory figure): the Ubuntu font egui ships, registered with plotters once,
//! so no system font is needed.

use std::sync::Once;

use plotters::style::FontStyle;

const NAME: &str = "fabco-sans";
static REGISTER: Once = Once::new();

/// The registered font's family name for plotters text styles.
pub fn plotters_font() -> &'static str {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font shipped inside egui; a failure here would only
        // mean missing text, which the figure shows.
        let _ = plotters::style::register_font(NAME, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
    NAME
}
