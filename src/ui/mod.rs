//! The workbench window (eframe, egui). It reaches the renderer only through the callback
//! in [`viewport`]; the state and the user's actions live in [`workbench`], the panels in
//! [`panels`], and the conversion from the model to drawable data in [`scene`].

pub mod analysis;
pub mod app;
pub mod import;
pub mod jobs;
pub mod panels;
pub mod scene;
pub mod viewport;
pub mod workbench;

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
