//! Everything a panel asks of the app, as one type: panels never block, open dialogs or
//! start threads themselves. File dialogs are one table, [`Dialog::spec`], of what each is
//! for (title, filter, open or save). A leaf module.

use std::path::PathBuf;

use crate::model::Pose;
use crate::render::camera::ViewPreset;

/// Which measurement set of the document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SetRole {
    /// The poses identification runs on.
    Calibration,
    /// Poses evaluated before and after calibration, never identified on.
    Validation,
}

impl SetRole {
    pub fn name(self) -> &'static str {
        match self {
            SetRole::Calibration => "calibration set",
            SetRole::Validation => "validation set",
        }
    }
}

/// What File → New starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewDocument {
    /// The demo robot, no data.
    DemoRobot,
    /// Nothing at all: open a robot next.
    Empty,
}

/// Something a panel, menu or shortcut asks the app to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    /// Ask for a file (or several) with a dialog, then act on it.
    Dialog(Dialog),
    /// Open a file by its kind (recent files, drag and drop).
    OpenPath(PathBuf),
    New(NewDocument),
    OpenDemo,
    Close(SetRole),
    Identify,
    /// "Choose from the data": compare the model parts by cross-validation, then identify.
    ChooseModel,
    CancelIdentify,
    /// Open the CMM features import wizard.
    ImportFeatures,
    /// Make the wizard's frames the calibration set and close it.
    UseImported,
    /// Close the wizard, leaving the loaded data alone.
    CloseImport,
    SaveScreenshot,
    /// Load the recovery file offered at start-up, or throw it away.
    RestoreRecovery,
    DiscardRecovery,
    /// Fit the camera to the whole scene, or to the measured frames and their arrows.
    Fit,
    FitMeasured,
    /// Turn the 3D view's camera to a standard direction.
    ViewPreset(ViewPreset),
    ResetJog,
    JogTo(Pose),
    /// Close the window (the app's on-exit work runs as for the window's own close).
    Quit,
}

/// The file dialogs, one per purpose.
#[derive(Debug, Clone, PartialEq)]
pub enum Dialog {
    OpenRobot,
    ImportMeasurements,
    ImportValidation,
    SaveCalibrated,
    ExportJson,
    /// Choose the targets, then where the legs go ([`Dialog::ExportLegsOut`]).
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
    /// A measurement of commanded targets for the Accuracy section.
    ImportAccuracy,
    /// The same targets measured earlier, to compare with.
    ImportAccuracyEarlier,
    ExportPlanTargets,
    ExportPlanLegs,
    WriteReport,
    ExportTable,
    /// The Measure tab's plan and probe set-up.
    MeasurePlan,
    OpenProbeSetup,
    ImportLinuxCnc,
    /// The folder a LinuxCNC deployment goes into.
    DeployLinuxCnc,
    /// Choose the targets, then where the poses go ([`Dialog::ExportPosesOut`]).
    ExportPosesTargets,
    ExportPosesOut(PathBuf),
}

/// Whether a dialog picks one file, several, or a file to write (with its default name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    Open,
    OpenMany,
    Save(&'static str),
    /// A folder to write into.
    Folder,
}

/// How a dialog looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DialogSpec {
    pub title: &'static str,
    pub filter: &'static str,
    pub extensions: &'static [&'static str],
    pub kind: DialogKind,
}

