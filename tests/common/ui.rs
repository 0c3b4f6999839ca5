//! The workbench window driven through egui_kittest, headless and without a GPU: the
//! harness, keys, files dropped on the window, the error notifications, and waiting for the
//! background identification.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use eframe::egui::{self, Modifiers, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::{By, Queryable};
use hexcal::ui::LaunchOptions;
use hexcal::ui::app::HexcalApp;

pub type H = Harness<'static, HexcalApp>;

/// Ctrl on Linux, where the harness runs (`Modifiers::COMMAND` plus the physical key).
pub const CTRL: Modifiers = Modifiers {
    alt: false,
    ctrl: true,
    shift: false,
    mac_cmd: false,
    command: true,
};

/// The app with the built-in demo (the SSPM robot and its 13 simulated poses).
pub fn demo_app() -> HexcalApp {
    HexcalApp::from_launch(LaunchOptions::default(), false)
}

/// The whole window at its default size.
///
/// The accessibility check is off here so that the functional tests do not depend on it;
/// the tests of accessible names run it on their own.
pub fn harness(app: HexcalApp) -> H {
    Harness::builder()
        .with_size(egui::vec2(1440.0, 900.0))
        .with_accessibility_check(false)
        .build_ui_state(|ui, app: &mut HexcalApp| app.ui_contents(ui), app)
}

/// Clicks the widget labelled `label`, and lets the frame run.
pub fn click(h: &mut H, label: &str) {
    h.get_by_label(label).click();
    h.run();
}

/// Clicks the side panel's tab button `name` (not the menu of the same name).
pub fn click_tab(h: &mut H, name: &str) {
    h.get(
        By::new()
            .role(Role::Button)
            .label(name)
            .predicate(|n| n.parent().is_none_or(|p| p.role() != Role::Menu)),
    )
    .click();
    h.run();
}

/// A file dropped on the window: what eframe hands the app for drag and drop.
#[derive(Debug)]
pub struct Dropped(pub PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// Drops the file at `path` on the window.
pub fn drop_file(h: &mut H, path: &Path) {
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.to_path_buf())));
    h.run();
}

/// The texts of the notifications `keep` takes, oldest first.
fn note_texts(
    h: &H,
    keep: impl Fn(&hexcal::ui::state::workbench::Notification) -> bool,
) -> Vec<String> {
    h.state()
        .wb
        .notes
        .items
        .iter()
        .filter(|n| keep(n))
        .map(|n| n.text.clone())
        .collect()
}

/// The texts of every notification, oldest first.
pub fn notes(h: &H) -> Vec<String> {
    note_texts(h, |_| true)
}

/// The texts of the error notifications.
pub fn error_texts(h: &H) -> Vec<String> {
    note_texts(h, |n| n.error)
}

/// The texts of the warning notifications (data kept aside, undetermined parameters).
pub fn warning_texts(h: &H) -> Vec<String> {
    note_texts(h, |n| n.warning)
}

/// Steps the harness until identification has finished (no job running and a result), and
/// the model comparison a plain run may start behind it, failing at once when none is
/// running and no result is there, and after a timeout.
pub fn wait_for_result(h: &mut H) {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let wb = &h.state().wb;
        if wb.job.is_none() && wb.doc.result.is_some() && wb.model_check.is_none() {
            break;
        }
        if wb.job.is_none() && wb.doc.result.is_none() {
            let notes: Vec<_> = wb.notes.items.iter().map(|n| &n.text).collect();
            panic!("no identification is running and no result arrived; notifications: {notes:?}");
        }
        assert!(
            Instant::now() < deadline,
            "identification did not finish within 20 s"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.run();
}

/// What choosing `path` in `dialog` does, without the dialog.
pub fn choose(h: &mut H, dialog: hexcal::ui::request::Dialog, path: &Path) {
    h.state_mut().dialog_chosen(dialog, &[path.to_path_buf()]);
    h.run();
}
