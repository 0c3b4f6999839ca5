//! The window's commands, in the manner of rerun's `UICommand`: one enum, and one table of
//! each command's text, hover hint and keyboard shortcut ([`Command::spec`]) with the menus
//! it sits in ([`MENUS`]). The menu bar, the shortcut handler, the buttons that stand for a
//! command and the hints that name one ("File > Open robot… (Ctrl+O)") are all made from
//! it, so a wording or a key changes here alone. Each command is a [`Request`]; of the
//! window this module uses only `request`.

use eframe::egui::{self, Key, KeyboardShortcut, Modifiers};

use crate::render::camera::ViewPreset;

use super::request::{Dialog, NewDocument, Request, SetRole};

/// Everything the menus offer, and what a shortcut or a panel's button may do the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// A new document with the demo robot and no data.
    NewDemoRobot,
    /// A new document with nothing in it.
    NewEmpty,
    OpenDemo,
    OpenRobot,
    ImportMeasurements,
    ImportValidation,
    /// Open the CMM features import wizard.
    ImportFeatures,
    Close(SetRole),
    SaveCalibrated,
    ExportTable,
    ExportJson,
    WriteReport,
    /// Commanded legs for a targets CSV (two dialogs: the targets, then the output).
    ExportLegs,
    /// A robot from a LinuxCNC genhexkins config.
    ImportLinuxCnc,
    /// The calibration as LinuxCNC's genhexkins takes it, into a folder.
    DeployLinuxCnc,
    /// Poses to command to a controller that takes poses (two dialogs, as ExportLegs).
    ExportPoses,
    OpenSession,
    SaveSession,
    SaveScreenshot,
    Quit,
    Fit,
    FitMeasured,
    View(ViewPreset),
    ResetJog,
    Identify,
    CancelIdentify,
}

/// What a command is called and how it is reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandSpec {
    /// Its name in the menus.
    pub text: &'static str,
    /// Its name on a panel's button, shorter where the panel says the rest.
    pub button: &'static str,
    /// What it does, beyond its name; shown on hover.
    pub hint: Option<&'static str>,
    pub shortcut: Option<KeyboardShortcut>,
}

const fn key(modifiers: Modifiers, key: Key) -> Option<KeyboardShortcut> {
    Some(KeyboardShortcut::new(modifiers, key))
}

// `Modifiers`' `|` is not const.
const COMMAND_SHIFT: Modifiers = Modifiers {
    alt: false,
    ctrl: false,
    shift: true,
    mac_cmd: false,
    command: true,
};

/// One entry of a menu.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MenuItem {
    Do(Command),
    Separator,
    /// The recently opened files (a submenu after a separator, when there are any).
    RecentFiles,
    /// The 3D view's anti-aliasing, a setting of the app's.
    AntiAliasing,
}

use MenuItem::{Do, Separator};

/// The menu bar: each menu's name and entries, in order.
pub const MENUS: &[(&str, &[MenuItem])] = &[
    (
        "File",
        &[
            Do(Command::NewDemoRobot),
            Do(Command::NewEmpty),
            Do(Command::OpenDemo),
            Separator,
            Do(Command::OpenRobot),
            Do(Command::ImportMeasurements),
            Do(Command::ImportValidation),
            Do(Command::ImportFeatures),
            Do(Command::ImportLinuxCnc),
            Do(Command::Close(SetRole::Calibration)),
            Do(Command::Close(SetRole::Validation)),
            Separator,
            Do(Command::SaveCalibrated),
            Do(Command::ExportTable),
            Do(Command::ExportJson),
            Do(Command::WriteReport),
            Do(Command::ExportLegs),
            Do(Command::ExportPoses),
            Do(Command::DeployLinuxCnc),
            Separator,
            Do(Command::OpenSession),
            Do(Command::SaveSession),
            Do(Command::SaveScreenshot),
            MenuItem::RecentFiles,
            Separator,
            Do(Command::Quit),
        ],
    ),
    (
        "View",
        &[
            Do(Command::Fit),
            Do(Command::FitMeasured),
            Do(Command::View(ViewPreset::Iso)),
            Do(Command::View(ViewPreset::Top)),
            Do(Command::View(ViewPreset::Front)),
            Do(Command::View(ViewPreset::Side)),
            Do(Command::ResetJog),
            MenuItem::AntiAliasing,
        ],
    ),
    (
        "Identify",
        &[Do(Command::Identify), Do(Command::CancelIdentify)],
    ),
];

