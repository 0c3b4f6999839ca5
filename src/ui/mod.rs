//! The workbench window (eframe, egui). Its state, with no egui in it, is [`state`] (the
//! document, jog, view, jobs, sessions); the panels in [`views`] are small views over it
//! that ask for anything long or file-bound through one [`request::Request`] type, carried
//! out by [`app`]. [`scene`] turns the state into the renderer's plain data, and
//! [`viewport`] is the one bridge to the renderer. [`format`], [`colors`] and [`request`]
//! are leaves that any of them may use; [`command`], the table of the menus' commands with
//! their texts, hints and shortcuts, uses only [`request`].

pub mod app;
pub mod colors;
pub mod command;
pub mod format;
pub mod request;
pub mod scene;
pub mod state;
pub mod viewport;
pub mod views;

pub use app::{HexcalApp, LaunchOptions};

/// Opens the window and runs until it is closed.
pub fn run(launch: LaunchOptions) -> Result<(), eframe::Error> {
    let bench = launch.bench_frames.is_some();
    let scripted = bench || launch.screenshot.is_some();
    let size = if bench {
        [1280.0, 800.0]
    } else {
        [1440.0, 900.0]
    };
    let mut options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_title("hexcal — hexapod calibration workbench")
            .with_app_id("hexcal")
            .with_inner_size(size)
            .with_min_inner_size([900.0, 600.0])
            .with_drag_and_drop(true),
        // A scripted run must not take its size from, or write it to, the user's layout.
        persist_window: !scripted,
        ..Default::default()
    };
    if bench {
        // Measure the work of a frame, not the wait for a display refresh.
        options.wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    }
    eframe::run_native(
        "hexcal",
        options,
        Box::new(move |cc| Ok(Box::new(HexcalApp::new(cc, launch)))),
    )
}
