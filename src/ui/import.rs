//! The "Import CMM features" wizard: feature files in (one or many, format detected from the
//! content), roles assigned to label patterns (from a map file, guessed from the labels, or
//! chosen per label family, and saved as a map), the plan chosen, the frames previewed in
//! machine coordinates with their checks, and out comes the measurement set identification
//! takes. The state and its actions are here with no drawing but [`panel`]; the 3D preview
//! is built by `scene::build_mcs_scene`. Nothing here touches the loaded measurements until
//! the user says "Use as measurements".

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use eframe::egui;

use crate::cmm::assemble::{AssembleError, LabelMap, assemble, feature_pose_ids};
use crate::cmm::roles::{LabelFamily, guess_map, label_families, role_counts};
use crate::cmm::{CheckLimits, Feature, Geometry, MeasuredPose, PoseChecks, Role, check_poses};
use crate::io::features::{FeatureFormat, read_features};
use crate::io::{self, Commanded};
use crate::measurement::PoseId;
use crate::render::OrbitCamera;

use super::panels::Request;

/// A features file that was read.
#[derive(Debug, Clone)]
pub struct ImportedFile {
    pub path: PathBuf,
    pub format: FeatureFormat,
    pub features: Vec<Feature>,
    /// Statements or rows the reader skipped (DMIS statements that are not features).
    pub skipped: usize,
}

/// The plan that joins commanded legs (or poses) to the frames by pose id.
#[derive(Debug, Clone)]
pub struct PlanFile {
    pub path: PathBuf,
    pub rows: Vec<(PoseId, Commanded)>,
}

/// The frames built from the current files and map.
#[derive(Debug, Clone)]
pub struct Preview {
    pub poses: Vec<(PoseId, MeasuredPose)>,
    pub checks: Vec<PoseChecks>,
}

/// The wizard's whole state.
pub struct ImportWizard {
    pub files: Vec<ImportedFile>,
    /// All files' features, in file order.
    pub features: Vec<Feature>,
    pub families: Vec<LabelFamily>,
    pub map: LabelMap,
    /// Where the map came from, shown next to it.
    pub map_origin: String,
    pub plan: Option<PlanFile>,
    /// The user's choice to use (true) or leave out (false) a pose; without one a pose is
    /// used unless its checks flag it.
    pub overrides: BTreeMap<PoseId, bool>,
    /// The frames, or why they cannot be built.
    pub preview: Option<Result<Preview, String>>,
    /// Pose ids in the plan without features or the other way round.
    pub plan_error: Option<String>,
    pub limits: CheckLimits,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    /// The preview's own camera, so the workbench's view is as it was after the wizard.
    pub camera: OrbitCamera,
    pub fit_requested: bool,
    /// Whether the features table is open.
    pub show_features: bool,
    /// Per feature, its role and pose under the map; per role, how many features it
    /// selects; per family, its role. Kept with the map so a frame costs no matching.
    pub roles: Vec<Option<(Role, Option<String>)>>,
    pub counts: Vec<(Role, usize)>,
    pub unmatched: usize,
    pub family_roles: Vec<Option<Role>>,
}

impl Default for ImportWizard {
    fn default() -> Self {
        Self::new()
    }
}

impl ImportWizard {
    pub fn new() -> Self {
        Self {
            files: Vec::new(),
            features: Vec::new(),
            families: Vec::new(),
            map: LabelMap::default(),
            map_origin: "role names (no map file)".into(),
            plan: None,
            overrides: BTreeMap::new(),
            preview: None,
            plan_error: None,
            limits: CheckLimits::default(),
            selected: None,
            hovered: None,
            camera: OrbitCamera::default(),
            fit_requested: true,
            show_features: false,
            roles: Vec::new(),
            counts: Role::ALL.iter().map(|r| (*r, 0)).collect(),
            unmatched: 0,
            family_roles: Vec::new(),
        }
    }

