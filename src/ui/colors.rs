//! The colour scales of the workbench, shared by the 3D scene (linear RGBA) and the panels
//! (egui's sRGB): legs by stroke use, errors on a short viridis. A leaf module.

use eframe::egui;

use crate::model::Robot;

/// Linear RGBA from sRGB bytes.
pub fn srgb(r: u8, g: u8, b: u8, a: f32) -> [f32; 4] {
    let lin = |c: u8| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    [lin(r), lin(g), lin(b), a]
}

/// Colour of a leg at or beyond its stroke limit.
pub const WARNING_SRGB: [u8; 3] = [230, 40, 40];
pub const BACKGROUND_SRGB: [u8; 3] = [30, 33, 38];
/// An outlier pose (residual beyond the noise model), in 3D, tables and charts alike.
pub const OUTLIER_SRGB: [u8; 3] = [225, 90, 225];

/// Where each leg's length sits in its stroke: 0 at `leg_min`, 1 at `leg_max`.
pub fn stroke_fraction(robot: &Robot, length: f64) -> f64 {
    (length - robot.leg_min) / (robot.leg_max - robot.leg_min)
}

/// Leg colour by stroke use: steel blue in the middle, amber near a limit, the warning red
/// at or beyond one.
pub fn leg_color(fraction: f64) -> [f32; 4] {
    // At a limit counts as beyond it: the leg cannot move further that way.
    if !(fraction > 0.0 && fraction < 1.0) {
        let [r, g, b] = WARNING_SRGB;
        return srgb(r, g, b, 1.0);
    }
    let edge = (((fraction - 0.5).abs() * 2.0 - 0.7) / 0.3).clamp(0.0, 1.0) as f32;
    let calm = srgb(90, 140, 190, 1.0);
    let near = srgb(235, 170, 40, 1.0);
    std::array::from_fn(|i| calm[i] + (near[i] - calm[i]) * edge)
}

/// The error colour scale (`present::ERROR_SCALE_SRGB`, as the report draws it): 0 → dark
/// blue, 1 → yellow.
pub fn error_color(t: f32) -> [f32; 4] {
    const STOPS: [[u8; 3]; 5] = crate::present::ERROR_SCALE_SRGB;
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    let a = STOPS[i];
    let b = STOPS[i + 1];
    let mix = |k: usize| (f32::from(a[k]) + (f32::from(b[k]) - f32::from(a[k])) * f) as u8;
    srgb(mix(0), mix(1), mix(2), 1.0)
}

/// egui colour from the scene's linear RGBA.
pub fn linear_to_color32(c: [f32; 4]) -> egui::Color32 {
    let enc = |x: f32| {
        let x = x.clamp(0.0, 1.0);
        let s = if x <= 0.003_130_8 {
            x * 12.92
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    egui::Color32::from_rgb(enc(c[0]), enc(c[1]), enc(c[2]))
}

/// Text colours of the panels: a warning to act on, a caution, a success.
pub const WARN: egui::Color32 = egui::Color32::from_rgb(240, 120, 100);
pub const CAUTION: egui::Color32 = egui::Color32::from_rgb(240, 170, 60);
pub const GOOD: egui::Color32 = egui::Color32::from_rgb(120, 200, 120);
/// Bar colours of "before" and "after" in every chart.
pub const BEFORE: egui::Color32 = egui::Color32::from_rgb(230, 140, 60);
pub const AFTER: egui::Color32 = egui::Color32::from_rgb(70, 170, 220);
/// Held-out predictions (cross-validation), as the report draws them.
pub const HELD_OUT: egui::Color32 = egui::Color32::from_rgb(142, 107, 191);
pub const OUTLIER: egui::Color32 =
    egui::Color32::from_rgb(OUTLIER_SRGB[0], OUTLIER_SRGB[1], OUTLIER_SRGB[2]);
