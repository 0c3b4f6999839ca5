//! The menu bar and the keyboard shortcuts: both only push [`Request`]s, carried out with
//! the views' own once the frame is drawn.

use eframe::egui;

use crate::ui::request::{Dialog, NewDocument, Request, SetRole};
use crate::ui::shortcuts as sc;
use crate::ui::state::paths;

use super::HexcalApp;

impl HexcalApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context, requests: &mut Vec<Request>) {
        let typing = ctx.egui_wants_keyboard_input();
        ctx.input_mut(|i| {
            // The longer combinations first: Ctrl+Shift+S must not also be Ctrl+S.
            for (s, r) in [
                (sc::SCREENSHOT, Request::SaveScreenshot),
                (sc::SAVE_CALIBRATED, Request::Dialog(Dialog::SaveCalibrated)),
                (sc::WRITE_REPORT, Request::Dialog(Dialog::WriteReport)),
                (sc::SAVE_SESSION, Request::Dialog(Dialog::SaveSession)),
                (sc::NEW, Request::New(NewDocument::DemoRobot)),
                (sc::OPEN_ROBOT, Request::Dialog(Dialog::OpenRobot)),
                (sc::IMPORT, Request::Dialog(Dialog::ImportMeasurements)),
                (sc::IDENTIFY, Request::Identify),
            ] {
                if i.consume_shortcut(&s) {
                    requests.push(r);
                }
            }
            if !typing {
                for (s, r) in [
                    (sc::FIT, Request::Fit),
                    (sc::FIT_MEASURED, Request::FitMeasured),
                    (sc::HOME, Request::ResetJog),
                ] {
                    if i.consume_shortcut(&s) {
                        requests.push(r);
                    }
                }
            }
        });
    }

    pub(super) fn menu(&mut self, ui: &mut egui::Ui, requests: &mut Vec<Request>) {
        let item = |ui: &mut egui::Ui, label: &str, s: Option<&egui::KeyboardShortcut>| {
            let mut b = egui::Button::new(label);
            if let Some(s) = s {
                b = b.shortcut_text(ui.ctx().format_shortcut(s));
            }
            ui.add(b).clicked()
        };
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                for (label, shortcut, request) in [
                    (
                        "New (demo robot, no data)",
                        Some(&sc::NEW),
                        Request::New(NewDocument::DemoRobot),
                    ),
                    ("New (no robot)", None, Request::New(NewDocument::Empty)),
                    ("Open demo", None, Request::OpenDemo),
                ] {
                    if item(ui, label, shortcut) {
                        requests.push(request);
                    }
                }
                ui.separator();
                for (label, shortcut, dialog) in [
                    ("Open robot…", Some(&sc::OPEN_ROBOT), Dialog::OpenRobot),
                    (
                        "Import measurements…",
                        Some(&sc::IMPORT),
                        Dialog::ImportMeasurements,
                    ),
                    ("Import validation set…", None, Dialog::ImportValidation),
                ] {
                    if item(ui, label, shortcut) {
                        requests.push(Request::Dialog(dialog));
                    }
                }
                if item(ui, "Import CMM features…", None) {
                    requests.push(Request::ImportFeatures);
                }
                for role in [SetRole::Calibration, SetRole::Validation] {
                    let open = self.wb.doc.set(role).is_some();
                    if ui
                        .add_enabled(open, egui::Button::new(format!("Close {}", role.name())))
                        .clicked()
                    {
                        requests.push(Request::Close(role));
                    }
                }
                ui.separator();
                let has = self.wb.doc.result.is_some();
                ui.add_enabled_ui(has, |ui| {
                    for (label, shortcut, dialog) in [
                        (
                            "Save calibrated robot…",
                            Some(&sc::SAVE_CALIBRATED),
                            Dialog::SaveCalibrated,
                        ),
                        ("Export correction table…", None, Dialog::ExportTable),
                        ("Export results JSON…", None, Dialog::ExportJson),
                    ] {
                        if item(ui, label, shortcut) {
                            requests.push(Request::Dialog(dialog));
                        }
                    }
                });
                for (label, shortcut, dialog) in [
                    (
                        "Write report…",
                        Some(&sc::WRITE_REPORT),
                        Dialog::WriteReport,
                    ),
                    ("Export legs for targets…", None, Dialog::ExportLegsTargets),
                ] {
                    if item(ui, label, shortcut) {
                        requests.push(Request::Dialog(dialog));
                    }
                }
                ui.separator();
                if item(ui, "Open session…", None) {
                    requests.push(Request::Dialog(Dialog::OpenSession));
                }
                if item(ui, "Save session…", Some(&sc::SAVE_SESSION)) {
                    requests.push(Request::Dialog(Dialog::SaveSession));
                }
                if item(ui, "Save screenshot…", Some(&sc::SCREENSHOT)) {
                    requests.push(Request::SaveScreenshot);
                }
                if !self.recent.files.is_empty() {
                    ui.separator();
                    ui.menu_button("Recent files", |ui| {
                        for p in &self.recent.files {
                            if ui
                                .button(paths::from_start(p).display().to_string())
                                .clicked()
                            {
                                requests.push(Request::OpenPath(p.clone()));
                            }
                        }
                    });
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                if item(ui, "Fit to scene", Some(&sc::FIT)) {
                    requests.push(Request::Fit);
                }
                if item(ui, "Fit to measured frames", Some(&sc::FIT_MEASURED)) {
                    requests.push(Request::FitMeasured);
                }
                for (label, preset) in [
                    ("Iso", crate::render::camera::ViewPreset::Iso),
                    ("Top", crate::render::camera::ViewPreset::Top),
                    ("Front", crate::render::camera::ViewPreset::Front),
                    ("Side", crate::render::camera::ViewPreset::Side),
                ] {
                    if ui.button(label).clicked() {
                        self.wb.view.camera.preset(preset);
                    }
                }
                if item(ui, "Reset jog to home", Some(&sc::HOME)) {
                    requests.push(Request::ResetJog);
                }
                let mut msaa = self.msaa;
                if ui
                    .checkbox(&mut msaa, "Anti-aliasing (MSAA 4×)")
                    .on_hover_text("Smoother edges; costly on a software renderer")
                    .changed()
                {
                    self.msaa = msaa;
                    self.msaa_changed = true;
                }
            });
            ui.menu_button("Identify", |ui| {
                if ui
                    .add_enabled(
                        self.wb.job.is_none(),
                        egui::Button::new("Run identification")
                            .shortcut_text(ui.ctx().format_shortcut(&sc::IDENTIFY)),
                    )
                    .clicked()
                {
                    requests.push(Request::Identify);
                }
                if ui
                    .add_enabled(self.wb.job.is_some(), egui::Button::new("Cancel"))
                    .clicked()
                {
                    requests.push(Request::CancelIdentify);
                }
            });
        });
    }
}
