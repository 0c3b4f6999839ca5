//! The eframe application: window layout, menus and shortcuts, file dialogs on helper
//! threads, notifications, drag and drop, persistence, and the `--screenshot` and
//! `--bench-frames` modes.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui;

use super::analysis;
use super::import::{self, ImportWizard, WizardAction};
use super::panels::{self, Request, Tab};
use super::viewport;
use super::workbench::{RecentFiles, Workbench};

pub mod shortcuts {
    use eframe::egui::{Key, KeyboardShortcut, Modifiers};
    pub const OPEN_ROBOT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
    pub const IMPORT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::I);
    pub const IDENTIFY: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::R);
    pub const SAVE_SESSION: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
    pub const SCREENSHOT: KeyboardShortcut = KeyboardShortcut::new(
        Modifiers {
            alt: false,
            ctrl: false,
            shift: true,
            mac_cmd: false,
            command: true,
        },
        Key::S,
    );
    pub const FIT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::F);
    pub const HOME: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::Home);
}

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
}

/// A file dialog running on a helper thread.
struct Dialog {
    purpose: Purpose,
    /// The chosen paths (one, or several for a multi-select); `None` when cancelled.
    rx: Receiver<Option<Vec<PathBuf>>>,
}

#[derive(Debug, Clone, PartialEq)]
enum Purpose {
    OpenRobot,
    ImportMeasurements,
    ImportValidation,
    SaveCalibrated,
    ExportJson,
    ExportLegsTargets,
    ExportLegsOut(PathBuf),
    SaveScreenshot,
    SaveSession,
    OpenSession,
    AddFeatureFiles,
    OpenLabelMap,
    SaveLabelMap,
    OpenPlan,
    SaveFramesCsv,
    ImportPoints,
    ExportPlanTargets,
    ExportPlanLegs,
    WriteReport,
    ExportTable,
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
    /// The CMM features import wizard, while it is open.
    pub import: Option<ImportWizard>,
    gpu: bool,
    tab: Tab,
    recent: RecentFiles,
    dialog: Option<Dialog>,
    /// A screenshot being taken: the image arrives here, then a path is chosen.
    screenshot_image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    pending_screenshot_save: Option<Arc<egui::ColorImage>>,
    /// `--screenshot OUT.png`: write and exit once the scene is complete.
    auto_screenshot: Option<PathBuf>,
    auto_screenshot_requested: bool,
    wait_for_identify: bool,
    frames: u64,
    bench: Option<Bench>,
    /// 4× multisampling of the 3D view.
    pub msaa: bool,
    msaa_changed: bool,
    /// Where the 3D view was last laid out, for placing notifications over it.
    view_rect: Option<egui::Rect>,
    note_times: Vec<(u64, f64)>,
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
        let scripted = launch.screenshot.is_some() || launch.bench_frames.is_some();
        let launch_msaa = launch.msaa;
        let mut app = Self::from_launch(launch, gpu);
        app.recent = persisted.recent;
        // Scripted runs (screenshots, benchmarks) start from the defaults so they repeat.
        if !app.wait_for_identify && !scripted {
            app.tab = persisted.tab;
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
    pub fn from_launch(launch: LaunchOptions, gpu: bool) -> Self {
        let mut wb = Workbench::demo();
        if let Some(robot) = &launch.robot
            && let Err(e) = wb.open_robot(robot)
        {
            wb.notify_error(e);
        }
        if let Some(m) = &launch.measurements
            && let Err(e) = wb.import_measurements(m)
        {
            wb.notify_error(e);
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
            import: None,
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
            view_rect: None,
            note_times: Vec::new(),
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
                let r = app.with_wizard(|w| {
                    if plan {
                        w.load_plan(path)
                    } else {
                        w.load_map(path)
                    }
                });
                if let Err(e) = r {
                    app.wb.notify_error(e);
                }
            }
        }
        app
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
            self.wb.notify_error(e);
        }
    }

    fn open_dialog(&mut self, purpose: Purpose) {
        if self.dialog.is_some() {
            return;
        }
        let (tx, rx) = channel();
        let p = purpose.clone();
        std::thread::spawn(move || {
            let csv = ["csv"];
            let toml = ["toml"];
            let json = ["json"];
            let png = ["png"];
            let d = rfd::FileDialog::new();
            let one = |p: Option<PathBuf>| p.map(|p| vec![p]);
            let picked = match &p {
                Purpose::AddFeatureFiles => d
                    .set_title("Add CMM feature files")
                    .add_filter("CMM exports", &["csv", "dmo", "dms", "dmi", "txt"])
                    .add_filter("All files", &["*"])
                    .pick_files(),
                Purpose::OpenLabelMap => one(d
                    .set_title("Open label map")
                    .add_filter("Label map", &toml)
                    .pick_file()),
                Purpose::SaveLabelMap => one(d
                    .set_title("Save label map")
                    .set_file_name("labels.toml")
                    .add_filter("Label map", &toml)
                    .save_file()),
                Purpose::OpenPlan => one(d
                    .set_title("Choose plan (pose, l1..l6 or cmd_x..cmd_gamma)")
                    .add_filter("Plan CSV", &csv)
                    .pick_file()),
                Purpose::ImportPoints => one(d
                    .set_title("Import repeatability points (cycle,x,y,z[,pose])")
                    .add_filter("Points CSV", &csv)
                    .pick_file()),
                Purpose::ExportPlanTargets => one(d
                    .set_title("Export planned targets")
                    .set_file_name("plan-targets.csv")
                    .add_filter("Targets CSV", &csv)
                    .save_file()),
                Purpose::ExportPlanLegs => one(d
                    .set_title("Export planned commanded legs")
                    .set_file_name("plan-legs.csv")
                    .add_filter("Legs CSV", &csv)
                    .save_file()),
                Purpose::WriteReport => one(d
                    .set_title("Write report")
                    .set_file_name("hexcal-report.html")
                    .add_filter("HTML", &["html"])
                    .save_file()),
                Purpose::ExportTable => one(d
                    .set_title("Export correction table")
                    .set_file_name("correction-table.csv")
                    .add_filter("CSV", &csv)
                    .save_file()),
                Purpose::SaveFramesCsv => one(d
                    .set_title("Save measurement CSV")
                    .set_file_name("measurements.csv")
                    .add_filter("Measurement CSV", &csv)
                    .save_file()),
                _ => one(match &p {
                    Purpose::OpenRobot => d
                        .set_title("Open robot")
                        .add_filter("Robot file", &toml)
                        .pick_file(),
                    Purpose::ImportMeasurements => d
                        .set_title("Import measurements")
                        .add_filter("Measurement CSV", &csv)
                        .pick_file(),
                    Purpose::ImportValidation => d
                        .set_title("Import validation set")
                        .add_filter("Measurement CSV", &csv)
                        .pick_file(),
                    Purpose::SaveCalibrated => d
                        .set_title("Save calibrated robot")
                        .set_file_name("calibrated.toml")
                        .add_filter("Robot file", &toml)
                        .save_file(),
                    Purpose::ExportJson => d
                        .set_title("Export results JSON")
                        .set_file_name("results.json")
                        .add_filter("JSON", &json)
                        .save_file(),
                    Purpose::ExportLegsTargets => d
                        .set_title("Targets CSV (pose,x,y,z,alpha,beta,gamma)")
                        .add_filter("Targets CSV", &csv)
                        .pick_file(),
                    Purpose::ExportLegsOut(_) => d
                        .set_title("Write commanded legs")
                        .set_file_name("legs.csv")
                        .add_filter("Legs CSV", &csv)
                        .save_file(),
                    Purpose::SaveScreenshot => d
                        .set_title("Save screenshot")
                        .set_file_name("hexcal.png")
                        .add_filter("PNG", &png)
                        .save_file(),
                    Purpose::SaveSession => d
                        .set_title("Save session")
                        .set_file_name("session.hexcal.json")
                        .add_filter("hexcal session", &json)
                        .save_file(),
                    Purpose::OpenSession => d
                        .set_title("Open session")
                        .add_filter("hexcal session", &json)
                        .pick_file(),
                    _ => None,
                }),
            };
            let _ = tx.send(picked);
        });
        self.dialog = Some(Dialog { purpose, rx });
    }

    fn poll_dialog(&mut self) {
        let Some(d) = &self.dialog else { return };
        let Ok(picked) = d.rx.try_recv() else { return };
        let purpose = d.purpose.clone();
        self.dialog = None;
        let Some(paths) = picked.filter(|p| !p.is_empty()) else {
            self.pending_screenshot_save = None;
            return;
        };
        if purpose == Purpose::AddFeatureFiles {
            self.add_feature_files(&paths);
            return;
        }
        let path = paths[0].clone();
        let result = match purpose {
            Purpose::AddFeatureFiles => Ok(()),
            Purpose::OpenLabelMap => self.with_wizard(|w| w.load_map(&path)),
            Purpose::SaveLabelMap => self
                .with_wizard(|w| w.save_map(&path))
                .map(|()| self.wb.wrote(&path)),
            Purpose::OpenPlan => self.with_wizard(|w| w.load_plan(&path)),
            Purpose::SaveFramesCsv => self.save_frames_csv(&path),
            Purpose::WriteReport => self.wb.write_report(&path),
            Purpose::ExportTable => self.wb.export_table(&path),
            Purpose::ImportPoints => self.wb.analysis.load_points(&path).map(|()| {
                self.tab = Tab::Analysis;
            }),
            Purpose::ExportPlanTargets => self
                .wb
                .analysis
                .export_plan_targets(&path)
                .map(|()| self.wb.wrote(&path)),
            Purpose::ExportPlanLegs => self
                .wb
                .analysis
                .export_plan_legs(&self.wb.nominal.robot, &path)
                .map(|()| self.wb.wrote(&path)),
            Purpose::OpenRobot => self.wb.open_robot(&path),
            Purpose::ImportMeasurements => self.wb.import_measurements(&path),
            Purpose::ImportValidation => self.wb.import_validation(&path),
            Purpose::SaveCalibrated => self.wb.save_calibrated(&path),
            Purpose::ExportJson => self.wb.export_json(&path),
            Purpose::ExportLegsTargets => {
                self.open_dialog(Purpose::ExportLegsOut(path.clone()));
                Ok(())
            }
            Purpose::ExportLegsOut(targets) => self.wb.export_legs(&targets, &path),
            Purpose::SaveScreenshot => match self.pending_screenshot_save.take() {
                Some(img) => write_png(&path, &img).map(|()| self.wb.wrote(&path)),
                None => Err("no screenshot was taken".into()),
            },
            Purpose::SaveSession => self.wb.save_session(&path),
            Purpose::OpenSession => self.wb.load_session(&path),
        };
        match result {
            Ok(()) => self.recent.add(&path),
            Err(e) => self.wb.notify_error(e),
        }
    }

    fn with_wizard(
        &mut self,
        f: impl FnOnce(&mut ImportWizard) -> Result<(), String>,
    ) -> Result<(), String> {
        match &mut self.import {
            Some(w) => f(w),
            None => Err("the import wizard was closed".into()),
        }
    }

    /// Adds feature files to the wizard (opening it); each file that fails is reported.
    pub fn add_feature_files(&mut self, paths: &[PathBuf]) {
        let w = self.import.get_or_insert_with(ImportWizard::new);
        let errors = w.add_files(paths);
        let added = paths.len() - errors.len();
        for e in errors {
            self.wb.notify_error(e);
        }
        if added > 0 {
            let w = self.import.as_ref().map_or(0, |w| w.features.len());
            self.wb
                .notify(format!("{added} feature files read, {w} features in all"));
            for p in paths {
                self.recent.add(p);
            }
        }
    }

    fn save_frames_csv(&mut self, path: &Path) -> Result<(), String> {
        let Some(w) = &self.import else {
            return Err("the import wizard was closed".into());
        };
        let (text, n) = w.measurement_csv()?;
        crate::io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())?;
        self.wb
            .notify(format!("Wrote {n} poses to {}", path.display()));
        Ok(())
    }

    /// Makes the wizard's frames the measurement set and closes it; on failure the wizard
    /// stays open and the old measurements stay loaded.
    pub fn use_imported_frames(&mut self) {
        let Some(w) = &self.import else { return };
        let result = w
            .measurement_csv()
            .and_then(|(text, _)| self.wb.import_measurements_text(text, w.set_name()));
        match result {
            Ok(()) => {
                self.import = None;
                self.tab = Tab::Identify;
            }
            Err(e) => self.wb.notify_error(e),
        }
    }

    /// Opens a file by its kind: a session, a robot file, or a measurement CSV. While the
    /// import wizard is open, a `.toml` is a label map, and other files are feature files
    /// unless they read as a plan.
    pub fn open_path(&mut self, path: &Path) {
        if let Some(w) = &mut self.import {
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
                self.wb.notify_error(e);
            }
            return;
        }
        let name = path.to_string_lossy().to_ascii_lowercase();
        let result = if name.ends_with(".hexcal.json") || name.ends_with(".json") {
            self.wb.load_session(path)
        } else if name.ends_with(".toml") {
            self.wb.open_robot(path)
        } else {
            self.wb.import_measurements(path)
        };
        match result {
            Ok(()) => self.recent.add(path),
            Err(e) => self.wb.notify_error(e),
        }
    }

    fn handle_request(&mut self, ctx: &egui::Context, r: Request) {
        match r {
            Request::OpenRobot => self.open_dialog(Purpose::OpenRobot),
            Request::ImportMeasurements => self.open_dialog(Purpose::ImportMeasurements),
            Request::ImportValidation => self.open_dialog(Purpose::ImportValidation),
            Request::SaveCalibrated => self.open_dialog(Purpose::SaveCalibrated),
            Request::ExportJson => self.open_dialog(Purpose::ExportJson),
            Request::ExportLegs => self.open_dialog(Purpose::ExportLegsTargets),
            Request::SaveSession => self.open_dialog(Purpose::SaveSession),
            Request::OpenSession => self.open_dialog(Purpose::OpenSession),
            Request::OpenRecent(p) => self.open_path(&p),
            Request::Identify => self.start_identify(ctx),
            Request::ImportFeatures => {
                if self.import.is_none() {
                    self.import = Some(ImportWizard::new());
                }
            }
            Request::AddFeatureFiles => self.open_dialog(Purpose::AddFeatureFiles),
            Request::OpenLabelMap => self.open_dialog(Purpose::OpenLabelMap),
            Request::SaveLabelMap => self.open_dialog(Purpose::SaveLabelMap),
            Request::OpenPlan => self.open_dialog(Purpose::OpenPlan),
            Request::SaveFramesCsv => self.open_dialog(Purpose::SaveFramesCsv),
            Request::ImportPoints => self.open_dialog(Purpose::ImportPoints),
            Request::WriteReport => self.open_dialog(Purpose::WriteReport),
            Request::ExportTable => self.open_dialog(Purpose::ExportTable),
            Request::ExportPlanTargets => self.open_dialog(Purpose::ExportPlanTargets),
            Request::ExportPlanLegs => self.open_dialog(Purpose::ExportPlanLegs),
            Request::CancelIdentify => {
                if let Some(j) = &self.wb.job {
                    j.cancel();
                }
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
        use shortcuts as sc;
        let typing = ctx.egui_wants_keyboard_input();
        ctx.input_mut(|i| {
            if i.consume_shortcut(&sc::SCREENSHOT) {
                requests.push(Request::SaveScreenshot);
            }
            if i.consume_shortcut(&sc::SAVE_SESSION) {
                requests.push(Request::SaveSession);
            }
            if i.consume_shortcut(&sc::OPEN_ROBOT) {
                requests.push(Request::OpenRobot);
            }
            if i.consume_shortcut(&sc::IMPORT) {
                requests.push(Request::ImportMeasurements);
            }
            if i.consume_shortcut(&sc::IDENTIFY) {
                requests.push(Request::Identify);
            }
            if !typing {
                if i.consume_shortcut(&sc::FIT) {
                    match &mut self.import {
                        Some(w) => w.fit_requested = true,
                        None => self.wb.fit_requested = true,
                    }
                }
                if i.consume_shortcut(&sc::HOME) {
                    self.wb.reset_jog();
                }
            }
        });
    }

    fn menu(&mut self, ui: &mut egui::Ui, requests: &mut Vec<Request>) {
        use shortcuts as sc;
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                let item = |ui: &mut egui::Ui, label: &str, s: Option<&egui::KeyboardShortcut>| {
                    let mut b = egui::Button::new(label);
                    if let Some(s) = s {
                        b = b.shortcut_text(ui.ctx().format_shortcut(s));
                    }
                    ui.add(b).clicked()
                };
                if item(ui, "Open robot…", Some(&sc::OPEN_ROBOT)) {
                    requests.push(Request::OpenRobot);
                }
                if item(ui, "Import measurements…", Some(&sc::IMPORT)) {
                    requests.push(Request::ImportMeasurements);
                }
                if item(ui, "Import validation set…", None) {
                    requests.push(Request::ImportValidation);
                }
                if item(ui, "Import CMM features…", None) {
                    requests.push(Request::ImportFeatures);
                }
                ui.separator();
                let has = self.wb.result.is_some();
                ui.add_enabled_ui(has, |ui| {
                    if item(ui, "Save calibrated robot…", None) {
                        requests.push(Request::SaveCalibrated);
                    }
                    if item(ui, "Export correction table…", None) {
                        requests.push(Request::ExportTable);
                    }
                    if item(ui, "Export results JSON…", None) {
                        requests.push(Request::ExportJson);
                    }
                });
                if item(ui, "Write report…", None) {
                    requests.push(Request::WriteReport);
                }
                if item(ui, "Export legs for targets…", None) {
                    requests.push(Request::ExportLegs);
                }
                ui.separator();
                if item(ui, "Open session…", None) {
                    requests.push(Request::OpenSession);
                }
                if item(ui, "Save session…", Some(&sc::SAVE_SESSION)) {
                    requests.push(Request::SaveSession);
                }
                if item(ui, "Save screenshot…", Some(&sc::SCREENSHOT)) {
                    requests.push(Request::SaveScreenshot);
                }
                if !self.recent.files.is_empty() {
                    ui.separator();
                    ui.menu_button("Recent files", |ui| {
                        for p in self.recent.files.clone() {
                            if ui.button(p.display().to_string()).clicked() {
                                requests.push(Request::OpenRecent(p));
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
                if ui
                    .add(
                        egui::Button::new("Fit to scene")
                            .shortcut_text(ui.ctx().format_shortcut(&sc::FIT)),
                    )
                    .clicked()
                {
                    self.wb.fit_requested = true;
                }
                for (label, preset) in [
                    ("Iso", crate::render::camera::ViewPreset::Iso),
                    ("Top", crate::render::camera::ViewPreset::Top),
                    ("Front", crate::render::camera::ViewPreset::Front),
                    ("Side", crate::render::camera::ViewPreset::Side),
                ] {
                    if ui.button(label).clicked() {
                        self.wb.camera.preset(preset);
                    }
                }
                if ui
                    .add(
                        egui::Button::new("Reset jog to home")
                            .shortcut_text(ui.ctx().format_shortcut(&sc::HOME)),
                    )
                    .clicked()
                {
                    self.wb.reset_jog();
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

    fn notifications(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        for n in &self.wb.notifications {
            if !self.note_times.iter().any(|(id, _)| *id == n.id) {
                self.note_times.push((n.id, now));
            }
        }
        let lifetime = |error: bool| if error { 12.0 } else { 5.0 };
        let times = self.note_times.clone();
        self.wb.notifications.retain(|n| {
            times
                .iter()
                .find(|(id, _)| *id == n.id)
                .is_none_or(|(_, t)| now - t < lifetime(n.error))
        });
        self.note_times
            .retain(|(id, _)| self.wb.notifications.iter().any(|n| n.id == *id));
        if self.wb.notifications.is_empty() {
            return;
        }
        ctx.request_repaint_after(std::time::Duration::from_millis(250));
        let mut close = None;
        egui::Area::new(egui::Id::unique("hexcal-notifications"))
            // Bottom left of the 3D view: over background, clear of the robot and the legend.
            .pivot(egui::Align2::LEFT_BOTTOM)
            .fixed_pos(self.view_rect.map_or(egui::pos2(12.0, 400.0), |r| {
                r.left_bottom() + egui::vec2(10.0, -34.0)
            }))
            .order(egui::Order::Foreground)
            .show(ctx, |ui| {
                ui.set_max_width(460.0);
                for n in &self.wb.notifications {
                    let fill = if n.error {
                        egui::Color32::from_rgb(90, 35, 35)
                    } else {
                        egui::Color32::from_rgb(35, 55, 80)
                    };
                    egui::Frame::popup(ui.style()).fill(fill).show(ui, |ui| {
                        ui.horizontal(|ui| {
                            ui.label(egui::RichText::new(&n.text).color(egui::Color32::WHITE));
                            if ui.small_button("×").clicked() {
                                close = Some(n.id);
                            }
                        });
                    });
                }
            });
        if let Some(id) = close {
            self.wb.notifications.retain(|n| n.id != id);
        }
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
            self.open_path(&p);
        }
    }

    /// The whole window, without eframe's frame: what UI tests drive.
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        self.wb.poll_identify();
        for (text, error) in self.wb.analysis.poll() {
            if error {
                self.wb.notify_error(text);
            } else {
                self.wb.notify(text);
            }
        }
        self.wb.analysis.visible = self.tab == Tab::Analysis && self.import.is_none();
        self.poll_dialog();
        self.dropped_files(&ctx);
        let mut requests = Vec::new();
        self.shortcuts(&ctx, &mut requests);

        egui::Panel::top("menu").show(ui, |ui| self.menu(ui, &mut requests));
        // The wizard has wider tables than the tabs: its own panel, with its own width.
        let (side_id, side_width) = if self.import.is_some() {
            ("import-side", 560.0)
        } else {
            ("side", 380.0)
        };
        egui::Panel::left(side_id)
            .resizable(true)
            .default_size(side_width)
            .min_size(300.0)
            .show(ui, |ui| {
                if let Some(w) = &mut self.import {
                    let action = egui::ScrollArea::vertical()
                        .show(ui, |ui| import::panel(ui, w, &mut requests))
                        .inner;
                    match action {
                        Some(WizardAction::Close) => self.import = None,
                        Some(WizardAction::Use) => self.use_imported_frames(),
                        None => {}
                    }
                    return;
                }
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.tab, Tab::Jog, "Jog");
                    ui.selectable_value(&mut self.tab, Tab::Data, "Data");
                    ui.selectable_value(&mut self.tab, Tab::Identify, "Identify");
                    ui.selectable_value(&mut self.tab, Tab::Analysis, "Analysis");
                });
                ui.separator();
                egui::ScrollArea::vertical().show(ui, |ui| match self.tab {
                    Tab::Jog => panels::jog(ui, &mut self.wb),
                    Tab::Data => panels::data(ui, &mut self.wb, &self.recent.files, &mut requests),
                    Tab::Identify => panels::identify(ui, &mut self.wb, &mut requests),
                    Tab::Analysis => {
                        let robot = self.wb.nominal.robot.clone();
                        let jog = self.wb.jog.pose;
                        let action =
                            analysis::panel(ui, &mut self.wb.analysis, &robot, &jog, &mut requests);
                        if let Some(analysis::AnalysisAction::JogTo(p)) = action {
                            self.wb.jog_to(p);
                        }
                    }
                });
            });
        // The charts are of the loaded measurements; the wizard's preview needs the room.
        if self.import.is_none() {
            egui::Panel::bottom("charts")
                .resizable(true)
                .default_size(210.0)
                .min_size(120.0)
                .show(ui, |ui| panels::charts(ui, &mut self.wb));
        }
        let view = egui::CentralPanel::no_frame().show(ui, |ui| {
            let rect = ui.available_rect_before_wrap();
            match &mut self.import {
                Some(w) => viewport::show_preview(ui, w, &self.wb.nominal.robot, self.gpu),
                None => viewport::show(ui, &mut self.wb, self.gpu),
            }
            rect
        });
        self.view_rect = Some(view.inner);
        self.notifications(&ctx);

        for r in requests {
            self.handle_request(&ctx, r);
        }
        if let Some(img) = self.screenshot_image.lock().ok().and_then(|mut s| s.take()) {
            if let Some(path) = self.auto_screenshot.clone() {
                match write_png(&path, &img) {
                    Ok(()) => eprintln!("wrote screenshot {}", path.display()),
                    Err(e) => eprintln!("error: {e}"),
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            } else {
                self.pending_screenshot_save = Some(img);
                self.open_dialog(Purpose::SaveScreenshot);
            }
        }
        if self.wb.job.is_some() || self.dialog.is_some() || self.wb.analysis.busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }

    fn auto_screenshot(&mut self, ctx: &egui::Context) {
        if self.auto_screenshot.is_none() || self.auto_screenshot_requested {
            return;
        }
        if self.wait_for_identify && self.wb.result.is_none() {
            if self.wb.job.is_none() {
                self.start_identify(ctx);
                // A failed start leaves no job: take the picture anyway, with the message.
                if self.wb.job.is_none() {
                    self.wait_for_identify = false;
                }
            }
            ctx.request_repaint();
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

    fn bench_frame(&mut self, ctx: &egui::Context) -> bool {
        let Some(b) = &mut self.bench else {
            return false;
        };
        let now = Instant::now();
        if let Some(last) = b.last {
            b.times_ms.push((now - last).as_secs_f64() * 1e3);
        }
        b.last = Some(now);
        self.wb.camera.orbit(glam::Vec2::new(0.01, 0.0));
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

fn write_png(path: &Path, img: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = img.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for p in &img.pixels {
        rgba.extend_from_slice(&p.to_srgba_unmultiplied());
    }
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| format!("{}: cannot encode PNG: {e}", path.display()))?;
    crate::io::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

use image::ImageEncoder as _;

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
        if self.bench_frame(&ctx) {
            // The baseline: the same window and options with an empty central panel.
            egui::CentralPanel::default().show(ui, |_| {});
            return;
        }
        self.ui_contents(ui);
        self.auto_screenshot(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        let p = Persisted {
            recent: self.recent.clone(),
            tab: self.tab,
            msaa: Some(self.msaa),
        };
        eframe::set_value(storage, PERSIST_KEY, &p);
    }
}