    /// Reads feature files; a file that fails is reported and not added, the others are.
    /// A file already in the list is read again.
    pub fn add_files(&mut self, paths: &[PathBuf]) -> Vec<String> {
        let mut errors = Vec::new();
        for path in paths {
            match read_features(path) {
                Ok(f) => {
                    eprintln!(
                        "read {} features from {} ({:?})",
                        f.features.len(),
                        path.display(),
                        f.format
                    );
                    let file = ImportedFile {
                        path: path.clone(),
                        format: f.format,
                        features: f.features,
                        skipped: f.skipped.len(),
                    };
                    match self.files.iter_mut().find(|x| x.path == *path) {
                        Some(old) => *old = file,
                        None => self.files.push(file),
                    }
                }
                Err(e) => errors.push(e.to_string()),
            }
        }
        self.files_changed();
        errors
    }

    pub fn remove_file(&mut self, index: usize) {
        if index < self.files.len() {
            self.files.remove(index);
            self.files_changed();
        }
    }

    fn files_changed(&mut self) {
        self.features = self
            .files
            .iter()
            .flat_map(|f| f.features.iter().cloned())
            .collect();
        self.families = label_families(&self.features);
        // A fresh import with labels the role names do not cover: start from the guess.
        let (_, unmatched) = role_counts(&self.features, &self.map);
        if unmatched == self.features.len() && !self.features.is_empty() {
            let (map, n) = guess_map(&self.families, &self.map);
            if n > 0 {
                self.map = map;
                self.map_origin = format!("guessed from the labels ({n} of 6 roles)");
            }
        }
        self.fit_requested = true;
        self.rebuild();
    }

    pub fn set_map(&mut self, map: LabelMap, origin: String) {
        self.map = map;
        self.map_origin = origin;
        self.rebuild();
    }

    /// Reads a label map file; on failure the current map stays.
    pub fn load_map(&mut self, path: &Path) -> Result<(), String> {
        let map = io::features::read_label_map(path).map_err(|e| e.to_string())?;
        self.set_map(map, path.display().to_string());
        Ok(())
    }

    pub fn save_map(&mut self, path: &Path) -> Result<(), String> {
        let comment = format!(
            "Label map written by hexcal {} (role = \"label pattern\", {{pose}} and * allowed)",
            env!("CARGO_PKG_VERSION")
        );
        io::features::write_label_map(path, &self.map, &comment).map_err(|e| e.to_string())?;
        self.map_origin = path.display().to_string();
        Ok(())
    }

    /// Sets one role's pattern (typed, or taken from a family).
    pub fn set_pattern(&mut self, role: Role, pattern: String) {
        if self.map.patterns.get(&role) != Some(&pattern) {
            self.map.patterns.insert(role, pattern);
            self.map_origin = "edited".into();
            self.rebuild();
        }
    }

    /// Assigns `role` to the family at `index`: its pattern replaces the role's.
    pub fn assign_family(&mut self, index: usize, role: Role) {
        if let Some(f) = self.families.get(index) {
            let pattern = f.pattern_for(role);
            self.set_pattern(role, pattern);
        }
    }

    pub fn guess_roles(&mut self) -> usize {
        let (map, n) = guess_map(&self.families, &self.map);
        self.set_map(map, format!("guessed from the labels ({n} of 6 roles)"));
        n
    }

    /// Reads the plan; on failure the current plan stays.
    pub fn load_plan(&mut self, path: &Path) -> Result<(), String> {
        let rows = io::read_plan(path).map_err(|e| e.to_string())?;
        self.plan = Some(PlanFile {
            path: path.to_path_buf(),
            rows,
        });
        self.rebuild();
        Ok(())
    }

    /// The role a family's features take under the current map, if any.
    pub fn family_role(&self, index: usize) -> Option<Role> {
        self.family_roles.get(index).copied().flatten()
    }

