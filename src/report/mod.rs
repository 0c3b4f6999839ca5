//! The calibration report: one self-contained HTML page (inline CSS and SVG, no script, no
//! external file) with the robot, the data, the errors before and after calibration and on
//! the validation set, per-pose charts, the parameter table with standard deviations, the
//! model beyond the paper's when the run had more, and, when given, repeatability,
//! clearance (with a worst-case map) and a calibration plan. Building the page is pure;
//! `io::write_atomic` writes it.
//!
//! The page is a list of sections, one function each, run in order over the page's inputs: the
//! run's tables, sentences and figures come from `present` (as the command line's summary
//! and the window's take theirs), the markup from `markup` and `svg`.

mod analysis;
mod calibration;
mod markup;
mod model;
mod page;
pub mod svg;

use std::fmt::Write as _;

use crate::model::Robot;
use crate::present::units_note;

pub use model::MODEL_SECTION;
pub use page::{Analyses, Calibration};

use page::Page;

use svg::esc;

/// Section ids, in order, of the sections every page with their data has (the Model
/// section, [`MODEL_SECTION`], only when the run did more than the paper's fit); a test
/// checks each is present when its data is.
pub const SECTIONS: [&str; 9] = [
    "robot",
    "data",
    "errors",
    "per-pose",
    "parameters",
    "singular-values",
    "repeatability",
    "clearance",
    "plan",
];

/// A section: it writes itself when the page has its data, else nothing.
type Section = fn(&mut String, &Page<'_>);

/// The body, in order.
const BODY: [Section; 12] = [
    calibration::headline,
    calibration::robot,
    calibration::data,
    calibration::errors,
    calibration::per_pose,
    model::section,
    calibration::parameters,
    calibration::singular_values,
    analysis::repeatability,
    analysis::accuracy,
    analysis::clearance,
    analysis::plan,
];

/// The report page of `robot`'s calibration, with the analyses that were made.
pub fn html(robot: &Robot, calibration: Calibration<'_>, analyses: &Analyses<'_>) -> String {
    let page = Page {
        robot,
        calibration,
        analyses,
    };
    let mut s = String::new();
    opening(&mut s, &page);
    for section in BODY {
        section(&mut s, &page);
    }
    s.push_str("</body></html>\n");
    s
}

/// The head, the title and what the units are.
fn opening(s: &mut String, page: &Page<'_>) {
    let title = format!("Calibration of '{}'", page.robot.name);
    let _ = write!(
        s,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>{style}</style></head><body><h1>{t}</h1><p class=\"note\">Written by hexcal {v}. {units}</p>",
        t = esc(&title),
        style = markup::STYLE,
        v = env!("CARGO_PKG_VERSION"),
        units = esc(&units_note(
            &page.error_scale(),
            page.beyond_the_paper().is_some()
        )),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::pose_errors;
    use crate::sim::{SimOptions, simulate_experiment};

    /// Before identification (the window's Write report with no run): the robot, the data,
    /// the nominal errors and their chart, and nothing of a run.
    #[test]
    fn a_page_before_identification_has_the_nominal_errors_alone() {
        let robot = crate::sspm_robot();
        let data = simulate_experiment(&robot, SimOptions::default(), 1, 13, 0).unwrap();
        let before = pose_errors(&robot, &data.calibration_measurements()).unwrap();
        let page = html(
            &robot,
            Calibration::Nominal {
                robot_source: "sspm.toml",
                source: "m.csv",
                before: &before,
            },
            &Analyses::default(),
        );
        for id in ["robot", "data", "errors", "per-pose"] {
            assert!(page.contains(&format!("id=\"{id}\"")), "{id}");
        }
        for id in ["parameters", "singular-values", MODEL_SECTION] {
            assert!(!page.contains(&format!("id=\"{id}\"")), "{id}");
        }
        assert!(page.contains("13 calibration poses from m.csv."));
        assert!(page.contains("<td>before</td>") && !page.contains("<td>after</td>"));
        assert!(page.trim_end().ends_with("</body></html>"));
    }
}
