//! The candidates of `--model auto` for a data set (which parts the data could use at all)
//! and the parameters each fits, the count the one-standard-error rule compares.

use crate::calib::setup::{Layout, ModelParts};
use crate::measurement::{DEFAULT_SESSION, MeasuredKind, Measurement, sessions};
use crate::model::Robot;

/// The candidates for `data` (docs/FORMATS.md, "Model choice"): `joints` always, `scale`, and
/// `quadratic` only with `scale`; `base-frame` and `tool`, each alone and together, only
/// when the data are points or carry a session column (a session other than `default`, the
/// key of a file without the column). A CMM's frames are in the base frame already, with no
/// target to place: frames and a tool would only add gauge directions there.
pub fn candidates(data: &[Measurement]) -> Vec<ModelParts> {
    let points = data.first().is_some_and(|m| m.kind == MeasuredKind::Point);
    let instruments = points || sessions(data).iter().any(|s| s != DEFAULT_SESSION);
    let legs = [(false, false), (true, false), (true, true)];
    let setups: &[(bool, bool)] = if instruments {
        &[(false, false), (true, false), (false, true), (true, true)]
    } else {
        &[(false, false)]
    };
    setups
        .iter()
        .flat_map(|&(base_frame, tool)| {
            legs.iter().map(move |&(scale, quadratic)| ModelParts {
                scale,
                quadratic,
                base_frame,
                tool,
            })
        })
        .collect()
}

/// The parameters a candidate fits on `data`: the columns of its [`Layout`] less the gauge
/// directions its frames and tool fix, i.e. the count the solver works in (the `n` of
/// "rank r/n"). A frame or tool the joints could have absorbed thus costs nothing it does
/// not add.
pub fn parameters(start: &Robot, parts: ModelParts, data: &[Measurement]) -> usize {
    Layout::for_data(parts, data).free_len(start)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_and_tool_are_candidates_only_for_instruments() {
        let nominal = crate::sspm_robot();
        let exp =
            crate::sim::simulate_experiment(&nominal, crate::sim::SimOptions::default(), 1, 13, 0)
                .unwrap();
        let mut data = exp.calibration_measurements();
        let c = candidates(&data);
        assert_eq!(c.len(), 3);
        assert!(c.iter().all(|p| !p.registers()));
        assert!(c.iter().all(|p| p.scale || !p.quadratic));
        assert_eq!(parameters(&nominal, c[2], &data), 54);
        data[0].session = "tracker at the door".into();
        let c = candidates(&data);
        assert_eq!(c.len(), 12);
        assert!(c.contains(&ModelParts::ALL));
        // Two sessions' frames (12) less the base joints' rigid motions (6).
        let frames = ModelParts {
            base_frame: true,
            ..Default::default()
        };
        assert_eq!(parameters(&nominal, frames, &data), 48);
    }
}