    /// Builds the frames of every pose the features name, and compares them with the plan.
    pub fn rebuild(&mut self) {
        self.plan_error = None;
        self.roles = self.features.iter().map(|f| self.map.classify(f)).collect();
        let (counts, unmatched) = role_counts(&self.features, &self.map);
        self.counts = counts;
        self.unmatched = unmatched;
        self.family_roles = self
            .families
            .iter()
            .map(|fam| {
                let i = self.features.iter().position(|x| x.label == fam.example)?;
                self.roles[i].as_ref().map(|(r, _)| *r)
            })
            .collect();
        if self.features.is_empty() {
            self.preview = None;
            return;
        }
        let built = feature_pose_ids(&self.features, &self.map)
            .and_then(|ids| {
                if ids.is_empty() {
                    // No platform feature matched: name the first role that found nothing.
                    return Err(AssembleError::MissingRole {
                        pose: "any".into(),
                        role: Role::PlatformCenter.name(),
                        pattern: self
                            .map
                            .patterns
                            .get(&Role::PlatformCenter)
                            .cloned()
                            .unwrap_or_default(),
                    });
                }
                assemble(&self.features, &self.map, &ids)
            })
            .map_err(|e| e.to_string());
        self.preview = Some(built.map(|poses| {
            let checks = check_poses(&poses, &self.limits);
            Preview { poses, checks }
        }));
        if let (Some(plan), Some(Ok(p))) = (&self.plan, &self.preview) {
            let have: BTreeSet<&PoseId> = p.poses.iter().map(|(id, _)| id).collect();
            let want: BTreeSet<&PoseId> = plan.rows.iter().map(|(id, _)| id).collect();
            let list = |s: Vec<&&PoseId>| {
                s.iter()
                    .map(|id| id.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let missing: Vec<&&PoseId> = want.difference(&have).collect();
            let extra: Vec<&&PoseId> = have.difference(&want).collect();
            let mut errs = Vec::new();
            if !missing.is_empty() {
                errs.push(AssembleError::PlanWithoutFeatures(list(missing)).to_string());
            }
            if !extra.is_empty() {
                errs.push(AssembleError::FeaturesWithoutPlan(list(extra)).to_string());
            }
            if !errs.is_empty() {
                self.plan_error = Some(format!("{}: {}", plan.path.display(), errs.join("; ")));
            }
        }
        if let Some(Ok(p)) = &self.preview
            && self.selected.is_some_and(|s| s >= p.poses.len())
        {
            self.selected = None;
        }
    }

    /// Whether the pose at `index` of the preview goes into the measurement set.
    pub fn is_used(&self, index: usize) -> bool {
        let Some(Ok(p)) = &self.preview else {
            return false;
        };
        let Some(c) = p.checks.get(index) else {
            return false;
        };
        self.overrides
            .get(&c.pose)
            .copied()
            .unwrap_or(c.flags.is_empty())
    }

    pub fn set_used(&mut self, index: usize, used: bool) {
        if let Some(Ok(p)) = &self.preview
            && let Some(c) = p.checks.get(index)
        {
            self.overrides.insert(c.pose.clone(), used);
        }
    }

    /// The plan rows of the used poses with their measured frames, in plan order, or why
    /// there are none yet.
    pub fn used_rows(&self) -> Result<Vec<(PoseId, Commanded, crate::model::Pose)>, String> {
        let plan = self
            .plan
            .as_ref()
            .ok_or("choose the plan file (commanded legs or poses per pose id)")?;
        let preview = match &self.preview {
            None => return Err("add a features file".into()),
            Some(Err(e)) => return Err(e.clone()),
            Some(Ok(p)) => p,
        };
        if let Some(e) = &self.plan_error {
            return Err(e.clone());
        }
        let index: BTreeMap<&PoseId, usize> = preview
            .poses
            .iter()
            .enumerate()
            .map(|(j, (id, _))| (id, j))
            .collect();
        let rows: Vec<_> = plan
            .rows
            .iter()
            .filter_map(|(id, c)| {
                let j = *index.get(id)?;
                self.is_used(j)
                    .then(|| (id.clone(), *c, preview.poses[j].1.pose))
            })
            .collect();
        if rows.is_empty() {
            return Err("every pose is left out: tick at least one".into());
        }
        Ok(rows)
    }

    /// The measurement CSV of the used poses, and their number.
    pub fn measurement_csv(&self) -> Result<(String, usize), String> {
        let rows = self.used_rows()?;
        let left_out: Vec<String> = match &self.preview {
            Some(Ok(p)) => p
                .checks
                .iter()
                .enumerate()
                .filter(|(j, _)| !self.is_used(*j))
                .map(|(_, c)| c.pose.to_string())
                .collect(),
            _ => Vec::new(),
        };
        let mut comment = format!(
            "Frames built by hexcal {} from {} with plan {}",
            env!("CARGO_PKG_VERSION"),
            self.file_list(),
            self.plan
                .as_ref()
                .map_or_else(String::new, |p| p.path.display().to_string())
        );
        if !left_out.is_empty() {
            comment.push_str(&format!("\nLeft out: poses {}", left_out.join(", ")));
        }
        Ok((io::measured_plan_csv(&rows, &comment), rows.len()))
    }

    /// The files, for names and comments.
    pub fn file_list(&self) -> String {
        match self.files.as_slice() {
            [] => "no files".into(),
            [one] => one.path.display().to_string(),
            [first, rest @ ..] => format!("{} and {} more", first.path.display(), rest.len()),
        }
    }

    /// A name for the measurement set.
    pub fn set_name(&self) -> String {
        format!("CMM features: {}", self.file_list())
    }
}

/// What the wizard asks the app to do with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WizardAction {
    /// Make the frames the measurement set and close.
    Use,
    Close,
}

fn kind_of(g: &Geometry) -> &'static str {
    match g {
        Geometry::Point(_) => "point",
        Geometry::Plane { .. } => "plane",
        Geometry::Circle { .. } => "circle",
    }
}

