//! The status bar under the 3D view (never over it): the newest message, a live
//! measurement's progress whichever tab is on show, and all messages in a window on demand.
//! Notes fade after a while; errors and warnings stay until closed.

use eframe::egui;

use crate::ui::colors::{CAUTION, WARN};
use crate::ui::state::workbench::Notification;

use super::HexcalApp;

/// How long a note stays in the status bar (s); errors and warnings stay until closed.
const NOTE_SECONDS: f64 = 10.0;

impl HexcalApp {
    /// The status bar under the 3D view: the newest message, and all of them on demand.
    pub(super) fn status_bar(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        let measuring = self.wb.measure.progress();
        let notes = &mut self.wb.notes.items;
        for n in notes.iter() {
            if !self.note_times.iter().any(|(id, _)| *id == n.id) {
                self.note_times.push((n.id, now));
            }
        }
        // Notes fade after a while; errors and warnings stay until closed.
        let times = self.note_times.clone();
        let shown_since = |n: &Notification| {
            times
                .iter()
                .find(|(id, _)| *id == n.id)
                .map_or(now, |(_, t)| *t)
        };
        notes.retain(|n| n.error || n.warning || now - shown_since(n) < NOTE_SECONDS);
        self.note_times
            .retain(|(id, _)| notes.iter().any(|n| n.id == *id));
        // One frame when the oldest note is due to go, not a frame every half second
        // meanwhile (on a software renderer those frames cost the work a core).
        if let Some(first) = notes
            .iter()
            .filter(|n| !n.error && !n.warning)
            .map(shown_since)
            .reduce(f64::min)
        {
            let due = (first + NOTE_SECONDS - now).max(0.0) + 0.05;
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_secs_f64(due));
        }
        let mut close = None;
        let many = notes.len() > 1;
        let show_messages = &mut self.show_messages;
        ui.horizontal(|ui| {
            // The count first, from the right, so that a long note is cut before it rather
            // than running under it (the whole note is in the tooltip and in Messages).
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if many {
                    ui.toggle_value(show_messages, format!("{} messages", notes.len()));
                }
                // A live measurement's step, whichever tab is on show.
                if let Some((fraction, text)) = measuring {
                    ui.add(
                        egui::ProgressBar::new(fraction.unwrap_or(0.0))
                            .desired_width(260.0)
                            .animate(fraction.is_none())
                            .text(text),
                    );
                }
                ui.with_layout(
                    egui::Layout::left_to_right(egui::Align::Center),
                    |ui| match notes.last() {
                        Some(n) => {
                            let color = note_color(n);
                            if ui.small_button("×").on_hover_text("Dismiss").clicked() {
                                close = Some(n.id);
                            }
                            let label = egui::Label::new(egui::RichText::new(&n.text).color(color));
                            ui.add(label.truncate());
                        }
                        None => {
                            ui.weak("Ready");
                        }
                    },
                );
            });
        });
        if self.show_messages && notes.len() > 1 {
            egui::Window::new("Messages")
                .open(&mut self.show_messages)
                .default_width(520.0)
                .show(ui.ctx(), |ui| {
                    for n in notes.iter().rev() {
                        ui.horizontal(|ui| {
                            if ui.small_button("×").clicked() {
                                close = Some(n.id);
                            }
                            let color = note_color(n);
                            ui.add(
                                egui::Label::new(egui::RichText::new(&n.text).color(color)).wrap(),
                            );
                        });
                    }
                });
        }
        if let Some(id) = close {
            self.wb.notes.items.retain(|n| n.id != id);
        }
    }
}

/// Red for an error, amber for a warning, light grey for a note.
fn note_color(n: &Notification) -> egui::Color32 {
    if n.error {
        WARN
    } else if n.warning {
        CAUTION
    } else {
        egui::Color32::from_gray(220)
    }
}
