//! The panels: each a small view over the part of the state it shows, asking the app for
//! anything that opens a dialog or takes long through `request::Request`s.

pub mod analysis;
pub mod charts;
pub mod data;
pub mod identify;
pub mod import;
pub mod jog;
pub mod measure;

use eframe::egui;

/// Which tab the side panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Tab {
    #[default]
    Jog,
    Data,
    Identify,
    Analysis,
    Measure,
}

/// A button with its shortcut shown beside it and in its tooltip.
pub fn shortcut_button(
    ui: &mut egui::Ui,
    label: &str,
    shortcut: Option<&egui::KeyboardShortcut>,
) -> egui::Response {
    let mut b = egui::Button::new(label);
    if let Some(s) = shortcut {
        b = b.shortcut_text(ui.ctx().format_shortcut(s));
    }
    let r = ui.add(b);
    match shortcut {
        Some(s) => r.on_hover_text(ui.ctx().format_shortcut(s)),
        None => r,
    }
}
