//! Carrying out requests: every [`Request`] a view, a menu or a shortcut makes comes
//! here once the frame is drawn, and becomes a [`Workbench`] action, a dialog, a job on a
//! helper thread or a change of tab. Failures become notifications.
//!
//! [`Workbench`]: crate::ui::state::Workbench

use std::path::PathBuf;

use eframe::egui;

use crate::ui::request::{NewDocument, Request};
use crate::ui::state::paths;
use crate::ui::state::view::FitTarget;
use crate::ui::views::Tab;

use super::HexcalApp;

impl HexcalApp {
    pub(super) fn start_identify(&mut self, ctx: &egui::Context) {
        let ctx = ctx.clone();
        if let Err(e) = self.wb.start_identify(move || ctx.request_repaint()) {
            self.wb.notes.report(&e);
        }
    }

    /// Makes the wizard's frames the measurement set and closes it, on to identification;
    /// on failure the wizard stays open and the old measurements stay loaded.
    pub fn use_imported_frames(&mut self) {
        match self.wb.use_imported_frames() {
            Ok(()) => self.tab = Tab::Identify,
            Err(e) => self.wb.notes.report(&e),
        }
    }

    /// Carries out one request (views, menus, shortcuts and tests all come through here).
    pub fn handle_request(&mut self, ctx: &egui::Context, r: Request) {
        match r {
            Request::Dialog(d) => self.open_dialog(d),
            Request::OpenPath(p) => self.open_path(&paths::from_start(&p)),
            Request::New(kind) => {
                self.wb.new_document(kind);
                if kind == NewDocument::Empty {
                    self.tab = Tab::Data;
                }
            }
            Request::OpenDemo => self.wb.open_demo(),
            Request::Close(role) => self.wb.close(role),
            Request::Identify => self.start_identify(ctx),
            Request::ChooseModel => {
                let waker = ctx.clone();
                if let Err(e) = self.wb.start_choose_model(move || waker.request_repaint()) {
                    self.wb.notes.report(&e);
                }
            }
            Request::CancelIdentify => {
                if let Some(j) = &self.wb.job {
                    j.cancel();
                }
            }
            Request::ImportFeatures => {
                self.wb.open_import();
            }
            Request::UseImported => self.use_imported_frames(),
            Request::CloseImport => self.wb.close_import(),
            Request::RestoreRecovery => {
                if let Some(s) = self.recovery_offer.take() {
                    let origin = self
                        .recovery
                        .as_ref()
                        .map_or_else(|| PathBuf::from("recovery file"), |r| r.path.clone());
                    match self.wb.apply_session(s, &origin) {
                        Ok(()) => {
                            eprintln!("restored the recovery file {}", origin.display());
                            self.wb.notes.info("Restored the work of the last session");
                        }
                        Err(e) => self.wb.notes.report(&e),
                    }
                }
            }
            Request::DiscardRecovery => {
                self.recovery_offer = None;
                if let Some(r) = &mut self.recovery {
                    r.clear();
                }
                eprintln!("discarded the recovery file");
            }
            Request::Fit => match &mut self.wb.import {
                Some(w) => w.fit_requested = true,
                None => self.wb.view.fit = Some(FitTarget::Scene),
            },
            Request::FitMeasured => self.wb.view.fit = Some(FitTarget::Measured),
            Request::ViewPreset(preset) => self.wb.view.camera.preset(preset),
            Request::ResetJog => self.wb.reset_jog(),
            Request::JogTo(p) => {
                self.wb.jog_to(p);
            }
            Request::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
            Request::SaveScreenshot => {
                let slot = self.screenshot_image.clone();
                let waker = ctx.clone();
                ctx.request_screenshot(move |img| {
                    if let Ok(mut s) = slot.lock() {
                        *s = Some(img);
                    }
                    waker.request_repaint();
                });
            }
        }
    }
}
