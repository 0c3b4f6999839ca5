//! The Analysis tab: the paper's Sec. 4 for the loaded robot. Repeatability (ISO 9283) of an
//! imported points file (drawn in 3D as a magnified cloud around its barycentre); pose
//! accuracy (ISO 9283) of a measurement of commanded targets, before and after; the legs'
//! clearance at the jog pose (per-leg backlash and joint clearance, worst cases, the 64
//! corners, leg angles, a Monte Carlo draw); worst-case maps over a slice of the workspace
//! as a heat map with the jog pose marked (click to jog there); and calibration pose
//! planning (the planned poses drawn as ghost platforms). A view over
//! [`AnalysisState`]; its long work runs as jobs, one section a file.

mod accuracy;
mod clearance;
mod map;
mod plan;
mod repeatability;
mod widgets;

use eframe::egui;

use crate::model::{Pose, Robot};

use super::super::request::Request;
use super::super::state::analysis::AnalysisState;

/// The Analysis tab.
pub fn panel(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    requests: &mut Vec<Request>,
) {
    let ctx = ui.ctx().clone();
    let wake = move || ctx.request_repaint();
    egui::CollapsingHeader::new("Repeatability (ISO 9283)")
        .default_open(true)
        .show(ui, |ui| repeatability::section(ui, a, requests));
    egui::CollapsingHeader::new("Accuracy (ISO 9283)")
        .default_open(true)
        .show(ui, |ui| accuracy::section(ui, a, requests));
    egui::CollapsingHeader::new("Clearance at the jog pose")
        .default_open(true)
        .show(ui, |ui| clearance::section(ui, a, robot, jog, wake.clone()));
    egui::CollapsingHeader::new("Worst-case map")
        .default_open(true)
        .show(ui, |ui| {
            if let Some(p) = map::section(ui, a, robot, jog, wake.clone()) {
                requests.push(Request::JogTo(p));
            }
        });
    egui::CollapsingHeader::new("Calibration plan")
        .default_open(true)
        .show(ui, |ui| plan::section(ui, a, robot, requests, wake));
}
