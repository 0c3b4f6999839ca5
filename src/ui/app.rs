//! The eframe application: window layout, menus and shortcuts, file dialogs on helper
//! threads, the status bar of notifications (under the 3D view, never over it), drag and
//! drop, persistence, the recovery file, and the `--screenshot` and `--bench-frames` modes.
//! It carries out every [`Request`] a view makes.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui;
use image::ImageEncoder as _;

use super::colors::{CAUTION, WARN};
use super::request::{Dialog, DialogKind, NewDocument, Request, SetRole};
use super::shortcuts as sc;
use super::state::paths;
use super::state::session::{RecentFiles, Recovery, Session};
use super::state::view::FitTarget;
use super::state::{Workbench, WorkbenchError};
use super::viewport;
use super::views::{self, Tab};

/// What the window was started for, from the command line.
#[derive(Debug, Clone, Default)]
pub struct LaunchOptions {
    pub robot: Option<PathBuf>,
    pub measurements: Option<PathBuf>,
    pub identify: bool,
    pub screenshot: Option<PathBuf>,
    pub bench_frames: Option<usize>,
    pub bench_baseline: bool,
    /// 4× multisampling of the 3D view; `None` chooses by adapter (or the saved choice).
    pub msaa: Option<bool>,
    /// Feature files to open the import wizard with, and its map and plan.
    pub import_features: Vec<PathBuf>,
    pub import_labels: Option<PathBuf>,
    pub import_plan: Option<PathBuf>,
    /// The Identify tab's model parts and noise to start with (`--model`, `--cmm-noise`).
    pub identify_settings: Option<super::state::settings::IdentifySettings>,
}

impl LaunchOptions {
    /// Screenshots and benchmarks: repeatable runs that leave the user's state alone.
    pub fn scripted(&self) -> bool {
        self.screenshot.is_some() || self.bench_frames.is_some()
    }
}

/// A file dialog running on a helper thread.
struct PendingDialog {
    dialog: Dialog,
    /// The chosen paths (one, or several for a multi-select); `None` when cancelled.
    rx: Receiver<Option<Vec<PathBuf>>>,
}

struct Bench {
    frames: usize,
    baseline: bool,
    done: bool,
    last: Option<Instant>,
    times_ms: Vec<f64>,
}

#[derive(serde::Serialize, serde::Deserialize, Default)]
struct Persisted {
    recent: RecentFiles,
    tab: Tab,
    #[serde(default)]
    msaa: Option<bool>,
}

const PERSIST_KEY: &str = "hexcal";

pub struct HexcalApp {
    pub wb: Workbench,
    gpu: bool,
    tab: Tab,
    recent: RecentFiles,
    dialog: Option<PendingDialog>,
    /// A screenshot being taken: the image arrives here, then a path is chosen.
    screenshot_image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    pending_screenshot_save: Option<Arc<egui::ColorImage>>,
    /// `--screenshot OUT.png`: write and exit once the scene is complete.
    auto_screenshot: Option<PathBuf>,
    auto_screenshot_requested: bool,
    /// `--identify`: identify once at start, and let scripted runs wait for it.
    wait_for_identify: bool,
    frames: u64,
    bench: Option<Bench>,
    /// 4× multisampling of the 3D view.
    pub msaa: bool,
    msaa_changed: bool,
    /// The recovery file (none for scripted runs and UI tests unless enabled).
    recovery: Option<Recovery>,
    /// The session a crashed run left, until the user restores or discards it.
    pub recovery_offer: Option<Session>,
    note_times: Vec<(u64, f64)>,
    show_messages: bool,
    /// A screenshot or benchmark run: it leaves the user's saved state alone.
    scripted: bool,
}