impl Command {
    /// Every command, for the shortcut handler (and the tests of the table).
    pub const ALL: [Command; 30] = [
        Command::NewDemoRobot,
        Command::NewEmpty,
        Command::OpenDemo,
        Command::OpenRobot,
        Command::ImportMeasurements,
        Command::ImportValidation,
        Command::ImportFeatures,
        Command::Close(SetRole::Calibration),
        Command::Close(SetRole::Validation),
        Command::SaveCalibrated,
        Command::ExportTable,
        Command::ExportJson,
        Command::WriteReport,
        Command::ExportLegs,
        Command::ImportLinuxCnc,
        Command::DeployLinuxCnc,
        Command::ExportPoses,
        Command::OpenSession,
        Command::SaveSession,
        Command::SaveScreenshot,
        Command::Quit,
        Command::Fit,
        Command::FitMeasured,
        Command::View(ViewPreset::Iso),
        Command::View(ViewPreset::Top),
        Command::View(ViewPreset::Front),
        Command::View(ViewPreset::Side),
        Command::ResetJog,
        Command::Identify,
        Command::CancelIdentify,
    ];

    /// The table: name in the menus, name on a button, hint and shortcut. Long because it
    /// is the one table of every command (rerun's `UICommand`), one arm a command, so that a
    /// new command is one arm here; split, its rows would be said in two places.
    pub fn spec(self) -> CommandSpec {
        let (text, button, hint, shortcut) = match self {
            Command::NewDemoRobot => (
                "New (demo robot, no data)",
                "New",
                Some("A new document with the demo robot and no data"),
                key(Modifiers::COMMAND, Key::N),
            ),
            Command::NewEmpty => ("New (no robot)", "New (no robot)", None, None),
            Command::OpenDemo => (
                "Open demo",
                "Open demo",
                Some("The demo robot with its 13 calibration and 20 validation poses"),
                None,
            ),
            Command::OpenRobot => (
                "Open robot…",
                "Open robot…",
                None,
                key(Modifiers::COMMAND, Key::O),
            ),
            Command::ImportMeasurements => (
                "Import measurements…",
                "Import measurements…",
                None,
                key(Modifiers::COMMAND, Key::I),
            ),
            Command::ImportValidation => (
                "Import validation set…",
                "Import validation set…",
                Some("Poses evaluated before and after calibration but not used to identify"),
                None,
            ),
            Command::ImportFeatures => (
                "Import CMM features…",
                "Import CMM features…",
                Some(
                    "Build the frames from probed features (DMIS, QIF, CALYPSO, features CSV) and a plan",
                ),
                None,
            ),
            Command::Close(SetRole::Calibration) => (
                "Close calibration set",
                "Close",
                Some("Close the calibration set"),
                None,
            ),
            Command::Close(SetRole::Validation) => (
                "Close validation set",
                "Close",
                Some("Close the validation set"),
                None,
            ),
            Command::SaveCalibrated => (
                "Save calibrated robot…",
                "Save calibrated robot…",
                None,
                key(COMMAND_SHIFT, Key::R),
            ),
            Command::ExportTable => (
                "Export correction table…",
                "Export correction table…",
                Some(
                    "Commanded legs of the calibrated model over home ±15 mm (5 mm grid), for controllers without the model",
                ),
                None,
            ),
            Command::ExportJson => ("Export results JSON…", "Export results JSON…", None, None),
            Command::WriteReport => (
                "Write report…",
                "Write report…",
                Some(
                    "A self-contained HTML report: errors, parameters, and the Analysis tab's results",
                ),
                key(COMMAND_SHIFT, Key::P),
            ),
            Command::ExportLegs => (
                "Export legs for targets…",
                "Export legs for targets…",
                Some(
                    "Pick a targets CSV, then where to write the commanded legs (calibrated model if identified)",
                ),
                None,
            ),
            Command::ImportLinuxCnc => (
                "Import LinuxCNC config…",
                "Import LinuxCNC config…",
                Some(
                    "A robot from a LinuxCNC genhexkins config: its INI and the HAL files it names",
                ),
                None,
            ),
            Command::DeployLinuxCnc => (
                "Deploy to LinuxCNC…",
                "Deploy to LinuxCNC…",
                Some(
                    "Into a folder: the calibrated joints as genhexkins setp lines, the INI keys and a compensation table per joint (and a copy of the imported config)",
                ),
                None,
            ),
            Command::ExportPoses => (
                "Export compensated poses…",
                "Export compensated poses…",
                Some(
                    "Pick a targets CSV, then where to write the poses to command to a controller that runs the nominal robot's kinematics",
                ),
                None,
            ),
            Command::OpenSession => ("Open session…", "Open session…", None, None),
            Command::SaveSession => (
                "Save session…",
                "Save session…",
                None,
                key(Modifiers::COMMAND, Key::S),
            ),
            Command::SaveScreenshot => (
                "Save screenshot…",
                "Save screenshot…",
                None,
                key(COMMAND_SHIFT, Key::S),
            ),
            Command::Quit => ("Quit", "Quit", None, None),
            Command::Fit => (
                "Fit to scene",
                "Fit",
                Some("Fit the view to the scene"),
                key(Modifiers::NONE, Key::F),
            ),
            Command::FitMeasured => (
                "Fit to measured frames",
                "Fit measured",
                Some("Fit the view to the measured frames and their arrows"),
                key(Modifiers::NONE, Key::M),
            ),
            Command::View(ViewPreset::Iso) => ("Iso", "Iso", Some("Isometric view"), None),
            Command::View(ViewPreset::Top) => ("Top", "Top", Some("Look down the z axis"), None),
            Command::View(ViewPreset::Front) => ("Front", "Front", Some("Look along +y"), None),
            Command::View(ViewPreset::Side) => ("Side", "Side", Some("Look along −x"), None),
            Command::ResetJog => (
                "Reset jog to home",
                "Reset jog to home",
                None,
                key(Modifiers::NONE, Key::Home),
            ),
            Command::Identify => (
                "Run identification",
                "Identify",
                None,
                key(Modifiers::COMMAND, Key::R),
            ),
            Command::CancelIdentify => ("Cancel", "Cancel", None, None),
        };
        CommandSpec {
            text,
            button,
            hint,
            shortcut,
        }
    }

