//! The Data tab: the document's robot and measurement sets with where each came from and
//! whether it fits the robot, the exports, recent files and the pose table (virtualised:
//! only the rows on screen are laid out, so 100,000 poses cost what 20 do).

use eframe::egui;

use super::super::colors::{CAUTION, OUTLIER, WARN};
use super::super::command::Command;
use super::super::format::position;
use super::super::request::{Request, SetRole};
use super::super::state::{DataSet, Workbench};

pub fn data(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    recent: &[std::path::PathBuf],
    requests: &mut Vec<Request>,
) {
    ui.label(egui::RichText::new("Robot").strong());
    match &wb.doc.robot {
        Some(r) => ui.label(format!("'{}' from {}", r.robot().name, r.source)),
        None => ui.colored_label(CAUTION, "none: open the robot your poses were measured on"),
    };
    ui.horizontal(|ui| {
        for c in [Command::OpenRobot, Command::NewDemoRobot, Command::OpenDemo] {
            if c.ui(ui).clicked() {
                requests.push(c.request());
            }
        }
    });
    ui.separator();
    ui.label(egui::RichText::new("Measurements").strong());
    set_row(
        ui,
        wb.doc.calibration.as_ref(),
        SetRole::Calibration,
        requests,
    );
    ui.horizontal(|ui| {
        for c in [Command::ImportMeasurements, Command::ImportFeatures] {
            if c.ui(ui).clicked() {
                requests.push(c.request());
            }
        }
    });
    set_row(
        ui,
        wb.doc.validation.as_ref(),
        SetRole::Validation,
        requests,
    );
    if Command::ImportValidation.ui(ui).clicked() {
        requests.push(Command::ImportValidation.request());
    }
    ui.small("or drop a .toml robot or .csv measurement file on the window");
    ui.separator();
    ui.label(egui::RichText::new("Export").strong());
    let has = wb.doc.result.is_some();
    ui.add_enabled_ui(has, |ui| {
        for c in [
            Command::SaveCalibrated,
            Command::ExportTable,
            Command::ExportJson,
        ] {
            if c.ui(ui)
                .on_disabled_hover_text("Run identification first")
                .clicked()
            {
                requests.push(c.request());
            }
        }
    });
    for c in [
        Command::WriteReport,
        Command::ExportLegs,
        Command::SaveScreenshot,
    ] {
        if c.ui(ui).clicked() {
            requests.push(c.request());
        }
    }
    ui.horizontal(|ui| {
        for c in [Command::SaveSession, Command::OpenSession] {
            if c.ui(ui).clicked() {
                requests.push(c.request());
            }
        }
    });
    if !recent.is_empty() {
        ui.separator();
        ui.label(egui::RichText::new("Recent files").strong());
        for p in recent {
            let name = p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            if ui
                .link(name)
                .on_hover_text(crate::ui::state::paths::from_start(p).display().to_string())
                .clicked()
            {
                requests.push(Request::OpenPath(p.clone()));
            }
        }
    }
    ui.separator();
    pose_table(ui, wb);
}

/// One measurement set: its size and source, its warnings, why it does not fit, Close.
fn set_row(ui: &mut egui::Ui, set: Option<&DataSet>, role: SetRole, requests: &mut Vec<Request>) {
    let label = match role {
        SetRole::Calibration => "calibration",
        SetRole::Validation => "validation",
    };
    let Some(set) = set else {
        ui.label(format!("{label}: none"));
        return;
    };
    ui.horizontal_wrapped(|ui| {
        match set.fitted() {
            Some(f) => ui.label(format!(
                "{label}: {} poses from {}",
                f.data.len(),
                set.source
            )),
            None => ui.colored_label(
                WARN,
                format!("{label}: {} (does not fit this robot)", set.source),
            ),
        };
        let close = Command::Close(role);
        let button = egui::Button::new(close.spec().button).small();
        if close.with_hover(ui.add(button)).clicked() {
            requests.push(close.request());
        }
    });
    if let Some(why) = set.misfit() {
        ui.colored_label(WARN, why);
        ui.small("Kept aside: it is checked again when the robot changes.");
    }
    if let Some(f) = set.fitted() {
        for w in f.warnings.iter().take(3) {
            ui.colored_label(CAUTION, w);
        }
        if f.warnings.len() > 3 {
            ui.colored_label(
                CAUTION,
                format!("… and {} more warnings", f.warnings.len() - 3),
            );
        }
    }
}

