//! The side panel's tabs, drawn from one table ([`tabs`]) of each tab's name and its view,
//! in the manner of egui's demo app: a tab is a [`View`], drawn with what any tab may use
//! ([`TabContext`]), and each hands its own part of the state to its module's panel. A new
//! tab is a row of the table and a [`super::Tab`] variant (which the saved state names).

use std::path::PathBuf;

use eframe::egui;

use super::super::command::Command;
use super::super::request::Request;
use super::super::state::Workbench;
use super::{Tab, analysis, data, identify, jog, measure};

/// What a tab's view may use while it is drawn.
pub struct TabContext<'a> {
    pub wb: &'a mut Workbench,
    /// The recently opened files, newest first.
    pub recent: &'a [PathBuf],
    /// What the view asks of the app, carried out once the frame is drawn.
    pub requests: &'a mut Vec<Request>,
}

/// A tab's contents (egui's demo `View`).
pub trait View {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>);
}

/// A row of the table: which tab, its name on the tab bar, its view.
pub struct TabEntry {
    pub tab: Tab,
    pub name: &'static str,
    pub view: Box<dyn View>,
}

/// The tabs, in their order on the tab bar.
pub fn tabs() -> Vec<TabEntry> {
    let entry = |tab, name, view: Box<dyn View>| TabEntry { tab, name, view };
    vec![
        entry(Tab::Jog, "Jog", Box::new(JogTab)),
        entry(Tab::Data, "Data", Box::new(DataTab)),
        entry(Tab::Identify, "Identify", Box::new(IdentifyTab)),
        entry(Tab::Analysis, "Analysis", Box::new(AnalysisTab)),
        entry(Tab::Measure, "Measure", Box::new(MeasureTab)),
    ]
}

/// The jog state and the two models.
struct JogTab;

impl View for JogTab {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>) {
        let wb = &mut *cx.wb;
        jog::jog(ui, &mut wb.jog, wb.doc.robot(), wb.doc.calibrated());
    }
}

/// The document's robot and sets, the exports and the recent files.
struct DataTab;

impl View for DataTab {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>) {
        data::data(ui, cx.wb, cx.recent, cx.requests);
    }
}

struct IdentifyTab;

impl View for IdentifyTab {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>) {
        identify::identify(ui, cx.wb, cx.requests);
    }
}

/// The analyses of the loaded robot, at the jogged pose.
struct AnalysisTab;

impl View for AnalysisTab {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>) {
        let wb = &mut *cx.wb;
        let Some(robot) = wb.doc.robot() else {
            ui.label(format!(
                "Open a robot to analyse it ({}).",
                Command::OpenRobot.menu_path()
            ));
            return;
        };
        analysis::panel(ui, &mut wb.analysis, robot, &wb.jog.pose, cx.requests);
    }
}

struct MeasureTab;

impl View for MeasureTab {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut TabContext<'_>) {
        measure::panel(ui, cx.wb, cx.requests);
    }
}
