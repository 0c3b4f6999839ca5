//! The tool changer's tools and their parameters (spec 6.3.2.14, 6.3.6–6.3.7), and the keys a
//! `PtMeas` report may carry.

/// A tool the tool changer holds (spec 6.3.2.14): `NoTool` moves but cannot measure.
pub(super) struct ToolSpec {
    pub(super) name: &'static str,
    pub(super) measures: bool,
    /// Reported as `ER()`: the touched points are the surface's (corrected) whatever it is.
    pub(super) radius_mm: f64,
}

/// What `EnumTools()` lists, in NIST's order.
pub(super) const TOOLS: [ToolSpec; 3] = [
    ToolSpec {
        name: "NoTool",
        measures: false,
        radius_mm: 0.0,
    },
    ToolSpec {
        name: "RefTool",
        measures: true,
        radius_mm: 1.5,
    },
    ToolSpec {
        name: "Probe1",
        measures: true,
        radius_mm: 1.5,
    },
];

/// Names the spec reserves and that `ChangeTool` refuses (6.3.2.14: `BaseTool` is a static
/// base class, `UnDefTool` the result of a failed tool change).
pub(super) const RESERVED_TOOLS: [&str; 2] = ["BaseTool", "UnDefTool"];

/// A tool parameter (spec 6.3.6–6.3.7): the client sets `Act` within `[Min, Max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Param {
    pub(super) min: f64,
    pub(super) max: f64,
    pub(super) def: f64,
    pub(super) act: f64,
}

impl Param {
    pub(super) const fn new(min: f64, max: f64, def: f64) -> Param {
        Param {
            min,
            max,
            def,
            act: def,
        }
    }
}

/// The GoToPar and PtMeasPar blocks of one tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ToolParams {
    pub(super) goto_speed: Param,
    pub(super) goto_accel: Param,
    pub(super) meas_speed: Param,
    pub(super) meas_accel: Param,
    pub(super) approach: Param,
    pub(super) search: Param,
    pub(super) retract: Param,
}

/// Approach and search of 3 mm: enough for a plate a few tenths of a millimetre from where
/// an uncalibrated model puts it, and short enough that a probe going into a 10 mm hole
/// toward its axis starts inside the hole rather than at its far wall.
pub(super) const DEFAULT_PARAMS: ToolParams = ToolParams {
    goto_speed: Param::new(0.1, 500.0, 100.0),
    goto_accel: Param::new(1.0, 2000.0, 200.0),
    meas_speed: Param::new(0.1, 50.0, 5.0),
    meas_accel: Param::new(1.0, 500.0, 50.0),
    approach: Param::new(0.1, 50.0, 3.0),
    search: Param::new(0.1, 50.0, 3.0),
    retract: Param::new(-1.0, 50.0, 3.0),
};

impl ToolParams {
    /// The parameter a property path names, `Tool.PtMeasPar.Search` or
    /// `Tool.PtMeasPar.Search.Act` (Min, Max, Def), and which value of it.
    pub(super) fn lookup(&mut self, path: &str) -> Option<(&mut Param, Sub)> {
        let parts: Vec<&str> = path.split('.').collect();
        let (block, name, sub) = match parts.as_slice() {
            ["Tool", block, name] => (*block, *name, Sub::Act),
            ["Tool", block, name, sub] => (
                *block,
                *name,
                match *sub {
                    "Act" => Sub::Act,
                    "Min" => Sub::Min,
                    "Max" => Sub::Max,
                    "Def" => Sub::Def,
                    _ => return None,
                },
            ),
            _ => return None,
        };
        let p = match (block, name) {
            ("GoToPar", "Speed") => &mut self.goto_speed,
            ("GoToPar", "Accel") => &mut self.goto_accel,
            ("PtMeasPar", "Speed") => &mut self.meas_speed,
            ("PtMeasPar", "Accel") => &mut self.meas_accel,
            ("PtMeasPar", "Approach") => &mut self.approach,
            ("PtMeasPar", "Search") => &mut self.search,
            ("PtMeasPar", "Retract") => &mut self.retract,
            _ => return None,
        };
        Some((p, sub))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Sub {
    Act,
    Min,
    Max,
    Def,
}

/// What `OnPtMeasReport` may ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ReportKey {
    X,
    Y,
    Z,
    Ijk,
    Er,
    Q,
    ToolA,
    ToolB,
    ToolC,
}

impl ReportKey {
    pub(super) fn parse(name: &str) -> Option<ReportKey> {
        Some(match name {
            "X" => ReportKey::X,
            "Y" => ReportKey::Y,
            "Z" => ReportKey::Z,
            "IJK" => ReportKey::Ijk,
            "ER" => ReportKey::Er,
            "Q" => ReportKey::Q,
            "Tool.A" => ReportKey::ToolA,
            "Tool.B" => ReportKey::ToolB,
            "Tool.C" => ReportKey::ToolC,
            _ => return None,
        })
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            ReportKey::X => "X",
            ReportKey::Y => "Y",
            ReportKey::Z => "Z",
            ReportKey::Ijk => "IJK",
            ReportKey::Er => "ER",
            ReportKey::Q => "Q",
            ReportKey::ToolA => "Tool.A",
            ReportKey::ToolB => "Tool.B",
            ReportKey::ToolC => "Tool.C",
        }
    }
}

/// StartSession's default report (spec 6.3.1.1).
pub(super) const DEFAULT_REPORT: [ReportKey; 3] = [ReportKey::X, ReportKey::Y, ReportKey::Z];

/// The parameter paths that `ChangeTool` resets to their defaults.
pub(super) const PARAM_PATHS: [&str; 7] = [
    "Tool.GoToPar.Speed",
    "Tool.GoToPar.Accel",
    "Tool.PtMeasPar.Speed",
    "Tool.PtMeasPar.Accel",
    "Tool.PtMeasPar.Approach",
    "Tool.PtMeasPar.Search",
    "Tool.PtMeasPar.Retract",
];

pub(super) fn reset_params(params: &mut ToolParams) {
    for path in PARAM_PATHS {
        if let Some((p, _)) = params.lookup(path) {
            p.act = p.def;
        }
    }
}
