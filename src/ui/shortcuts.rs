//! The keyboard shortcuts, one table for the menus, the buttons' hints and the handler. A
//! leaf module.

use eframe::egui::{Key, KeyboardShortcut, Modifiers};

pub const NEW: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::N);
pub const OPEN_ROBOT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
pub const IMPORT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::I);
pub const IDENTIFY: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::R);
pub const SAVE_SESSION: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
const COMMAND_SHIFT: Modifiers = Modifiers {
    alt: false,
    ctrl: false,
    shift: true,
    mac_cmd: false,
    command: true,
};
pub const SAVE_CALIBRATED: KeyboardShortcut = KeyboardShortcut::new(COMMAND_SHIFT, Key::R);
pub const WRITE_REPORT: KeyboardShortcut = KeyboardShortcut::new(COMMAND_SHIFT, Key::P);
pub const SCREENSHOT: KeyboardShortcut = KeyboardShortcut::new(COMMAND_SHIFT, Key::S);
pub const FIT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::F);
pub const FIT_MEASURED: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::M);
pub const HOME: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::Home);