fn heading(ui: &mut egui::Ui, n: usize, text: &str, done: bool) {
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new(format!("{n}. {text}")).strong());
        if done {
            ui.label(egui::RichText::new("done").color(egui::Color32::from_rgb(120, 200, 120)));
        }
    });
}

const WARN: egui::Color32 = egui::Color32::from_rgb(240, 120, 100);

/// The wizard in the side panel.
pub fn panel(
    ui: &mut egui::Ui,
    w: &mut ImportWizard,
    requests: &mut Vec<Request>,
) -> Option<WizardAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        ui.heading("Import CMM features");
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            if ui
                .button("Cancel")
                .on_hover_text("Close the wizard; the loaded measurements stay as they are")
                .clicked()
            {
                action = Some(WizardAction::Close);
            }
        });
    });
    ui.small(
        "The 3D view shows the features and frames in machine coordinates while this is open.",
    );
    let csv = w.used_rows().map(|rows| rows.len());
    ui.horizontal(|ui| {
        let r = ui
            .add_enabled(csv.is_ok(), egui::Button::new("Use as measurements"))
            .on_hover_text("Replace the measurement set with these frames (then Identify)");
        let r = match &csv {
            Err(e) => r.on_disabled_hover_text(e),
            Ok(_) => r,
        };
        if r.clicked() {
            action = Some(WizardAction::Use);
        }
        if ui
            .add_enabled(csv.is_ok(), egui::Button::new("Save measurement CSV…"))
            .on_hover_text(
                "Write the frames as a measurement CSV (what hexcal frames --out writes)",
            )
            .clicked()
        {
            requests.push(Request::SaveFramesCsv);
        }
    });
    match &csv {
        Ok(n) => {
            ui.small(format!("{n} poses go into the measurement set"));
        }
        Err(e) => {
            ui.small(format!("not ready: {e}"));
        }
    }
    ui.separator();

    // 1. Files.
    heading(ui, 1, "Feature files", !w.files.is_empty());
    ui.horizontal(|ui| {
        if ui
            .button("Add files…")
            .on_hover_text("Features CSV, DMIS output (.dmo, .dms) or CALYPSO tables (_chr.txt); several at once")
            .clicked()
        {
            requests.push(Request::AddFeatureFiles);
        }
        ui.small("or drop them on the window");
    });
    let mut remove = None;
    if !w.files.is_empty() {
        egui::Grid::new("import-files")
            .striped(true)
            .num_columns(5)
            .show(ui, |ui| {
                ui.label("file");
                ui.label("format");
                ui.label("features");
                ui.label("skipped");
                ui.label("");
                ui.end_row();
                for (i, f) in w.files.iter().enumerate() {
                    let name = f.path.file_name().map_or_else(
                        || f.path.display().to_string(),
                        |n| n.to_string_lossy().into_owned(),
                    );
                    ui.label(name).on_hover_text(f.path.display().to_string());
                    ui.label(match f.format {
                        FeatureFormat::Csv => "features CSV",
                        FeatureFormat::Dmis => "DMIS",
                        FeatureFormat::Calypso => "CALYPSO",
                    });
                    ui.label(f.features.len().to_string());
                    ui.label(f.skipped.to_string())
                        .on_hover_text("statements that are not features (hexcal features --list-skipped lists them)");
                    if ui
                        .small_button("×")
                        .on_hover_text(format!("Remove {}", f.path.display()))
                        .clicked()
                    {
                        remove = Some(i);
                    }
                    ui.end_row();
                }
            });
        ui.checkbox(
            &mut w.show_features,
            format!("Show the {} features", w.features.len()),
        );
        if w.show_features {
            features_table(ui, w);
        }
    }
    if let Some(i) = remove {
        w.remove_file(i);
    }
    ui.separator();

    // 2. Roles.
    let counts = w.counts.clone();
    let unmatched = w.unmatched;
    let roles_done = !w.features.is_empty() && counts.iter().all(|(_, n)| *n > 0);
    heading(ui, 2, "Roles of the labels", roles_done);
    ui.horizontal_wrapped(|ui| {
        if ui.button("Open map…").on_hover_text("A label map (TOML): role = \"pattern\"").clicked() {
            requests.push(Request::OpenLabelMap);
        }
        if ui.button("Save map…").on_hover_text("Save these patterns as a label map for hexcal frames --labels").clicked() {
            requests.push(Request::SaveLabelMap);
        }
        if ui
            .add_enabled(!w.families.is_empty(), egui::Button::new("Guess from labels"))
            .on_hover_text("Assign roles from words like base/grund, platform/PL, plane/ebene, centre/mitte, marker/marke")
            .clicked()
        {
            w.guess_roles();
        }
    });
    ui.small(format!("map: {}", w.map_origin));
    let mut edits = Vec::new();
    egui::Grid::new("import-roles")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.label("role");
            ui.label("label pattern ({pose}, *)");
            ui.label("features");
            ui.end_row();
            for (role, n) in &counts {
                let label = ui.label(role.name());
                let mut text = w.map.patterns.get(role).cloned().unwrap_or_default();
                let r = ui.add_sized(
                    [220.0, ui.spacing().interact_size.y],
                    egui::TextEdit::singleline(&mut text).font(egui::TextStyle::Monospace),
                );
                let r = r.labelled_by(label.id);
                if r.changed() {
                    edits.push((*role, text));
                }
                if *n == 0 {
                    ui.colored_label(WARN, "none");
                } else {
                    ui.label(n.to_string());
                }
                ui.end_row();
            }
        });
    for (role, text) in edits {
        w.set_pattern(role, text);
    }
    if unmatched > 0 {
        ui.colored_label(
            egui::Color32::from_rgb(230, 180, 80),
            format!("{unmatched} features match no role (they are ignored)"),
        );
    }
    if !w.families.is_empty() {
        egui::CollapsingHeader::new(format!("Label families ({})", w.families.len()))
            .default_open(unmatched > 0)
            .show(ui, |ui| families_table(ui, w));
    }
    ui.separator();

    // 3. Plan.
    heading(ui, 3, "Plan", w.plan.is_some() && w.plan_error.is_none());
    ui.horizontal(|ui| {
        if ui
            .button("Choose plan…")
            .on_hover_text(
                "CSV with pose and l1..l6 (or cmd_x..cmd_gamma): what was commanded at each pose",
            )
            .clicked()
        {
            requests.push(Request::OpenPlan);
        }
        match &w.plan {
            Some(p) => {
                let legs = p.rows.iter().all(|(_, c)| matches!(c, Commanded::Legs(_)));
                ui.label(format!(
                    "{} poses ({}) from {}",
                    p.rows.len(),
                    if legs {
                        "commanded legs"
                    } else {
                        "commanded poses"
                    },
                    p.path.file_name().map_or_else(
                        || p.path.display().to_string(),
                        |n| n.to_string_lossy().into_owned()
                    )
                ))
                .on_hover_text(p.path.display().to_string());
            }
            None => {
                ui.label("none yet");
            }
        }
    });
    if let Some(e) = &w.plan_error {
        ui.colored_label(WARN, e);
    }
    ui.separator();

    // 4. Frames and checks.
    let ok = matches!(&w.preview, Some(Ok(_)));
    heading(ui, 4, "Frames and checks", ok);
    match &w.preview {
        None => {
            ui.label("add a features file");
        }
        Some(Err(e)) => {
            ui.colored_label(WARN, e);
        }
        Some(Ok(_)) => checks_table(ui, w),
    }
    action
}