/// The measured poses with their errors; clicking a row selects the pose.
fn pose_table(ui: &mut egui::Ui, wb: &mut Workbench) {
    let Some(f) = wb.doc.calibration_fitted() else {
        return;
    };
    ui.label(egui::RichText::new(format!("Poses ({})", f.data.len())).strong());
    let run = wb.doc.result.as_ref();
    let after = run.map(|r| &r.calibration.after);
    // Once identified, "before" is the run's: with frames or a tool, the instruments
    // registered to the nominal model.
    let before = run.map_or(&f.before, |r| &r.calibration.before);
    let outlier = |id: &crate::measurement::PoseId| {
        run.is_some_and(|r| r.identification.outliers.iter().any(|o| o.id == *id))
    };
    wb.shown.refresh(&wb.doc);
    let scale = wb.shown.error_scale(&wb.doc);
    let mut clicked = None;
    let row_h = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
    let widths = [90.0, 100.0, 100.0];
    ui.horizontal(|ui| {
        let before = format!("before ({})", scale.position.symbol);
        let after = format!("after ({})", scale.position.symbol);
        for (h, w) in ["pose", &before, &after].iter().zip(widths) {
            ui.add_sized(
                [w, row_h],
                egui::Label::new(egui::RichText::new(*h).strong()),
            );
        }
    });
    egui::ScrollArea::vertical()
        .id_salt("poses")
        .max_height(220.0)
        .auto_shrink([false, true])
        .show_rows(ui, row_h, before.len(), |ui, rows| {
            for j in rows {
                let e = &before[j];
                ui.horizontal(|ui| {
                    let selected = wb.view.selected == Some(j);
                    let label = if outlier(&e.id) {
                        egui::RichText::new(format!("{} !", e.id)).color(OUTLIER)
                    } else {
                        egui::RichText::new(e.id.to_string())
                    };
                    if ui
                        .add_sized(
                            [widths[0], row_h],
                            egui::Button::selectable(selected, label),
                        )
                        .on_hover_text(if outlier(&e.id) {
                            "an outlier: its residual is beyond 3σ of the noise model"
                        } else {
                            "select this pose"
                        })
                        .clicked()
                    {
                        clicked = Some(j);
                    }
                    ui.add_sized(
                        [widths[1], row_h],
                        egui::Label::new(
                            egui::RichText::new(position(&scale, e.position_mm)).monospace(),
                        ),
                    );
                    let a = after
                        .and_then(|a| a.get(j))
                        .map_or_else(|| "–".to_string(), |a| position(&scale, a.position_mm));
                    ui.add_sized(
                        [widths[2], row_h],
                        egui::Label::new(egui::RichText::new(a).monospace()),
                    );
                });
            }
        });
    if let Some(j) = clicked {
        wb.select_pose(Some(j));
    }
    selected_pose(ui, wb);
}

fn selected_pose(ui: &mut egui::Ui, wb: &Workbench) {
    let (Some(j), Some(f)) = (wb.view.selected, wb.doc.calibration_fitted()) else {
        return;
    };
    let Some(meas) = f.data.get(j) else { return };
    ui.separator();
    ui.label(egui::RichText::new(format!("Pose {}", meas.id)).strong());
    let legs: Vec<String> = meas
        .commanded_legs
        .iter()
        .map(|l| format!("{l:.4}"))
        .collect();
    ui.label(format!("commanded legs (mm): {}", legs.join(", ")));
    ui.label(format!("measured: {}", meas.measured.describe(4)));
    let scale = wb.shown.error_scale(&wb.doc);
    for line in wb.doc.pose_error_lines(j, &scale) {
        ui.label(line);
    }
}
