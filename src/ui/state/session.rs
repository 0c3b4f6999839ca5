//! Sessions, recent files and the recovery file. A session holds the robot's and the
//! measurement files' contents (not only their paths, so it survives the files moving),
//! the method, the view, the jog's pivot and axes and the Analysis tab's inputs. The recovery file is the same
//! session, written atomically whenever the document changes and removed on a clean exit:
//! finding one at start-up means the last run crashed or was killed, and the window offers
//! it back. No egui here.

use std::path::{Path, PathBuf};

use crate::io;
use crate::model::LEGS;
use crate::render::OrbitCamera;

use super::error::WorkbenchError;

pub const SESSION_FORMAT: &str = "hexcal-session";

/// A saved workbench.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Session {
    pub format: String,
    pub version: u32,
    /// The robot file's name and text; `null` in a session with no robot.
    #[serde(default)]
    pub robot_name: Option<String>,
    #[serde(default)]
    pub robot_toml: Option<String>,
    pub measurements_name: Option<String>,
    pub measurements_csv: Option<String>,
    #[serde(default)]
    pub validation_name: Option<String>,
    #[serde(default)]
    pub validation_csv: Option<String>,
    pub method: String,
    /// Model parts, robust, folds, noise and weighting (sessions from before they were kept
    /// have none); the method is `method`.
    #[serde(default)]
    pub identify: Option<super::settings::SavedSettings>,
    /// Whether identification had been run; it is re-run on load.
    pub identified: bool,
    pub camera: OrbitCamera,
    pub magnification: f32,
    /// The Analysis tab's repeatability run and clearance model (sessions from before they
    /// were kept have neither).
    #[serde(default)]
    pub points_name: Option<String>,
    #[serde(default)]
    pub points_csv: Option<String>,
    /// The Analysis tab's accuracy measurement (commanded targets).
    #[serde(default)]
    pub accuracy_name: Option<String>,
    #[serde(default)]
    pub accuracy_csv: Option<String>,
    #[serde(default)]
    pub accuracy_earlier_name: Option<String>,
    #[serde(default)]
    pub accuracy_earlier_csv: Option<String>,
    #[serde(default)]
    pub backlash_mm: Option<[f64; LEGS]>,
    #[serde(default)]
    pub joint_clearance_mm: Option<[f64; LEGS]>,
    /// The jog's pivot in the platform frame (mm); sessions from before it was kept have
    /// none and take the robot's default (its tool point, else the platform origin).
    #[serde(default)]
    pub jog_pivot_mm: Option<[f64; 3]>,
    /// The axes the jog steps in: "base" or "platform" (none: "base").
    #[serde(default)]
    pub jog_axes: Option<String>,
}

impl Session {
    /// Reads a session's text; `origin` names it in messages.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, WorkbenchError> {
        let s: Session = serde_json::from_str(text).map_err(|e| {
            io::FileError::new(origin, format!("not a hexcal session: {e}")).at_line(e.line())
        })?;
        if s.format != SESSION_FORMAT {
            return Err(io::FileError::new(
                origin,
                format!(
                    "key 'format': expected \"{SESSION_FORMAT}\", found \"{}\"",
                    s.format
                ),
            )
            .into());
        }
        Ok(s)
    }

    /// One line on what it holds, for the recovery offer.
    pub fn describe(&self) -> String {
        let robot = self.robot_name.as_deref().unwrap_or("no robot");
        match &self.measurements_name {
            Some(m) => format!("robot {robot}, measurements {m}"),
            None => format!("robot {robot}, no measurements"),
        }
    }
}

/// Paths of recently used files, newest first.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct RecentFiles {
    pub files: Vec<PathBuf>,
}

impl RecentFiles {
    /// Kept absolute, so the list still names the files when hexcal starts elsewhere; shown
    /// through `paths::from_start`.
    pub fn add(&mut self, path: &Path) {
        let p = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        self.files.retain(|f| f != &p);
        self.files.insert(0, p);
        self.files.truncate(10);
    }
}

/// The recovery file and what of the document it holds.
#[derive(Debug)]
pub struct Recovery {
    pub path: PathBuf,
    /// The document generation last written, so an unchanged document is not written again.
    written: Option<u64>,
}

impl Recovery {
    /// The folder for it: `$HEXCAL_RECOVERY_DIR`, else `$XDG_STATE_HOME/hexcal`, else
    /// `~/.local/state/hexcal`.
    pub fn default_dir() -> Option<PathBuf> {
        let var = |k: &str| {
            std::env::var_os(k)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        var("HEXCAL_RECOVERY_DIR")
            .or_else(|| var("XDG_STATE_HOME").map(|d| d.join("hexcal")))
            .or_else(|| var("HOME").map(|h| h.join(".local/state/hexcal")))
    }

    pub fn in_dir(dir: &Path) -> Self {
        Self {
            path: dir.join("recovery.hexcal.json"),
            written: None,
        }
    }

    /// The session left by a run that did not exit cleanly, if any.
    pub fn pending(&self) -> Option<Result<Session, WorkbenchError>> {
        let text = std::fs::read_to_string(&self.path).ok()?;
        Some(Session::parse(&text, &self.path))
    }

    /// Writes `session` if `generation` has not been written yet.
    pub fn save(&mut self, generation: u64, session: &Session) -> Result<bool, WorkbenchError> {
        if self.written == Some(generation) {
            return Ok(false);
        }
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| {
                io::FileError::new(dir, format!("cannot create the recovery folder: {e}"))
            })?;
        }
        let text = serde_json::to_string(session)
            .map_err(|e| io::FileError::new(&self.path, format!("cannot encode: {e}")))?;
        io::write_atomic(&self.path, text.as_bytes())?;
        self.written = Some(generation);
        Ok(true)
    }

    /// Removes the file (a clean exit, or the user discarded it).
    pub fn clear(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        self.written = None;
    }
}