fn features_table(ui: &mut egui::Ui, w: &ImportWizard) {
    let row_h = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
    egui::ScrollArea::both()
        .id_salt("import-features")
        .max_height(220.0)
        .show_rows(ui, row_h, w.features.len() + 1, |ui, rows| {
            egui::Grid::new("import-features-grid")
                .striped(true)
                .num_columns(6)
                .start_row(rows.start)
                .show(ui, |ui| {
                    for i in rows {
                        if i == 0 {
                            for h in ["label", "pose", "kind", "x, y, z (mm)", "role", "source"] {
                                ui.label(egui::RichText::new(h).strong());
                            }
                            ui.end_row();
                            continue;
                        }
                        let f = &w.features[i - 1];
                        let p = f.geometry.location();
                        ui.monospace(&f.label);
                        ui.label(f.pose.as_deref().unwrap_or("–"));
                        ui.label(kind_of(&f.geometry));
                        ui.monospace(format!("{:.4}, {:.4}, {:.4}", p.x, p.y, p.z));
                        match &w.roles[i - 1] {
                            Some((r, _)) => ui.label(r.name()),
                            None => ui.weak("none"),
                        };
                        ui.weak(&f.source);
                        ui.end_row();
                    }
                });
        });
}

fn families_table(ui: &mut egui::Ui, w: &mut ImportWizard) {
    let mut assign = None;
    egui::Grid::new("import-families")
        .striped(true)
        .num_columns(4)
        .show(ui, |ui| {
            ui.label("labels");
            ui.label("features");
            ui.label("kind");
            ui.label("role");
            ui.end_row();
            for i in 0..w.families.len() {
                let f = &w.families[i];
                let shape_label = ui
                    .monospace(&f.shape)
                    .on_hover_text(format!("e.g. {} ({})", f.example, f.source));
                ui.label(f.count.to_string());
                let mut kinds = Vec::new();
                for (n, k) in [
                    (f.points, "points"),
                    (f.circles, "circles"),
                    (f.planes, "planes"),
                ] {
                    if n > 0 {
                        kinds.push(k);
                    }
                }
                ui.label(kinds.join(", "));
                let current = w.family_role(i);
                let shape = f.shape.clone();
                egui::ComboBox::from_id_salt(("family-role", i))
                    .selected_text(current.map_or("none", |r| r.name()))
                    .show_ui(ui, |ui| {
                        for role in Role::ALL {
                            if ui
                                .selectable_label(current == Some(role), role.name())
                                .on_hover_text(format!(
                                    "{} = \"{}\"",
                                    role.name(),
                                    w.families[i].pattern_for(role)
                                ))
                                .clicked()
                            {
                                assign = Some((i, role));
                            }
                        }
                    })
                    .response
                    .labelled_by(shape_label.id)
                    .on_hover_text(format!("Role of the labels {shape}"));
                ui.end_row();
            }
        });
    if let Some((i, role)) = assign {
        w.assign_family(i, role);
    }
}

