//! The model beyond the paper's (docs/MODEL.md, "Beyond the paper"; docs/FORMATS.md, "Identification
//! of real set-ups") as people read it: which parts were fitted and why each matters, the
//! gauge, what "before" means, the noise model, the leg terms in ppm and ppm/mm, frames and
//! tool in mm and degrees, the outliers, what the data could not determine, cross-validation
//! and how `--model auto` chose.

use super::run::Presentation;
use super::table::{Cell, Column, Row, Table};
use super::tables::MAX_LISTED_OUTLIERS;
use super::units::{self, DEGREE, MM, MRAD, Number, PLAIN, PPM, PPM_PER_MM, significant as sig};
use crate::calib::identify::{HUBER_K, OUTLIER_LIMIT};
use crate::calib::setup::{PART_NAMES, Param};
use crate::calib::{ModelChoice, summarize};
use crate::model::{LEGS, Tool};

/// A leg scale this many standard deviations from its nominal value is flagged.
pub const SCALE_FLAG_SIGMAS: f64 = 3.0;

/// Why each part matters, beside `PART_NAMES`'s sentence of what it is.
const WHY: [(&str, &str); 5] = [
    (
        "joints",
        "errors of the joint centres and leg offsets move the platform at every pose; they are what the kinematics is computed from",
    ),
    (
        "scale",
        "a conversion error grows with the travel from the reference length: small near mid stroke, largest at the ends of the stroke",
    ),
    (
        "quadratic",
        "a smooth nonlinearity (a lead error, a spool winding over itself) that a scale cannot follow, growing with the square of the travel",
    ),
    (
        "base-frame",
        "the instrument measures in its own frame; without it that frame's offset would be forced onto the joints and they would be wrong for any other set-up",
    ),
    (
        "tool",
        "the measured target is not the platform origin; without it the target's offset would be taken for joint errors",
    ),
];

/// A paragraph with a lead in bold (none for a plain one), and the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Paragraph {
    pub strong: Option<String>,
    pub text: String,
}

impl Paragraph {
    fn plain(text: String) -> Self {
        Self { strong: None, text }
    }

    /// The whole paragraph as one text.
    pub fn full(&self) -> String {
        format!("{}{}", self.strong.as_deref().unwrap_or(""), self.text)
    }
}

/// The rigid motions of the joints that the frames and the tool absorb (no measurement can
/// tell them apart), kept at the nominal joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gauge {
    pub directions: usize,
    /// The joints that move rigidly: `base and platform joints`.
    pub joints: &'static str,
    /// What moves the opposite way: `session frames and the tool`.
    pub absorbers: &'static str,
}

impl Gauge {
    /// The summary's sentence (the command line after `gauge: `, the window).
    pub fn sentence(&self) -> String {
        format!(
            "the {} rigid motions of the {} that the {} absorb are kept at the nominal joints (not undetermined: no measurement can tell them apart)",
            self.directions, self.joints, self.absorbers
        )
    }

    /// The report's paragraph: the same, with why.
    pub fn explanation(&self) -> String {
        format!(
            "Gauge: moving all the {} rigidly while the {} move the opposite way predicts the same measurements, so no data can fix those {} directions. They are kept at the nominal robot (the joint corrections are the smallest that explain the data), and they are not reported as undetermined: they are a choice of datum, not an error.",
            self.joints, self.absorbers, self.directions
        )
    }
}

/// What "before" is when the model has frames or a tool: the nominal robot with only the
/// instruments registered. One wording per length of layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegisteredBefore {
    /// The summary's line.
    pub line: &'static str,
    /// The note under the report's error table.
    pub note: &'static str,
    /// The report's paragraph in the Model section.
    pub paragraph: &'static str,
}

const REGISTERED_BEFORE: RegisteredBefore = RegisteredBefore {
    line: "before: the nominal joints and legs with only the frames and tool fitted",
    note: "“Before” is the nominal robot with only the instruments registered (see Model).",
    paragraph: "“Before” in the error table is the nominal joints and legs with only the instruments registered (the frames and the tool fitted to the nominal robot): the error left once the instrument is set up, before anything about the robot is calibrated.",
};