impl Dialog {
    /// Each dialog's title, filter, extensions and kind. Long because it is the one table of
    /// every file dialog, one arm a purpose; split, a purpose would be said in two places.
    pub fn spec(&self) -> DialogSpec {
        use DialogKind::{Open, OpenMany, Save};
        let (title, filter, extensions, kind): (_, _, &'static [&'static str], _) = match self {
            Dialog::OpenRobot => ("Open robot", "Robot file", &["toml"], Open),
            Dialog::ImportMeasurements => {
                ("Import measurements", "Measurement CSV", &["csv"], Open)
            }
            Dialog::ImportValidation => {
                ("Import validation set", "Measurement CSV", &["csv"], Open)
            }
            Dialog::SaveCalibrated => (
                "Save calibrated robot",
                "Robot file",
                &["toml"],
                Save("calibrated.toml"),
            ),
            Dialog::ExportJson => (
                "Export results JSON",
                "JSON",
                &["json"],
                Save("results.json"),
            ),
            Dialog::ExportLegsTargets => (
                "Targets CSV (pose,x,y,z,alpha,beta,gamma)",
                "Targets CSV",
                &["csv"],
                Open,
            ),
            Dialog::ExportLegsOut(_) => (
                "Write commanded legs",
                "Legs CSV",
                &["csv"],
                Save("legs.csv"),
            ),
            Dialog::SaveScreenshot => ("Save screenshot", "PNG", &["png"], Save("hexcal.png")),
            Dialog::SaveSession => (
                "Save session",
                "hexcal session",
                &["json"],
                Save("session.hexcal.json"),
            ),
            Dialog::OpenSession => ("Open session", "hexcal session", &["json"], Open),
            Dialog::AddFeatureFiles => (
                "Add CMM feature files",
                "CMM exports",
                &["csv", "dmo", "dms", "dmi", "txt", "qif"],
                OpenMany,
            ),
            Dialog::OpenLabelMap => ("Open label map", "Label map", &["toml"], Open),
            Dialog::SaveLabelMap => (
                "Save label map",
                "Label map",
                &["toml"],
                Save("labels.toml"),
            ),
            Dialog::OpenPlan => (
                "Choose plan (pose, l1..l6 or cmd_x..cmd_gamma)",
                "Plan CSV",
                &["csv"],
                Open,
            ),
            Dialog::SaveFramesCsv => (
                "Save measurement CSV",
                "Measurement CSV",
                &["csv"],
                Save("measurements.csv"),
            ),
            Dialog::ImportPoints => (
                "Import repeatability points (cycle,x,y,z[,pose])",
                "Points CSV",
                &["csv"],
                Open,
            ),
            Dialog::ImportAccuracy => (
                "Import a measurement of commanded targets (cmd_x … cmd_gamma)",
                "Measurement CSV",
                &["csv"],
                Open,
            ),
            Dialog::ImportAccuracyEarlier => (
                "Import an earlier measurement of the same targets (before deploying)",
                "Measurement CSV",
                &["csv"],
                Open,
            ),
            Dialog::ExportPlanTargets => (
                "Export planned targets",
                "Targets CSV",
                &["csv"],
                Save("plan-targets.csv"),
            ),
            Dialog::ExportPlanLegs => (
                "Export planned commanded legs",
                "Legs CSV",
                &["csv"],
                Save("plan-legs.csv"),
            ),
            Dialog::WriteReport => (
                "Write report",
                "HTML",
                &["html"],
                Save("hexcal-report.html"),
            ),
            Dialog::ExportTable => (
                "Export correction table",
                "CSV",
                &["csv"],
                Save("correction-table.csv"),
            ),
            Dialog::MeasurePlan => (
                "Plan to measure (pose, l1..l6 or cmd_x..cmd_gamma)",
                "Plan CSV",
                &["csv"],
                Open,
            ),
            Dialog::OpenProbeSetup => ("Open probe set-up", "Probe set-up", &["toml"], Open),
            Dialog::ImportLinuxCnc => (
                "Import LinuxCNC config (its INI file)",
                "LinuxCNC INI",
                &["ini"],
                Open,
            ),
            Dialog::DeployLinuxCnc => (
                "Deploy to LinuxCNC: the folder to write into",
                "Folder",
                &[],
                DialogKind::Folder,
            ),
            Dialog::ExportPosesTargets => (
                "Targets CSV (pose,x,y,z,alpha,beta,gamma)",
                "Targets CSV",
                &["csv"],
                Open,
            ),
            Dialog::ExportPosesOut(_) => (
                "Write poses to command",
                "Targets CSV",
                &["csv"],
                Save("compensated-poses.csv"),
            ),
        };
        DialogSpec {
            title,
            filter,
            extensions,
            kind,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_save_dialog_proposes_a_name_with_its_extension() {
        let all = [
            Dialog::SaveCalibrated,
            Dialog::ExportJson,
            Dialog::ExportLegsOut(PathBuf::new()),
            Dialog::ExportPosesOut(PathBuf::new()),
            Dialog::SaveScreenshot,
            Dialog::SaveSession,
            Dialog::SaveLabelMap,
            Dialog::SaveFramesCsv,
            Dialog::ExportPlanTargets,
            Dialog::ExportPlanLegs,
            Dialog::WriteReport,
            Dialog::ExportTable,
        ];
        for d in all {
            let s = d.spec();
            let DialogKind::Save(name) = s.kind else {
                panic!("{d:?} is not a save dialog");
            };
            assert!(
                s.extensions
                    .iter()
                    .any(|e| name.ends_with(&format!(".{e}"))),
                "{d:?}: {name} against {:?}",
                s.extensions
            );
        }
    }
}
