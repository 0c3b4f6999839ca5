//! Files in: the file dialogs (each on a helper thread, so the window keeps drawing while
//! one is open), the files they choose acted on by purpose ([`Dialog`]), files dropped on
//! the window, and opening a file by its kind. Every file is named from where hexcal was
//! started.

use std::path::{Path, PathBuf};
use std::sync::mpsc::channel;

use eframe::egui;

use crate::ui::request::{Dialog, DialogKind};
use crate::ui::state::WorkbenchError;
use crate::ui::state::paths;
use crate::ui::views::Tab;

use super::scripted::write_png;
use super::{HexcalApp, PendingDialog};

impl HexcalApp {
    pub(super) fn open_dialog(&mut self, dialog: Dialog) {
        if self.dialog.is_some() {
            return;
        }
        let (tx, rx) = channel();
        let spec = dialog.spec();
        std::thread::spawn(move || {
            let d = rfd::FileDialog::new().set_title(spec.title);
            let d = if spec.extensions.is_empty() {
                d
            } else {
                d.add_filter(spec.filter, spec.extensions)
            };
            let picked = match spec.kind {
                DialogKind::Folder => d.pick_folder().map(|p| vec![p]),
                DialogKind::Open => d.pick_file().map(|p| vec![p]),
                DialogKind::OpenMany => d.add_filter("All files", &["*"]).pick_files(),
                DialogKind::Save(name) => d.set_file_name(name).save_file().map(|p| vec![p]),
            };
            let _ = tx.send(picked);
        });
        self.dialog = Some(PendingDialog { dialog, rx });
    }

    pub(super) fn poll_dialog(&mut self) {
        let Some(d) = &self.dialog else { return };
        let Ok(picked) = d.rx.try_recv() else { return };
        let dialog = d.dialog.clone();
        self.dialog = None;
        let Some(paths) = picked.filter(|p| !p.is_empty()) else {
            self.pending_screenshot_save = None;
            return;
        };
        let chosen: Vec<PathBuf> = paths.iter().map(|p| paths::from_start(p)).collect();
        self.dialog_chosen(dialog, &chosen);
    }

    /// Acts on the files chosen in a dialog (tests call this in place of the dialog).
    pub fn dialog_chosen(&mut self, dialog: Dialog, paths: &[PathBuf]) {
        if dialog == Dialog::AddFeatureFiles {
            self.add_feature_files(paths);
            return;
        }
        let Some(path) = paths.first().cloned() else {
            return;
        };
        let result = match dialog {
            Dialog::AddFeatureFiles => Ok(()),
            Dialog::OpenLabelMap => self.wb.wizard().and_then(|w| w.load_map(&path)),
            Dialog::SaveLabelMap => self
                .wb
                .wizard()
                .and_then(|w| w.save_map(&path))
                .map(|()| self.wb.wrote(&path)),
            Dialog::OpenPlan => self.wb.wizard().and_then(|w| w.load_plan(&path)),
            Dialog::SaveFramesCsv => self.wb.save_frames_csv(&path),
            Dialog::WriteReport => self.wb.write_report(&path),
            Dialog::ExportTable => self.wb.export_table(&path),
            Dialog::ImportPoints => self.wb.analysis.load_points(&path).map(|()| {
                self.tab = Tab::Analysis;
            }),
            Dialog::ImportAccuracy => self.wb.analysis.load_accuracy(&path).map(|()| {
                self.tab = Tab::Analysis;
            }),
            Dialog::ImportAccuracyEarlier => self.wb.analysis.load_accuracy_earlier(&path),
            Dialog::ExportPlanTargets => self
                .wb
                .analysis
                .export_plan_targets(&path)
                .map(|()| self.wb.wrote(&path)),
            Dialog::ExportPlanLegs => match self.wb.robot().cloned() {
                Some(robot) => self
                    .wb
                    .analysis
                    .export_plan_legs(&robot, &path)
                    .map(|()| self.wb.wrote(&path)),
                None => Err(WorkbenchError::needs("open a robot first")),
            },
            Dialog::OpenRobot => self.wb.open_robot(&path),
            Dialog::ImportMeasurements => self.wb.import_measurements(&path).map(|()| {
                self.tab = Tab::Identify;
            }),
            Dialog::ImportValidation => self.wb.import_validation(&path),
            Dialog::MeasurePlan => self.wb.load_measure_plan(&path),
            Dialog::OpenProbeSetup => self.wb.measure.load_setup(&path),
            Dialog::SaveCalibrated => self.wb.save_calibrated(&path),
            Dialog::ExportJson => self.wb.export_json(&path),
            Dialog::ExportLegsTargets => {
                self.open_dialog(Dialog::ExportLegsOut(path.clone()));
                Ok(())
            }
            Dialog::ExportLegsOut(targets) => self.wb.export_legs(&targets, &path),
            Dialog::ImportLinuxCnc => self.wb.import_linuxcnc(&path),
            Dialog::DeployLinuxCnc => self.wb.deploy_linuxcnc(&path),
            Dialog::ExportPosesTargets => {
                self.open_dialog(Dialog::ExportPosesOut(path.clone()));
                Ok(())
            }
            Dialog::ExportPosesOut(targets) => self.wb.export_compensated_poses(&targets, &path),
            Dialog::SaveScreenshot => match self.pending_screenshot_save.take() {
                Some(img) => write_png(&path, &img).map(|()| self.wb.wrote(&path)),
                None => Err(WorkbenchError::needs("no screenshot was taken")),
            },
            Dialog::SaveSession => self.wb.save_session(&path),
            Dialog::OpenSession => self.wb.load_session(&path),
        };
        match result {
            Ok(()) => self.recent.add(&path),
            Err(e) => self.wb.notes.report(&e),
        }
    }

    /// Adds feature files to the wizard (opening it); each file that fails is reported.
    pub fn add_feature_files(&mut self, paths: &[PathBuf]) {
        if self.wb.add_feature_files(paths) > 0 {
            for p in paths {
                self.recent.add(p);
            }
        }
    }

    /// Opens a file by its kind: a session, a robot file, or a measurement CSV. While the
    /// import wizard is open, a `.toml` is a label map, and other files are feature files
    /// unless they read as a plan.
    pub fn open_path(&mut self, path: &Path) {
        if let Some(w) = &mut self.wb.import {
            let name = path.to_string_lossy().to_ascii_lowercase();
            let result = if name.ends_with(".toml") {
                w.load_map(path)
            } else if crate::io::read_plan(path).is_ok() {
                w.load_plan(path)
            } else {
                self.add_feature_files(&[path.to_path_buf()]);
                return;
            };
            if let Err(e) = result {
                self.wb.notes.report(&e);
            }
            return;
        }
        let name = path.to_string_lossy().to_ascii_lowercase();
        // A CMM export dropped on the window opens the import wizard with it.
        if [".qif", ".dmo", ".dms", ".dmi"]
            .iter()
            .any(|e| name.ends_with(e))
        {
            self.add_feature_files(&[path.to_path_buf()]);
            return;
        }
        let result = if name.ends_with(".json") {
            self.wb.load_session(path)
        } else if name.ends_with(".toml") {
            self.wb.open_robot(path)
        } else {
            self.wb.import_measurements(path)
        };
        match result {
            Ok(()) => self.recent.add(path),
            Err(e) => self.wb.notes.report(&e),
        }
    }

    pub(super) fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for p in dropped {
            self.open_path(&paths::from_start(&p));
        }
    }
}