impl HexcalApp {
    pub fn new(cc: &eframe::CreationContext<'_>, launch: LaunchOptions) -> Self {
        let msaa_default = cc
            .wgpu_render_state
            .as_ref()
            .is_some_and(viewport::msaa_by_default);
        let gpu = cc.wgpu_render_state.is_some();
        let persisted: Persisted = cc
            .storage
            .and_then(|s| eframe::get_value(s, PERSIST_KEY))
            .unwrap_or_default();
        let scripted = launch.scripted();
        if scripted {
            // A screenshot or benchmark must not inherit panel sizes from the user's runs.
            cc.egui_ctx.memory_mut(|m| *m = egui::Memory::default());
        }
        let launch_msaa = launch.msaa;
        let mut app = Self::from_launch(launch, gpu);
        app.scripted = scripted;
        app.recent = persisted.recent;
        // Scripted runs (screenshots, benchmarks) start from the defaults so they repeat.
        if !app.wait_for_identify && !scripted {
            app.tab = persisted.tab;
        }
        if !scripted && let Some(dir) = Recovery::default_dir() {
            app.enable_recovery(&dir);
        }
        app.msaa = match (launch_msaa, scripted, persisted.msaa) {
            (Some(m), _, _) => m,
            (None, false, Some(m)) => m,
            _ => msaa_default,
        };
        if let Some(rs) = cc.wgpu_render_state.as_ref() {
            viewport::install_renderer(rs, app.msaa);
            eprintln!(
                "3D view on {} ({:?}), anti-aliasing {}",
                rs.adapter.get_info().name,
                rs.adapter.get_info().device_type,
                if app.msaa { "MSAA 4×" } else { "off" }
            );
        }
        app
    }