/// The per-leg table of scale and quadratic terms, and what to say of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Legs {
    pub intro: String,
    pub table: Table,
    /// The legs whose scale is beyond [`SCALE_FLAG_SIGMAS`], and the largest of them.
    pub flagged: Option<Paragraph>,
    /// When the robot file had leg terms already: the table shows totals.
    pub file_note: Option<&'static str>,
}

/// The outliers for a long layout: what they are, the worst, and what their number says.
#[derive(Debug, Clone, PartialEq)]
pub struct Outliers {
    pub intro: String,
    pub table: Table,
    /// When not all are listed.
    pub listed: Option<String>,
    pub verdict: Paragraph,
}

fn legs_list(legs: &[usize]) -> String {
    let names: Vec<String> = legs.iter().map(|i| (i + 1).to_string()).collect();
    names.join(", ")
}

fn plural<'s>(n: usize, one: &'s str, many: &'s str) -> &'s str {
    if n == 1 { one } else { many }
}

impl Presentation<'_> {
    /// The names of the parts fitted, `joints, scale`.
    pub fn model_names(&self) -> Vec<&'static str> {
        self.id().layout.parts.names()
    }

    /// "Fitted by the fk-loop method with covariance weighting: joints, scale (48 parameters)."
    pub fn fitted_sentence(&self) -> String {
        let id = self.id();
        format!(
            "Fitted by the {} method with {} weighting: {} ({} parameters{}).",
            id.method.name(),
            id.weighting.name(),
            self.model_names().join(", "),
            id.layout.len(),
            if id.gauge > 0 {
                format!(", {} directions of them fixed by the gauge", id.gauge)
            } else {
                String::new()
            }
        )
    }

    /// Each part fitted: its parameters, what it is and why it matters.
    pub fn parts(&self) -> Table {
        let layout = &self.id().layout;
        let fitted = self.model_names();
        let count = |name: &str| -> usize {
            layout
                .params()
                .iter()
                .filter(|p| {
                    matches!(
                        (name, p),
                        ("joints", Param::Joint(_))
                            | ("scale", Param::Scale(_))
                            | ("quadratic", Param::Quadratic(_))
                            | ("base-frame", Param::Frame(..))
                            | ("tool", Param::Tool(_))
                    )
                })
                .count()
        };
        let rows = PART_NAMES
            .iter()
            .filter(|(name, _)| fitted.contains(name))
            .map(|(name, what)| {
                let why = WHY.iter().find(|(n, _)| n == name).map_or("", |(_, w)| *w);
                let extra = match *name {
                    "base-frame" => format!(
                        " ({} session{})",
                        layout.sessions.len(),
                        plural(layout.sessions.len(), "", "s")
                    ),
                    "tool" if layout.tool_len == 3 => " (a point: x y z)".into(),
                    "tool" => " (a frame: x y z α β γ)".into(),
                    _ => String::new(),
                };
                Row::new(
                    *name,
                    vec![
                        Cell::Text(format!("{}{extra}", count(name))),
                        Cell::Text(what.to_string()),
                        Cell::Text(why.to_string()),
                    ],
                )
            })
            .collect();
        Table {
            columns: vec![
                Column::new("part", None),
                Column::new("parameters", None),
                Column::new("what it is", None),
                Column::new("why it matters", None),
            ],
            rows,
        }
    }

    /// What was not fitted and what stands in for it: "Not fitted: …".
    pub fn not_fitted(&self) -> Option<String> {
        let parts = self.id().layout.parts;
        let nominal = self.nominal;
        let mut not = Vec::new();
        if !parts.scale && !parts.quadratic {
            not.push(if nominal.has_leg_nonlinearity() {
                "scale and quadratic (kept as the robot file gives them)"
            } else {
                "scale and quadratic (each leg is its command plus an offset, as in the paper)"
            });
        } else if !parts.scale {
            not.push("scale (kept as the robot file gives it)");
        } else if !parts.quadratic {
            not.push("quadratic (kept as the robot file gives it)");
        }
        if !parts.base_frame {
            not.push("base-frame (the instrument's frame is taken to be the base frame)");
        }
        if !parts.tool {
            not.push(if nominal.tool.is_some() {
                "tool (kept as the robot file gives it)"
            } else {
                "tool (the platform frame itself is what was measured)"
            });
        }
        (!not.is_empty()).then(|| format!("Not fitted: {}.", not.join("; ")))
    }

    /// The gauge, when frames or a tool absorb rigid motions of the joints.
    pub fn gauge(&self) -> Option<Gauge> {
        let id = self.id();
        if id.gauge == 0 {
            return None;
        }
        let parts = id.layout.parts;
        let (joints, absorbers) = match (parts.base_frame, parts.tool) {
            (true, true) => ("base and platform joints", "session frames and the tool"),
            (true, false) => ("base joints", "session frames"),
            _ => ("platform joints", "tool"),
        };
        Some(Gauge {
            directions: id.gauge,
            joints,
            absorbers,
        })
    }

    /// What "before" means, when the instruments were registered to the nominal robot.
    pub fn registered_before(&self) -> Option<RegisteredBefore> {
        self.id().registered.is_some().then_some(REGISTERED_BEFORE)
    }

    /// The noise model the rows were weighted with, and whether the residuals agree.
    pub fn noise_paragraph(&self) -> String {
        let noise = &self.run.options.noise;
        let vf = self.id().variance_factor;
        let angle = if self.points() {
            String::new()
        } else {
            format!(
                ", orientation σ {} {} per axis",
                sig(noise.angle_noise_rad * MRAD.scale, 4),
                MRAD.symbol
            )
        };
        format!(
            "Noise model (a priori; --cmm-noise, --angle-noise, --leg-clearance): instrument position σ {} {mm} per axis{angle}; leg clearance band {} {mm} (σ {} {mm}). The variance factor is {} (about 1 when the noise model is right; the residuals are {}× what it explains).",
            sig(noise.position_noise_mm, 4),
            sig(noise.leg_mm * 12f64.sqrt(), 4),
            sig(noise.leg_mm, 3),
            Number::new(vf, PLAIN, 3).text(),
            Number::new(vf.sqrt(), PLAIN, 2).text(),
            mm = MM.symbol,
        )
    }

    /// How `--robust` weighted the poses.
    pub fn robust_paragraph(&self) -> Option<String> {
        if !self.run.options.robust {
            return None;
        }
        let id = self.id();
        let down = id.robust_weights.iter().filter(|w| **w < 1.0).count();
        Some(format!(
            "Robust fit: each pose weighted by Huber's rule (weight 1 up to a standardized residual of k = {HUBER_K}, k/r above), re-weighted until the weights settled; {down} of {} poses carry a weight below 1.",
            id.poses
        ))
    }

    /// Cross-validation: how the folds were made, the held-out errors and how they compare
    /// with the fitted ones.
    pub fn cross_validation_paragraph(&self) -> Option<String> {
        let cv = self.run.cross_validation.as_ref()?;
        let held = cv.summary();
        let mut s = format!(
            "Cross-validation: {} folds by pose (the pose in row i, counted from 0, is in fold i mod {}); each fold is predicted by the model identified without it. Held out: {} rms, {} max position error.",
            cv.folds,
            cv.folds,
            self.error_scale()
                .position(held.rms_position_mm)
                .with_unit(),
            self.error_scale()
                .position(held.max_position_mm)
                .with_unit()
        );
        let fitted_rms = summarize(&self.run.calibration.after).rms_position_mm;
        if fitted_rms > 0.0 {
            let ratio = held.rms_position_mm / fitted_rms;
            if ratio > 1.5 {
                s.push_str(&format!(
                    " That is {ratio:.1}× the fitted rms: the model follows the poses it was fitted to better than it predicts new ones (too many parameters for the data, or poses that do not repeat), so expect the held-out figure, not “after”."
                ));
            } else {
                s.push_str(&format!(
                    " That is {ratio:.2}× the fitted rms: the model predicts poses it did not see about as well as those it was fitted to."
                ));
            }
        }
        Some(s)
    }

    /// Per leg: scale (ppm) and quadratic term (ppm/mm) with σ, and the length error they
    /// make at the ends of the stroke, which is where a user feels them. None when neither
    /// was fitted.
    pub fn legs(&self) -> Option<Legs> {
        let (nominal, id) = (self.nominal, self.id());
        let layout = &id.layout;
        let (scale, quadratic) = (layout.parts.scale, layout.parts.quadratic);
        if !scale && !quadratic {
            return None;
        }
        let reference = id.robot.leg_reference_lengths();
        let intro = format!(
            "Real joint-to-joint length l = c + δl + s·(c − r) + q·(c − r)² for commanded c about the reference r (mid stroke unless the robot file sets leg_reference). Scale s in {ppm} (−1000 {ppm}: the leg travels 1 µm less than commanded per mm of commanded travel from r), quadratic q in {ppm_mm}; the last columns are s·(c − r) + q·(c − r)² at c = leg_min ({} {mm}) and leg_max ({} {mm}). Legs whose scale is more than {SCALE_FLAG_SIGMAS:.0}σ from nominal are highlighted.",
            nominal.leg_min,
            nominal.leg_max,
            ppm = PPM.symbol,
            ppm_mm = PPM_PER_MM.symbol,
            mm = MM.symbol,
        );
        let mut columns = vec![
            Column::new("leg", None),
            Column::new("reference r", Some(MM)),
        ];
        if scale {
            columns.extend([
                Column::new("scale s", Some(PPM)),
                Column::new("σ", Some(PPM)),
                Column::new("|s − nominal| / σ", None),
            ]);
        }
        if quadratic {
            columns.extend([
                Column::new("quadratic q", Some(PPM_PER_MM)),
                Column::new("σ", Some(PPM_PER_MM)),
            ]);
        }
        columns.extend([
            Column::new("length error at leg_min", Some(MM)),
            Column::new("length error at leg_max", Some(MM)),
        ]);
        let mut flagged = Vec::new();
        let mut rows = Vec::new();
        for (i, r) in reference.iter().enumerate() {
            let mut cells = vec![Cell::Number(Number::new(*r, MM, 3))];
            let mut flag = None;
            if let Some(k) = layout.scale_index(i) {
                let (v, sigma) = (id.robot.leg_scale[i], id.std_dev[k]);
                let n = |x: f64| Cell::Number(Number::to_sigma(x, sigma, PPM));
                // The change over its σ, both as shown.
                let f = PPM.scale;
                let change = (id.robot.leg_scale[i] - nominal.leg_scale[i]) * f;
                let ratio = if sigma > 0.0 {
                    change.abs() / (sigma * f)
                } else {
                    f64::NAN
                };
                flag = (ratio > SCALE_FLAG_SIGMAS).then_some(ratio);
                cells.extend([n(v), n(sigma), Cell::Number(Number::new(ratio, PLAIN, 2))]);
            }
            if let Some(k) = layout.quadratic_index(i) {
                let (v, sigma) = (id.robot.leg_quadratic[i], id.std_dev[k]);
                let n = |x: f64| Cell::Number(Number::to_sigma(x, sigma, PPM_PER_MM));
                cells.extend([n(v), n(sigma)]);
            }
            for c in [nominal.leg_min, nominal.leg_max] {
                let t = c - r;
                let e = id.robot.leg_scale[i] * t + id.robot.leg_quadratic[i] * t * t;
                cells.push(Cell::Number(Number::new(e, MM, 4)));
            }
            if let Some(ratio) = flag {
                flagged.push((i, ratio));
            }
            rows.push(Row {
                flagged: flag.is_some(),
                ..Row::new((i + 1).to_string(), cells)
            });
        }
        let change = |i: usize| (id.robot.leg_scale[i] - nominal.leg_scale[i]).abs();
        let flagged = flagged
            .iter()
            .max_by(|a, b| change(a.0).total_cmp(&change(b.0)))
            .map(|&(worst, ratio)| {
                let legs: Vec<usize> = flagged.iter().map(|(i, _)| *i).collect();
                let t = nominal.leg_max - reference[worst];
                Paragraph {
                    strong: Some(format!(
                        "Scale beyond {SCALE_FLAG_SIGMAS:.0}σ on leg{} {}",
                        plural(legs.len(), "", "s"),
                        legs_list(&legs)
                    )),
                    text: format!(
                        ": the conversion from command to length differs from nominal by more than the data's uncertainty explains. The largest, leg {}'s {} ({}σ), makes {} at leg_max: check the screw lead, encoder counts per mm or spool diameter its controller uses.",
                        worst + 1,
                        Number::new(id.robot.leg_scale[worst], PPM, 0).with_unit(),
                        Number::new(ratio, PLAIN, 0).text(),
                        Number::new(id.robot.leg_scale[worst] * t, MM, 3).with_unit()
                    ),
                }
            });
        let file_note = (0..LEGS)
            .any(|i| nominal.leg_scale[i] != 0.0 || nominal.leg_quadratic[i] != 0.0)
            .then_some(
                "The robot file already had leg_scale or leg_quadratic values; the table shows the identified totals, and “|s − nominal| / σ” the change from the file.",
            );
        Some(Legs {
            intro,
            table: Table { columns, rows },
            flagged,
            file_note,
        })
    }

    /// Each session's frame and the tool, as `value ± σ` in mm and degrees, with the
    /// sentence that says what they are. None when neither was fitted.
    pub fn frames(&self) -> Option<(String, Table)> {
        let (nominal, id) = (self.nominal, self.id());
        let layout = &id.layout;
        if !layout.parts.base_frame && !layout.parts.tool {
            return None;
        }
        let intro = format!(
            "Each session's frame is the pose of the base in the instrument's frame (meas_from_base); the tool is the measured target in the platform frame (platform_from_target); x y z α β γ as in the files, positions in {} and angles in degrees, each ± its σ.",
            MM.symbol
        );
        let f = layout.to_vector(&id.robot, &id.frames);
        let cells = |start: usize, len: usize| -> Vec<Cell> {
            (0..6)
                .map(|c| {
                    if c < len {
                        let k = start + c;
                        let u = units::of_parameter(layout.unit(k));
                        let sigma = id.std_dev[k];
                        Cell::PlusMinus(
                            Number::to_sigma(f[k], sigma, u),
                            Number::to_sigma(sigma, sigma, u),
                        )
                    } else {
                        Cell::Blank
                    }
                })
                .collect()
        };
        let mut rows = Vec::new();
        for (n, session) in layout.sessions.iter().enumerate() {
            if let Some(k) = layout.frame_index(n) {
                rows.push(Row::new(format!("frame '{session}'"), cells(k, 6)));
            }
        }
        if let Some(k) = layout.tool_index() {
            if let Some(t) = &nominal.tool {
                let v = t.to_vec();
                let row = (0..6)
                    .map(|c| match v.get(c) {
                        Some(x) if c < 3 => Cell::Number(Number::new(*x, MM, 4)),
                        Some(x) => Cell::Number(Number::new(*x, DEGREE, 4)),
                        None => Cell::Blank,
                    })
                    .collect();
                rows.push(Row::new("tool, nominal (robot file)", row));
            }
            let label = match id.robot.tool {
                Some(Tool::Point(_)) => "tool (a point), identified",
                _ => "tool, identified",
            };
            rows.push(Row::new(label, cells(k, layout.tool_len)));
        }
        let mut columns = vec![Column::new("", None)];
        columns.extend(
            ["x", "y", "z"]
                .map(|n| Column::new(n, Some(MM)))
                .into_iter()
                .chain(["α", "β", "γ"].map(|n| Column::new(n, Some(DEGREE)))),
        );
        Some((intro, Table { columns, rows }))
    }

    /// The outliers for the report: the worst, and whether they or the noise model are the
    /// finding. None without outliers.
    pub fn outlier_report(&self) -> Option<Outliers> {
        let id = self.id();
        if id.outliers.is_empty() {
            return None;
        }
        let n = id.outliers.len();
        let robust = self.run.options.robust;
        let intro = format!(
            "{n} of {} poses {} a standardized residual beyond {OUTLIER_LIMIT:.0} (‖w‖/√d: the residuals whitened by the a-priori noise model, d = 3 rows for a point, 6 for a frame){}.",
            id.poses,
            plural(n, "has", "have"),
            match (robust, n) {
                (true, 1) => "; the robust fit down-weighted it",
                (true, _) => "; the robust fit down-weighted them",
                (false, 1) => "; it was not down-weighted (--robust would)",
                (false, _) => "; they were not down-weighted (--robust would)",
            }
        );
        let listed = (n > MAX_LISTED_OUTLIERS)
            .then(|| format!("The {MAX_LISTED_OUTLIERS} largest of {n} are listed."));
        let verdict = if self.noise_too_small() {
            Paragraph {
                strong: Some("The noise model is too small.".into()),
                text: format!(
                    " With {n} of {} poses outliers and a variance factor of {}, the poses are not bad: the instrument or the legs are noisier than assumed. Give their real noise (--cmm-noise, --angle-noise, --leg-clearance) rather than down-weighting or re-measuring; a large variance factor with most poses outliers means exactly that.",
                    id.poses,
                    Number::new(id.variance_factor, PLAIN, 1).text()
                ),
            }
        } else {
            Paragraph::plain(format!(
                "Most poses agree with the noise model, so {} the model cannot explain (an occluded marker, a loose reflector, a pose that slipped): re-measure {}{}.",
                plural(n, "this is the pose", "these few are the poses"),
                plural(n, "it", "them"),
                if robust {
                    ""
                } else {
                    ", or down-weight with --robust"
                }
            ))
        };
        Some(Outliers {
            intro,
            table: self.worst_outliers(),
            listed,
            verdict,
        })
    }

    /// The combinations of parameters the data cannot determine, each with its predicted σ
    /// (mm of effect), for a list.
    pub fn undetermined_items(&self) -> Vec<String> {
        self.id()
            .undetermined
            .iter()
            .map(|c| {
                format!(
                    "{} (predicted σ {})",
                    c.describe(),
                    if c.std_mm.is_finite() {
                        format!("{} {} of effect", sig(c.std_mm, 3), MM.symbol)
                    } else {
                        "infinite".into()
                    }
                )
            })
            .collect()
    }

    /// How `--model auto` chose the parts: the rule and the poses left out (the choice's
    /// own [`ModelChoice::sentence`] and [`ModelChoice::table`] say what it chose).
    pub fn choice_explanation(&self) -> Option<String> {
        let choice: &ModelChoice = self.run.model_choice.as_ref()?;
        Some(format!(
            "The parts were chosen by --model auto: each candidate fitted to every pose and cross-validated in {} folds (the pose in row i, counted from 0, in fold i mod {}); its score is the mean of the folds' held-out position rms, its standard error their sample standard deviation over √{}; the candidate chosen is the one with the fewest parameters whose score is within one standard error of the lowest.{}",
            choice.folds,
            choice.folds,
            choice.folds,
            if choice.excluded.is_empty() {
                String::new()
            } else {
                format!(
                    " Left out of every figure as outliers of the robust fit: pose{} {}.",
                    plural(choice.excluded.len(), "", "s"),
                    choice
                        .excluded
                        .iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        ))
    }
}
