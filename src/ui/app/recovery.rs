//! The recovery file: the session written whenever the document changes, cleared on a
//! clean exit, and a run that did not exit cleanly offered back at the next start (nothing
//! is written until the user restores or discards it).

use std::path::Path;

use eframe::egui;

use crate::ui::request::Request;
use crate::ui::state::session::Recovery;

use super::HexcalApp;

impl HexcalApp {
    /// Keeps a recovery file in `dir`; one left by a run that did not exit cleanly is
    /// offered back first (and nothing is written until the user decides).
    pub fn enable_recovery(&mut self, dir: &Path) {
        let recovery = Recovery::in_dir(dir);
        match recovery.pending() {
            Some(Ok(s)) => {
                eprintln!(
                    "found the recovery file {} of a run that did not exit cleanly ({}): offered in the window",
                    recovery.path.display(),
                    s.describe()
                );
                self.recovery_offer = Some(s);
            }
            Some(Err(e)) => eprintln!("warning: ignoring a damaged recovery file: {e}"),
            None => {}
        }
        self.recovery = Some(recovery);
    }

    /// Writes the recovery file when the document changed (after any offer is settled).
    pub(super) fn save_recovery(&mut self) {
        if self.recovery_offer.is_some() {
            return;
        }
        let generation = self.wb.generation();
        let Some(r) = &mut self.recovery else { return };
        if let Err(e) = r.save(generation, &self.wb.session()) {
            eprintln!("warning: cannot write the recovery file: {e}");
            // Once is enough: stop trying rather than warn every frame.
            self.recovery = None;
        }
    }

    /// The offer to restore the work of a run that did not exit cleanly.
    pub(super) fn recovery_dialog(&mut self, ctx: &egui::Context, requests: &mut Vec<Request>) {
        let Some(s) = &self.recovery_offer else {
            return;
        };
        egui::Modal::new(egui::Id::unique("recovery-offer")).show(ctx, |ui| {
            ui.set_max_width(460.0);
            ui.heading("Restore the last session?");
            ui.label("hexcal did not close cleanly last time. Its work was kept:");
            ui.label(s.describe());
            ui.horizontal(|ui| {
                if ui.button("Restore").clicked() {
                    requests.push(Request::RestoreRecovery);
                }
                if ui
                    .button("Discard")
                    .on_hover_text("Start with the demo and delete the recovery file")
                    .clicked()
                {
                    requests.push(Request::DiscardRecovery);
                }
            });
        });
    }
}
