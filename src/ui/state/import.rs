//! The "Import CMM features" wizard: feature files in (one or many, format detected from the
//! content), roles assigned to label patterns (from a map file, guessed from the labels, or
//! chosen per label family, and saved as a map), the plan chosen, the frames previewed in
//! machine coordinates with their checks, and out comes the measurement set identification
//! takes. The state and its actions are here, with no egui; `views::import` draws the panel
//! and `scene::build_mcs_scene` the 3D preview. Nothing here touches the loaded measurements until
//! the user says "Use as measurements".

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::cmm::assemble::{AssembleError, LabelMap, assemble, feature_pose_ids};
use crate::cmm::roles::{LabelFamily, guess_map, label_families, role_counts};
use crate::cmm::{CheckLimits, Feature, MeasuredPose, PoseChecks, Role, check_poses};
use crate::io::features::{FeatureFormat, read_features};
use crate::io::{self, Commanded};
use crate::measurement::PoseId;
use crate::render::OrbitCamera;

use super::error::WorkbenchError;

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

/// Pose ids in the plan without features, or with features but not in the plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {}", path.display(), list(errors))]
pub struct PlanMismatch {
    pub path: PathBuf,
    pub errors: Vec<AssembleError>,
}

fn list(errors: &[AssembleError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why the wizard has no measurement set to give yet: what the user must do first.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotReady {
    #[error("choose the plan file (commanded legs or poses per pose id)")]
    NoPlan,
    #[error("add a features file")]
    NoFeatures,
    #[error(transparent)]
    Features(AssembleError),
    #[error(transparent)]
    Plan(PlanMismatch),
    #[error("every pose is left out: tick at least one")]
    AllLeftOut,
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
    pub preview: Option<Result<Preview, AssembleError>>,
    /// Pose ids in the plan without features or the other way round.
    pub plan_error: Option<PlanMismatch>,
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
    pub fn add_files(&mut self, paths: &[PathBuf]) -> Vec<WorkbenchError> {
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
                Err(e) => errors.push(e.into()),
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
    pub fn load_map(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let map = io::features::read_label_map(path)?;
        self.set_map(map, path.display().to_string());
        Ok(())
    }

    pub fn save_map(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let comment = format!(
            "Label map written by hexcal {} (role = \"label pattern\", {{pose}} and * allowed)",
            env!("CARGO_PKG_VERSION")
        );
        io::features::write_label_map(path, &self.map, &comment)?;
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
    pub fn load_plan(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let rows = io::read_plan(path)?;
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
        let built = feature_pose_ids(&self.features, &self.map).and_then(|ids| {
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
        });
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
            let mut errors = Vec::new();
            if !missing.is_empty() {
                errors.push(AssembleError::PlanWithoutFeatures(list(missing)));
            }
            if !extra.is_empty() {
                errors.push(AssembleError::FeaturesWithoutPlan(list(extra)));
            }
            if !errors.is_empty() {
                self.plan_error = Some(PlanMismatch {
                    path: plan.path.clone(),
                    errors,
                });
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
    pub fn used_rows(&self) -> Result<Vec<(PoseId, Commanded, crate::model::Pose)>, NotReady> {
        let plan = self.plan.as_ref().ok_or(NotReady::NoPlan)?;
        let preview = match &self.preview {
            None => return Err(NotReady::NoFeatures),
            Some(Err(e)) => return Err(NotReady::Features(e.clone())),
            Some(Ok(p)) => p,
        };
        if let Some(e) = &self.plan_error {
            return Err(NotReady::Plan(e.clone()));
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
            return Err(NotReady::AllLeftOut);
        }
        Ok(rows)
    }

    /// The measurement CSV of the used poses, and their number.
    pub fn measurement_csv(&self) -> Result<(String, usize), WorkbenchError> {
        let rows = self
            .used_rows()
            .map_err(|e| WorkbenchError::needs(e.to_string()))?;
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
