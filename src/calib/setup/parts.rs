//! Which parts of the model `identify --model` fits (docs/FORMATS.md, "Identification of
//! real set-ups"): [`ModelParts`], the names `--model` takes and the window's sentence beside
//! each ([`PART_NAMES`]), and why a list is no model ([`ModelPartsError`]).

/// The optional parts of the model `identify --model` names; `joints` (the paper's 42) is
/// always in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ModelParts {
    /// `leg_scale`: one conversion (scale) error per leg.
    pub scale: bool,
    /// `leg_quadratic`: one quadratic term per leg.
    pub quadratic: bool,
    /// `base-frame`: the instrument's frame per session.
    pub base_frame: bool,
    /// `tool`: the measured target on the platform.
    pub tool: bool,
}

/// The names `--model` takes, with the sentence the window shows beside each.
pub const PART_NAMES: [(&str, &str); 5] = [
    (
        "joints",
        "the paper's 42: leg offsets, base and platform joint centres (always fitted)",
    ),
    (
        "scale",
        "one conversion factor per leg: screw lead, encoder or spool counts per mm",
    ),
    (
        "quadratic",
        "one smooth nonlinearity per leg, growing with the square of the travel",
    ),
    (
        "base-frame",
        "where each session's instrument (tracker, motion capture) sat relative to the base",
    ),
    (
        "tool",
        "where the measured reflector, marker or frame sits on the platform",
    ),
];

/// Why a `--model` list is no model ([`ModelParts::parse`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModelPartsError {
    #[error(
        "unknown model part '{0}'; expected a comma-separated list of joints, scale, quadratic, base-frame, tool"
    )]
    Unknown(String),
    #[error("the model must include 'joints' (the paper's 42 parameters), e.g. joints,scale")]
    NoJoints,
}

impl ModelParts {
    /// Every part on.
    pub const ALL: ModelParts = ModelParts {
        scale: true,
        quadratic: true,
        base_frame: true,
        tool: true,
    };

    /// Parses `joints[,scale][,quadratic][,base-frame][,tool]` (any order).
    pub fn parse(s: &str) -> Result<Self, ModelPartsError> {
        let mut parts = ModelParts::default();
        let mut joints = false;
        for name in s.split(',').map(str::trim) {
            match name {
                "joints" => joints = true,
                "scale" => parts.scale = true,
                "quadratic" => parts.quadratic = true,
                "base-frame" => parts.base_frame = true,
                "tool" => parts.tool = true,
                other => return Err(ModelPartsError::Unknown(other.to_string())),
            }
        }
        if !joints {
            return Err(ModelPartsError::NoJoints);
        }
        Ok(parts)
    }

    /// The parts as `--model` and the JSON's `"model"` name them, `joints` first.
    pub fn names(&self) -> Vec<&'static str> {
        let mut out = vec!["joints"];
        let flags = [self.scale, self.quadratic, self.base_frame, self.tool];
        for (on, (name, _)) in flags.iter().zip(PART_NAMES.iter().skip(1)) {
            if *on {
                out.push(name);
            }
        }
        out
    }

    /// Whether this is the paper's model alone.
    pub fn is_joints_only(&self) -> bool {
        *self == ModelParts::default()
    }

    /// Whether the instruments have to be registered (frames or tool fitted).
    pub fn registers(&self) -> bool {
        self.base_frame || self.tool
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_parse_and_name() {
        let p = ModelParts::parse("joints,tool,scale").unwrap();
        assert!(p.scale && p.tool && !p.quadratic && !p.base_frame);
        assert_eq!(p.names(), vec!["joints", "scale", "tool"]);
        assert!(
            ModelParts::parse("scale")
                .unwrap_err()
                .to_string()
                .contains("joints")
        );
        assert!(
            ModelParts::parse("joints,wheels")
                .unwrap_err()
                .to_string()
                .contains("wheels")
        );
        assert!(ModelParts::parse("joints").unwrap().is_joints_only());
    }
}