    /// The app without a window (UI tests): the demo, or the files of `launch`.
    pub fn from_launch(mut launch: LaunchOptions, gpu: bool) -> Self {
        // Files are named from where hexcal was started, however they were given.
        for p in launch
            .robot
            .iter_mut()
            .chain(launch.measurements.iter_mut())
            .chain(launch.import_features.iter_mut())
            .chain(launch.import_labels.iter_mut())
            .chain(launch.import_plan.iter_mut())
        {
            *p = paths::from_start(p);
        }
        // The user's own files start from an empty document, not from the demo's data.
        let mut wb = if launch.robot.is_some() || launch.measurements.is_some() {
            let mut wb = Workbench::with_document(super::state::Document::demo_robot());
            if let Some(robot) = &launch.robot
                && let Err(e) = wb.open_robot(robot)
            {
                wb.notes.report(&e);
            }
            wb
        } else {
            Workbench::demo()
        };
        if let Some(m) = &launch.measurements
            && let Err(e) = wb.import_measurements(m)
        {
            wb.notes.report(&e);
        }
        if let Some(settings) = launch.identify_settings {
            wb.settings = settings;
        }
        let bench = launch.bench_frames.map(|frames| Bench {
            frames,
            baseline: launch.bench_baseline,
            done: false,
            last: None,
            times_ms: Vec::with_capacity(frames),
        });
        let mut app = Self {
            wb,
            gpu,
            tab: Tab::Jog,
            recent: RecentFiles::default(),
            dialog: None,
            screenshot_image: Arc::new(Mutex::new(None)),
            pending_screenshot_save: None,
            auto_screenshot: launch.screenshot.clone(),
            auto_screenshot_requested: false,
            wait_for_identify: launch.identify,
            frames: 0,
            bench,
            msaa: true,
            msaa_changed: false,
            recovery: None,
            recovery_offer: None,
            note_times: Vec::new(),
            show_messages: false,
            scripted: false,
        };
        if launch.identify {
            app.tab = Tab::Identify;
        }
        if !launch.import_features.is_empty() {
            app.add_feature_files(&launch.import_features);
            for (path, plan) in launch
                .import_labels
                .iter()
                .map(|p| (p, false))
                .chain(launch.import_plan.iter().map(|p| (p, true)))
            {
                let r = app.wb.wizard().and_then(|w| {
                    if plan {
                        w.load_plan(path)
                    } else {
                        w.load_map(path)
                    }
                });
                if let Err(e) = r {
                    app.wb.notes.report(&e);
                }
            }
        }
        app
    }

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
    fn save_recovery(&mut self) {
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

    pub fn tab(&self) -> Tab {
        self.tab
    }

    pub fn set_tab(&mut self, tab: Tab) {
        self.tab = tab;
    }

    fn start_identify(&mut self, ctx: &egui::Context) {
        let ctx = ctx.clone();
        if let Err(e) = self.wb.start_identify(move || ctx.request_repaint()) {
            self.wb.notes.report(&e);
        }
    }

    fn open_dialog(&mut self, dialog: Dialog) {
        if self.dialog.is_some() {
            return;
        }
        let (tx, rx) = channel();
        let spec = dialog.spec();
        std::thread::spawn(move || {
            let d = rfd::FileDialog::new()
                .set_title(spec.title)
                .add_filter(spec.filter, spec.extensions);
            let picked = match spec.kind {
                DialogKind::Open => d.pick_file().map(|p| vec![p]),
                DialogKind::OpenMany => d.add_filter("All files", &["*"]).pick_files(),
                DialogKind::Save(name) => d.set_file_name(name).save_file().map(|p| vec![p]),
            };
            let _ = tx.send(picked);
        });
        self.dialog = Some(PendingDialog { dialog, rx });
    }

    fn poll_dialog(&mut self) {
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

    /// Makes the wizard's frames the measurement set and closes it, on to identification;
    /// on failure the wizard stays open and the old measurements stay loaded.
    pub fn use_imported_frames(&mut self) {
        match self.wb.use_imported_frames() {
            Ok(()) => self.tab = Tab::Identify,
            Err(e) => self.wb.notes.report(&e),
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
            Request::ResetJog => self.wb.reset_jog(),
            Request::JogTo(p) => {
                self.wb.jog_to(p);
            }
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

    fn shortcuts(&mut self, ctx: &egui::Context, requests: &mut Vec<Request>) {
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

    fn menu(&mut self, ui: &mut egui::Ui, requests: &mut Vec<Request>) {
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

    /// The status bar under the 3D view: the newest message, and all of them on demand.
    fn status_bar(&mut self, ui: &mut egui::Ui) {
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
        notes.retain(|n| {
            n.error
                || n.warning
                || times
                    .iter()
                    .find(|(id, _)| *id == n.id)
                    .is_none_or(|(_, t)| now - t < 10.0)
        });
        self.note_times
            .retain(|(id, _)| notes.iter().any(|n| n.id == *id));
        if notes.iter().any(|n| !n.error && !n.warning) {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(500));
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

    /// The offer to restore the work of a run that did not exit cleanly.
    fn recovery_dialog(&mut self, ctx: &egui::Context, requests: &mut Vec<Request>) {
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

    fn dropped_files(&mut self, ctx: &egui::Context) {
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

    /// The whole window, without eframe's frame: what UI tests drive.
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        self.wb.poll_identify();
        self.wb.poll_model_check();
        if self.wb.model_check.is_some() {
            // Its worker has no waker: look again soon, so the hint shows when it is done.
            ctx.request_repaint_after(std::time::Duration::from_millis(250));
        }
        for (text, error) in self.wb.analysis.poll() {
            if error {
                self.wb.notes.error(text);
            } else {
                self.wb.notes.info(text);
            }
        }
        let waker = ctx.clone();
        self.wb.poll_measure(move || waker.request_repaint());
        self.wb.analysis.visible = self.tab == Tab::Analysis && self.wb.import.is_none();
        self.wb.measure.visible = self.tab == Tab::Measure && self.wb.import.is_none();
        self.poll_dialog();
        self.dropped_files(&ctx);
        let mut requests = Vec::new();
        self.shortcuts(&ctx, &mut requests);
        self.recovery_dialog(&ctx, &mut requests);

        egui::Panel::top("menu").show(ui, |ui| self.menu(ui, &mut requests));
        // The wizard has wider tables than the tabs: its own panel, with its own width.
        let (side_id, side_width) = if self.wb.import.is_some() {
            ("import-side", 560.0)
        } else {
            ("side", 380.0)
        };
        egui::Panel::left(side_id)
            .resizable(true)
            .default_size(side_width)
            .min_size(300.0)
            .show(ui, |ui| {
                if let Some(w) = &mut self.wb.import {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| views::import::panel(ui, w, &mut requests));
                    return;
                }
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.tab, Tab::Jog, "Jog");
                    ui.selectable_value(&mut self.tab, Tab::Data, "Data");
                    ui.selectable_value(&mut self.tab, Tab::Identify, "Identify");
                    ui.selectable_value(&mut self.tab, Tab::Analysis, "Analysis");
                    ui.selectable_value(&mut self.tab, Tab::Measure, "Measure");
                });
                ui.separator();
                egui::ScrollArea::vertical().show(ui, |ui| match self.tab {
                    Tab::Jog => {
                        let wb = &mut self.wb;
                        views::jog::jog(ui, &mut wb.jog, wb.doc.robot(), wb.doc.calibrated());
                    }
                    Tab::Data => {
                        views::data::data(ui, &mut self.wb, &self.recent.files, &mut requests)
                    }
                    Tab::Identify => views::identify::identify(ui, &mut self.wb, &mut requests),
                    Tab::Analysis => match self.wb.robot().cloned() {
                        Some(robot) => {
                            let jog = self.wb.jog.pose;
                            views::analysis::panel(
                                ui,
                                &mut self.wb.analysis,
                                &robot,
                                &jog,
                                &mut requests,
                            );
                        }
                        None => {
                            ui.label("Open a robot to analyse it (File > Open robot…).");
                        }
                    },
                    Tab::Measure => views::measure::panel(ui, &mut self.wb, &mut requests),
                });
            });
        egui::Panel::bottom("status")
            .resizable(false)
            .show(ui, |ui| self.status_bar(ui));
        // The charts are of the loaded measurements; the wizard's preview needs the room.
        if self.wb.import.is_none() {
            egui::Panel::bottom("charts")
                .resizable(true)
                .default_size(210.0)
                .min_size(120.0)
                .show(ui, |ui| views::charts::charts(ui, &self.wb.doc));
        }
        egui::CentralPanel::no_frame().show(ui, |ui| match &mut self.wb.import {
            Some(w) => viewport::show_preview(ui, w, self.wb.doc.robot(), self.gpu),
            None => viewport::show(ui, &mut self.wb, self.gpu, &mut requests),
        });

        for r in requests {
            self.handle_request(&ctx, r);
        }
        self.save_recovery();
        if let Some(img) = self.screenshot_image.lock().ok().and_then(|mut s| s.take()) {
            if let Some(path) = self.auto_screenshot.clone() {
                match write_png(&path, &img) {
                    Ok(()) => eprintln!("wrote screenshot {}", path.display()),
                    Err(e) => eprintln!("error: {e}"),
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            } else {
                self.pending_screenshot_save = Some(img);
                self.open_dialog(Dialog::SaveScreenshot);
            }
        }
        if self.wb.job.is_some()
            || self.dialog.is_some()
            || self.wb.analysis.busy()
            || self.wb.measure.busy()
        {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }

    /// Scripted runs with `--identify` start identification once and wait for it, so the
    /// screenshot or the benchmark shows the calibrated scene. True while waiting.
    fn waiting_for_identify(&mut self, ctx: &egui::Context) -> bool {
        if !self.wait_for_identify {
            return false;
        }
        if self.wb.doc.result.is_some() {
            self.wait_for_identify = false;
            return false;
        }
        if self.wb.job.is_none() {
            self.start_identify(ctx);
            // A failed start leaves no job: go on, with the message on screen.
            if self.wb.job.is_none() {
                self.wait_for_identify = false;
                return false;
            }
        }
        ctx.request_repaint();
        true
    }

    fn auto_screenshot(&mut self, ctx: &egui::Context) {
        if self.auto_screenshot.is_none() || self.auto_screenshot_requested {
            return;
        }
        if self.waiting_for_identify(ctx) {
            return;
        }
        // A few frames for layout, fonts and the first GPU upload to settle.
        if self.frames < 6 {
            ctx.request_repaint();
            return;
        }
        self.auto_screenshot_requested = true;
        self.handle_request(ctx, Request::SaveScreenshot);
    }

    /// One frame of `--bench-frames`; true when it is the empty-window baseline.
    fn bench_frame(&mut self, ctx: &egui::Context) -> bool {
        if self.bench.is_none() {
            return false;
        }
        if self.waiting_for_identify(ctx) {
            return self.bench.as_ref().is_some_and(|b| b.baseline);
        }
        let Some(b) = &mut self.bench else {
            return false;
        };
        let now = Instant::now();
        if let Some(last) = b.last {
            b.times_ms.push((now - last).as_secs_f64() * 1e3);
        }
        b.last = Some(now);
        self.wb.view.camera.orbit(glam::Vec2::new(0.01, 0.0));
        // The first frames include start-up work; time the rest.
        let warmup = 5;
        if !b.done && b.times_ms.len() >= b.frames + warmup {
            b.done = true;
            let mut t: Vec<f64> = b.times_ms[warmup..].to_vec();
            t.sort_by(f64::total_cmp);
            let median = t[t.len() / 2];
            let p95 = t[((t.len() as f64 * 0.95).ceil() as usize).clamp(1, t.len()) - 1];
            println!("frames {} median {median:.2} ms p95 {p95:.2} ms", t.len());
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
        b.baseline
    }
}

/// Red for an error, amber for a warning, light grey for a note.
fn note_color(n: &super::state::workbench::Notification) -> egui::Color32 {
    if n.error {
        WARN
    } else if n.warning {
        CAUTION
    } else {
        egui::Color32::from_gray(220)
    }
}

fn write_png(path: &Path, img: &egui::ColorImage) -> Result<(), WorkbenchError> {
    let [w, h] = img.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for p in &img.pixels {
        rgba.extend_from_slice(&p.to_srgba_unmultiplied());
    }
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| crate::io::FileError::new(path, format!("cannot encode PNG: {e}")))?;
    Ok(crate::io::write_atomic(path, &bytes)?)
}

impl eframe::App for HexcalApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if std::mem::take(&mut self.msaa_changed)
            && let Some(rs) = frame.wgpu_render_state()
        {
            viewport::install_renderer(rs, self.msaa);
            eprintln!(
                "anti-aliasing {}",
                if self.msaa { "MSAA 4×" } else { "off" }
            );
        }
        // `--identify`: start identification once the window is up (scripted runs also
        // wait for it before their screenshot or their timing).
        self.waiting_for_identify(&ctx);
        if self.bench_frame(&ctx) {
            // The baseline: the same window and options with an empty central panel.
            egui::CentralPanel::default().show(ui, |_| {});
            return;
        }
        self.ui_contents(ui);
        self.auto_screenshot(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.scripted {
            return;
        }
        let p = Persisted {
            recent: self.recent.clone(),
            tab: self.tab,
            msaa: Some(self.msaa),
        };
        eframe::set_value(storage, PERSIST_KEY, &p);
    }

    fn persist_egui_memory(&self) -> bool {
        !self.scripted
    }

    fn on_exit(&mut self) {
        self.wb.measure.end_on_exit();
        // A clean exit: nothing to recover next time.
        if let Some(r) = &mut self.recovery {
            r.clear();
        }
    }
}
