//! What the window shows while work runs off the UI thread, and how often it looks: a
//! spinner that turns at that pace instead of asking for every frame as egui's does. On a
//! software renderer a frame costs 50–150 ms of a core, and the work (a plan, a map, a
//! Monte Carlo run, all on rayon's threads) shares the cores: with egui's spinner on the
//! Analysis tab the window's planner took twice as long as `hexcal plan`.

use std::time::Duration;

use eframe::egui;

/// How often the window draws while work runs (its progress line, a dialog's answer);
/// the work's end wakes the window at once. A frame takes 0.1–0.4 s of both cores on
/// lavapipe at 1600 × 1000: at four a second the window's planner took 1.7 s where
/// `hexcal plan` takes 0.85 s.
pub const BUSY_REPAINT: Duration = Duration::from_secs(1);

/// A turning arc, drawn at the window's pace while it is busy (it asks for no frames).
pub fn spinner(ui: &mut egui::Ui) {
    let size = ui.style().spacing.interact_size.y;
    let (rect, _) = ui.allocate_exact_size(egui::vec2(size, size), egui::Sense::hover());
    if !ui.is_rect_visible(rect) {
        return;
    }
    let color = ui.visuals().strong_text_color();
    let radius = rect.height().min(rect.width()) * 0.5 - 2.0;
    let start = ui.input(|i| i.time) * std::f64::consts::TAU;
    let points: Vec<egui::Pos2> = (0..=16)
        .map(|k| {
            let angle = start + f64::from(k) / 16.0 * 1.5 * std::f64::consts::PI;
            let (sin, cos) = angle.sin_cos();
            rect.center() + radius * egui::vec2(cos as f32, sin as f32)
        })
        .collect();
    ui.painter()
        .add(egui::Shape::line(points, egui::Stroke::new(3.0, color)));
}