    /// What the app is asked to do.
    pub fn request(self) -> Request {
        match self {
            Command::NewDemoRobot => Request::New(NewDocument::DemoRobot),
            Command::NewEmpty => Request::New(NewDocument::Empty),
            Command::OpenDemo => Request::OpenDemo,
            Command::OpenRobot => Request::Dialog(Dialog::OpenRobot),
            Command::ImportMeasurements => Request::Dialog(Dialog::ImportMeasurements),
            Command::ImportValidation => Request::Dialog(Dialog::ImportValidation),
            Command::ImportFeatures => Request::ImportFeatures,
            Command::Close(role) => Request::Close(role),
            Command::SaveCalibrated => Request::Dialog(Dialog::SaveCalibrated),
            Command::ExportTable => Request::Dialog(Dialog::ExportTable),
            Command::ExportJson => Request::Dialog(Dialog::ExportJson),
            Command::WriteReport => Request::Dialog(Dialog::WriteReport),
            Command::ExportLegs => Request::Dialog(Dialog::ExportLegsTargets),
            Command::ImportLinuxCnc => Request::Dialog(Dialog::ImportLinuxCnc),
            Command::DeployLinuxCnc => Request::Dialog(Dialog::DeployLinuxCnc),
            Command::ExportPoses => Request::Dialog(Dialog::ExportPosesTargets),
            Command::OpenSession => Request::Dialog(Dialog::OpenSession),
            Command::SaveSession => Request::Dialog(Dialog::SaveSession),
            Command::SaveScreenshot => Request::SaveScreenshot,
            Command::Quit => Request::Quit,
            Command::Fit => Request::Fit,
            Command::FitMeasured => Request::FitMeasured,
            Command::View(preset) => Request::ViewPreset(preset),
            Command::ResetJog => Request::ResetJog,
            Command::Identify => Request::Identify,
            Command::CancelIdentify => Request::CancelIdentify,
        }
    }

