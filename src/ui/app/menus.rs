//! The menu bar and the keyboard shortcuts, both made from the command table
//! (`ui::command`): they only push [`Request`]s, carried out with the views' own once the
//! frame is drawn. What is greyed out when is decided here, from the workbench.

use eframe::egui;

use crate::ui::command::{Command, MENUS, MenuItem};
use crate::ui::request::Request;
use crate::ui::state::paths;

use super::HexcalApp;

impl HexcalApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context, requests: &mut Vec<Request>) {
        requests.extend(Command::pressed(ctx).into_iter().map(Command::request));
    }

    pub(super) fn menu(&mut self, ui: &mut egui::Ui, requests: &mut Vec<Request>) {
        egui::MenuBar::new().ui(ui, |ui| {
            for (name, items) in MENUS {
                ui.menu_button(*name, |ui| {
                    for item in *items {
                        self.menu_item(ui, *item, requests);
                    }
                });
            }
        });
    }

    fn menu_item(&mut self, ui: &mut egui::Ui, item: MenuItem, requests: &mut Vec<Request>) {
        match item {
            MenuItem::Do(c) => {
                if c.menu_ui(ui, self.enabled(c)).clicked() {
                    requests.push(c.request());
                }
            }
            MenuItem::Separator => {
                ui.separator();
            }
            MenuItem::RecentFiles => {
                if self.recent.files.is_empty() {
                    return;
                }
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
            MenuItem::AntiAliasing => {
                let mut msaa = self.msaa;
                if ui
                    .checkbox(&mut msaa, "Anti-aliasing (MSAA 4×)")
                    .on_hover_text("Smoother edges; costly on a software renderer")
                    .changed()
                {
                    self.msaa = msaa;
                    self.msaa_changed = true;
                }
            }
        }
    }

    /// Whether a menu offers the command now. Shortcuts are not held back: an action that
    /// cannot run refuses with its reason in the status bar.
    fn enabled(&self, c: Command) -> bool {
        match c {
            Command::Close(role) => self.wb.doc.set(role).is_some(),
            Command::SaveCalibrated
            | Command::ExportTable
            | Command::ExportJson
            | Command::DeployLinuxCnc
            | Command::ExportPoses => self.wb.doc.result.is_some(),
            Command::Identify => self.wb.job.is_none(),
            Command::CancelIdentify => self.wb.job.is_some(),
            _ => true,
        }
    }
}
