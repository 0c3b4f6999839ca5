//! The Identify tab's choices, with no egui: the library's [`IdentifySettings`], the type
//! the command line's flags fill in (its defaults, its checks, its options), so the window
//! and `hexcal identify` give the same input the same verdict and the same run; and
//! [`SavedSettings`], the form sessions keep them in.

use crate::calib::{Method, ModelParts, Weighting};

pub use crate::calib::IdentifySettings;

/// The settings as a session keeps them, in the keys sessions have had since they kept
/// them (`folds` 0 for none, below 2 read as none as it always was; `angle_noise_mrad` as
/// older versions wrote it) and the keys added since (`angle_noise_rad`, exact, written
/// instead of the mrad; `weighting`; `choose_parts`, `--model auto` not yet chosen). The
/// method is the session's own `method` key.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SavedSettings {
    pub parts: ModelParts,
    pub robust: bool,
    pub folds: usize,
    pub position_noise_mm: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_noise_rad: Option<f64>,
    /// Read from older sessions when `angle_noise_rad` is absent; never written.
    #[serde(skip_serializing)]
    pub angle_noise_mrad: Option<f64>,
    pub leg_clearance_mm: f64,
    pub weighting: Weighting,
    pub choose_parts: bool,
}

impl Default for SavedSettings {
    fn default() -> Self {
        Self::from(&IdentifySettings::DEFAULT)
    }
}

impl From<&IdentifySettings> for SavedSettings {
    fn from(s: &IdentifySettings) -> Self {
        Self {
            parts: s.parts,
            robust: s.robust,
            folds: s.folds.unwrap_or(0),
            position_noise_mm: s.position_noise_mm,
            angle_noise_rad: s.angle_noise_rad,
            angle_noise_mrad: None,
            leg_clearance_mm: s.leg_clearance_mm,
            weighting: s.weighting,
            choose_parts: s.choose_parts,
        }
    }
}

impl SavedSettings {
    /// The settings with the session's `method`. Not checked here: a session with values
    /// identification refuses loads, and identifying says why, as the command line would.
    pub fn settings(&self, method: Method) -> IdentifySettings {
        IdentifySettings {
            method,
            weighting: self.weighting,
            parts: self.parts,
            choose_parts: self.choose_parts,
            robust: self.robust,
            folds: (self.folds >= 2).then_some(self.folds),
            position_noise_mm: self.position_noise_mm,
            angle_noise_rad: self
                .angle_noise_rad
                .or(self.angle_noise_mrad.map(|m| m * 1e-3)),
            leg_clearance_mm: self.leg_clearance_mm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sessions_keep_the_settings_and_older_ones_still_load() {
        let s = IdentifySettings {
            method: Method::IkResidual,
            weighting: Weighting::Radius,
            folds: Some(4),
            angle_noise_rad: Some(0.0021),
            position_noise_mm: 0.3,
            ..Default::default()
        };
        let text = serde_json::to_string(&SavedSettings::from(&s)).unwrap();
        assert!(!text.contains("mrad"), "{text}");
        let back: SavedSettings = serde_json::from_str(&text).unwrap();
        assert_eq!(back.settings(Method::IkResidual), s);

        // As the window wrote them before the settings were the library's.
        let old = r#"{"parts":{"scale":true,"quadratic":false,"base_frame":false,"tool":false},
            "robust":true,"folds":1,"position_noise_mm":0.002,"angle_noise_mrad":2.0,
            "leg_clearance_mm":0.0091}"#;
        let old: SavedSettings = serde_json::from_str(old).unwrap();
        let s = old.settings(Method::FkLoop);
        assert!(s.parts.scale && s.robust && !s.choose_parts);
        assert_eq!(s.folds, None, "below 2 folds was off");
        assert_eq!(s.angle_noise_rad, Some(2.0 * 1e-3));
        assert_eq!(
            (s.position_noise_mm, s.weighting),
            (0.002, Weighting::Covariance)
        );
        let empty: SavedSettings = serde_json::from_str("{}").unwrap();
        assert_eq!(empty.settings(Method::FkLoop), IdentifySettings::default());
    }
}