fn checks_table(ui: &mut egui::Ui, w: &mut ImportWizard) {
    let Some(Ok(p)) = &w.preview else { return };
    let n = p.poses.len();
    let flagged = p.checks.iter().filter(|c| !c.flags.is_empty()).count();
    let base_repeated = p.poses.iter().any(|(_, m)| m.base_per_pose);
    let base = &p.poses[0].1.base;
    ui.label(format!(
        "{n} poses · base plane flatness {:.2} µm (max {:.2} µm) over {} points{}",
        base.plane.flatness_rms_mm * 1e3,
        base.plane.flatness_max_mm * 1e3,
        base.plane.points,
        if base_repeated {
            " · base probed per pose"
        } else {
            " · base probed once"
        }
    ));
    if flagged > 0 {
        ui.colored_label(
            WARN,
            format!("{flagged} poses fail the checks and are left out unless ticked"),
        );
    }
    let mut toggles = Vec::new();
    let mut select = None;
    // Rows on demand: an export of thousands of poses must not cost a frame each.
    let row_h = ui.spacing().interact_size.y;
    egui::ScrollArea::both()
        .id_salt("import-checks")
        .max_height(420.0)
        .show_rows(ui, row_h, p.checks.len() + 1, |ui, rows| {
        egui::Grid::new("import-checks-grid")
            .striped(true)
            .num_columns(7)
            .start_row(rows.start)
            .show(ui, |ui| {
                if rows.start == 0 {
                for (h, tip) in [
                    ("use", "Ticked poses go into the measurement set; flagged ones start unticked"),
                    ("pose", "Pose id; click to select it here and in the 3D view"),
                    ("flatness (µm)", "Largest distance of a platform plane point from the fitted plane"),
                    ("centre off (µm)", "Distance of the platform centre hole from the platform plane"),
                    ("marker off (µm)", "Distance of the platform marker hole from the platform plane"),
                    ("marker Δ (µm)", "Centre-to-marker distance minus its median over the poses"),
                    ("drift (µm)", "Movement of the base frame origin from the first pose (when the base is probed per pose)"),
                ] {
                    ui.label(egui::RichText::new(h).strong()).on_hover_text(tip);
                }
                ui.end_row();
                }
                for j in rows.start.max(1) - 1..rows.end - 1 {
                    let c = &p.checks[j];
                    let mut used = w.is_used(j);
                    if ui
                        .checkbox(&mut used, "")
                        .on_hover_text(format!("Use pose {} in the measurement set", c.pose))
                        .changed()
                    {
                        toggles.push((j, used));
                    }
                    let label = if c.flags.is_empty() {
                        egui::RichText::new(c.pose.to_string())
                    } else {
                        egui::RichText::new(format!("{} !", c.pose)).color(WARN)
                    };
                    let r = ui.selectable_label(w.selected == Some(j), label);
                    let r = if c.flags.is_empty() {
                        r.on_hover_text("passes every check")
                    } else {
                        r.on_hover_text(c.flags.join("\n"))
                    };
                    if r.clicked() {
                        select = Some(j);
                    }
                    ui.label(format!("{:.2}", c.platform_flatness_max_mm * 1e3));
                    ui.label(format!("{:.2}", c.platform_center_offset_mm * 1e3));
                    ui.label(format!("{:.2}", c.platform_marker_offset_mm * 1e3));
                    ui.label(format!("{:+.2}", c.marker_distance_deviation_mm * 1e3));
                    ui.label(c.base_drift_mm.map_or_else(|| "–".into(), |d| format!("{:.2}", d * 1e3)));
                    ui.end_row();
                }
            });
    });
    for (j, used) in toggles {
        w.set_used(j, used);
    }
    if let Some(j) = select {
        w.selected = if w.selected == Some(j) { None } else { Some(j) };
    }
    if let (Some(j), Some(Ok(p))) = (w.selected, &w.preview)
        && let Some(c) = p.checks.get(j)
    {
        let pose = p.poses[j].1.pose;
        ui.label(format!("pose {}: {}", c.pose, pose.describe(4)));
        for f in &c.flags {
            ui.colored_label(WARN, f);
        }
    }
}