    /// The shortcut as this platform writes it ("Ctrl+R", "⌘R").
    pub fn shortcut_text(self, ctx: &egui::Context) -> Option<String> {
        self.spec().shortcut.map(|s| ctx.format_shortcut(&s))
    }

    /// On hover: the hint, or the name when there is only a shortcut to tell, and the
    /// shortcut in brackets.
    pub fn hover(self, ctx: &egui::Context) -> Option<String> {
        let spec = self.spec();
        match (spec.hint, self.shortcut_text(ctx)) {
            (Some(hint), Some(s)) => Some(format!("{hint} ({s})")),
            (Some(hint), None) => Some(hint.to_string()),
            (None, Some(s)) => Some(format!("{} ({s})", spec.text)),
            (None, None) => None,
        }
    }

    /// The menu it is in.
    pub fn menu(self) -> Option<&'static str> {
        MENUS
            .iter()
            .find(|(_, items)| items.contains(&Do(self)))
            .map(|(name, _)| *name)
    }

    /// Where the menus have it: "File > Open robot…".
    pub fn menu_path(self) -> String {
        match self.menu() {
            Some(menu) => format!("{menu} > {}", self.spec().text),
            None => self.spec().text.to_string(),
        }
    }

    /// Its menu path and shortcut, for a hint that sends the user there: "File > Open
    /// robot… (Ctrl+O)".
    pub fn named(self, ctx: &egui::Context) -> String {
        with_shortcut(self.menu_path(), self.shortcut_text(ctx))
    }

    /// Its button's name and shortcut: "Identify (Ctrl+R)".
    pub fn button_named(self, ctx: &egui::Context) -> String {
        with_shortcut(self.spec().button.to_string(), self.shortcut_text(ctx))
    }

    /// The button of a panel: its short name, its shortcut beside it, its hover text.
    pub fn button(self, ctx: &egui::Context) -> egui::Button<'static> {
        let b = egui::Button::new(self.spec().button);
        match self.shortcut_text(ctx) {
            Some(s) => b.shortcut_text(s),
            None => b,
        }
    }

    /// Adds the command's button to a panel, with its hover text.
    pub fn ui(self, ui: &mut egui::Ui) -> egui::Response {
        self.ui_enabled(ui, true)
    }

    /// As [`Command::ui`], greyed out unless `enabled`.
    pub fn ui_enabled(self, ui: &mut egui::Ui, enabled: bool) -> egui::Response {
        let r = ui.add_enabled(enabled, self.button(ui.ctx()));
        self.with_hover(r)
    }

    /// The command's hover text on a widget drawn another way.
    pub fn with_hover(self, r: egui::Response) -> egui::Response {
        match self.hover(&r.ctx) {
            Some(h) => r.on_hover_text(h),
            None => r,
        }
    }

    /// Its entry in a menu: the menu's text, the shortcut on the right, the hint on hover.
    pub fn menu_ui(self, ui: &mut egui::Ui, enabled: bool) -> egui::Response {
        let spec = self.spec();
        let mut b = egui::Button::new(spec.text);
        if let Some(s) = self.shortcut_text(ui.ctx()) {
            b = b.shortcut_text(s);
        }
        let r = ui.add_enabled(enabled, b);
        match spec.hint {
            Some(h) => r.on_hover_text(h),
            None => r,
        }
    }

    /// The commands whose shortcuts were pressed this frame, consumed so that no widget
    /// acts on the keys too. Plain keys (F, M, Home) are left to a text field being typed
    /// in.
    pub fn pressed(ctx: &egui::Context) -> Vec<Command> {
        let typing = ctx.egui_wants_keyboard_input();
        let mut keyed: Vec<(KeyboardShortcut, Command)> = Command::ALL
            .iter()
            .filter_map(|c| Some((c.spec().shortcut?, *c)))
            .filter(|(s, _)| !(typing && s.modifiers.is_none()))
            .collect();
        // egui takes Ctrl+Shift+S for Ctrl+S too (shift may be needed to type a key): the
        // combinations with more modifiers are tried first.
        keyed.sort_by_key(|(s, _)| {
            std::cmp::Reverse(u8::from(s.modifiers.shift) + u8::from(s.modifiers.alt))
        });
        ctx.input_mut(|i| {
            keyed
                .into_iter()
                .filter(|(s, _)| i.consume_shortcut(s))
                .map(|(_, c)| c)
                .collect()
        })
    }
}

