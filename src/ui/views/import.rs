//! The import wizard's side panel: files, roles, plan, frames and checks, each step a
//! section, over [`ImportWizard`]. Its 3D preview is `viewport::show_preview`.

use eframe::egui;

use crate::cmm::{Geometry, Role};
use crate::io::Commanded;
use crate::present::analyses::check_figure;

use super::super::colors::{GOOD, WARN};
use super::super::request::{Dialog, Request};
use super::super::state::import::ImportWizard;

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
            ui.label(egui::RichText::new("done").color(GOOD));
        }
    });
}

/// The wizard in the side panel: what it gives and whether it is ready, then its four
/// steps in order, each ticked when done.
pub fn panel(ui: &mut egui::Ui, w: &mut ImportWizard, requests: &mut Vec<Request>) {
    header(ui, w, requests);
    ui.separator();
    files_step(ui, w, requests);
    ui.separator();
    roles_step(ui, w, requests);
    ui.separator();
    plan_step(ui, w, requests);
    ui.separator();
    frames_step(ui, w);
}

/// The title, Cancel, and what the wizard gives (Use as measurements, Save) or why not yet.
fn header(ui: &mut egui::Ui, w: &ImportWizard, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        ui.heading("Import CMM features");
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            if ui
                .button("Cancel")
                .on_hover_text("Close the wizard; the loaded measurements stay as they are")
                .clicked()
            {
                requests.push(Request::CloseImport);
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
            Err(e) => r.on_disabled_hover_text(e.to_string()),
            Ok(_) => r,
        };
        if r.clicked() {
            requests.push(Request::UseImported);
        }
        if ui
            .add_enabled(csv.is_ok(), egui::Button::new("Save measurement CSV…"))
            .on_hover_text(
                "Write the frames as a measurement CSV (what hexcal frames --out writes)",
            )
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::SaveFramesCsv));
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
}

/// 1. The feature files read, their formats and counts.
fn files_step(ui: &mut egui::Ui, w: &mut ImportWizard, requests: &mut Vec<Request>) {
    // 1. Files.
    heading(ui, 1, "Feature files", !w.files.is_empty());
    ui.horizontal(|ui| {
        if ui
            .button("Add files…")
            .on_hover_text("Features CSV, DMIS output (.dmo, .dms), CALYPSO tables (_chr.txt) or QIF results (.qif); several at once")
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::AddFeatureFiles));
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
                    ui.label(f.format.name());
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
}

/// 2. The label map: each role's pattern and how many features it matches.
fn roles_step(ui: &mut egui::Ui, w: &mut ImportWizard, requests: &mut Vec<Request>) {
    // 2. Roles.
    let counts = w.counts.clone();
    let unmatched = w.unmatched;
    let roles_done = !w.features.is_empty() && counts.iter().all(|(_, n)| *n > 0);
    heading(ui, 2, "Roles of the labels", roles_done);
    ui.horizontal_wrapped(|ui| {
        if ui.button("Open map…").on_hover_text("A label map (TOML): role = \"pattern\"").clicked() {
            requests.push(Request::Dialog(Dialog::OpenLabelMap));
        }
        if ui.button("Save map…").on_hover_text("Save these patterns as a label map for hexcal frames --labels").clicked() {
            requests.push(Request::Dialog(Dialog::SaveLabelMap));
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
}

/// 3. The plan: what was commanded at each pose.
fn plan_step(ui: &mut egui::Ui, w: &ImportWizard, requests: &mut Vec<Request>) {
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
            requests.push(Request::Dialog(Dialog::OpenPlan));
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
        ui.colored_label(WARN, e.to_string());
    }
}

/// 4. The frames built and their checks.
fn frames_step(ui: &mut egui::Ui, w: &mut ImportWizard) {
    let ok = matches!(&w.preview, Some(Ok(_)));
    heading(ui, 4, "Frames and checks", ok);
    match &w.preview {
        None => {
            ui.label("add a features file");
        }
        Some(Err(e)) => {
            ui.colored_label(WARN, e.to_string());
        }
        Some(Ok(_)) => checks_table(ui, w),
    }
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
        "{n} poses · base {} (rms {:.1} µm) over {} points{}",
        base.plane.describe(),
        base.plane.flatness_rms_mm * 1e3,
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
                    // The digits of `hexcal frames`' table.
                    for mm in [
                        c.platform_flatness_max_mm,
                        c.platform_center_offset_mm,
                        c.platform_marker_offset_mm,
                        c.marker_distance_deviation_mm,
                    ] {
                        ui.label(check_figure(mm).text());
                    }
                    ui.label(c.base_drift_mm.map_or_else(|| "–".into(), |d| check_figure(d).text()));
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