fn with_shortcut(name: String, shortcut: Option<String>) -> String {
    match shortcut {
        Some(s) => format!("{name} ({s})"),
        None => name,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn menu_commands() -> Vec<Command> {
        MENUS
            .iter()
            .flat_map(|(_, items)| items.iter())
            .filter_map(|i| match i {
                Do(c) => Some(*c),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn every_command_is_in_the_menus_once() {
        let listed = menu_commands();
        for c in Command::ALL {
            assert_eq!(
                listed.iter().filter(|l| **l == c).count(),
                1,
                "{c:?} in the menus"
            );
        }
        assert_eq!(listed.len(), Command::ALL.len());
    }

    #[test]
    fn no_two_commands_share_a_shortcut_or_a_request() {
        for (i, a) in Command::ALL.iter().enumerate() {
            for b in &Command::ALL[i + 1..] {
                assert_ne!(a.request(), b.request(), "{a:?} and {b:?}");
                if let (Some(x), Some(y)) = (a.spec().shortcut, b.spec().shortcut) {
                    assert_ne!(x, y, "{a:?} and {b:?}");
                }
            }
        }
    }

    #[test]
    fn a_close_command_is_named_after_its_set() {
        for role in [SetRole::Calibration, SetRole::Validation] {
            let spec = Command::Close(role).spec();
            assert_eq!(spec.text, format!("Close {}", role.name()));
            assert_eq!(
                spec.hint,
                Some(format!("Close the {}", role.name()).as_str())
            );
        }
    }

    #[test]
    fn hints_name_the_menu_and_the_shortcut() {
        let ctx = egui::Context::default();
        // The names egui gives the keys on Linux and Windows (a Mac shows symbols).
        ctx.set_os(egui::os::OperatingSystem::Nix);
        assert_eq!(
            Command::OpenRobot.named(&ctx),
            "File > Open robot… (Ctrl+O)"
        );
        assert_eq!(Command::OpenDemo.named(&ctx), "File > Open demo");
        assert_eq!(Command::Identify.button_named(&ctx), "Identify (Ctrl+R)");
        assert_eq!(
            Command::Identify.hover(&ctx).as_deref(),
            Some("Run identification (Ctrl+R)")
        );
        assert_eq!(
            Command::Fit.hover(&ctx).as_deref(),
            Some("Fit the view to the scene (F)")
        );
        assert_eq!(
            Command::SaveScreenshot.shortcut_text(&ctx).as_deref(),
            Some("Ctrl+Shift+S")
        );
    }
}
