//! Jogging about a pivot (issue 24) through the Jog tab: the pivot typed into its fields,
//! α, β, γ stepped with the "+" buttons in base and in platform axes, the pivot point kept
//! still in the base frame, and the pivot and the axes kept by a session (and an older
//! session without them loaded with the defaults).
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use std::path::Path;

use eframe::egui::accesskit::Role;
use egui_kittest::kittest::{By, Queryable};
use hexcal::model::Axes;
use hexcal::ui::state::Workbench;
use hexcal::ui::state::session::Session;
use nalgebra::Vector3;

use crate::common::ui::{H, demo_app, harness};

/// The jog grid's rows α, β, γ (after x, y, z); each has a "−" and a "+" button.
const ALPHA: usize = 3;
const BETA: usize = 4;
const GAMMA: usize = 5;

fn click_plus(h: &mut H, row: usize) {
    h.query_all_by_label("+")
        .nth(row)
        .expect("a + button per jog row")
        .click();
    h.run();
}

/// Sets the pivot field `name` ("x", "y", "z") as assistive technology would.
fn set_pivot(h: &mut H, name: &str, value: f64) {
    h.get(
        By::new()
            .role(Role::SpinButton)
            .label(format!("pivot {name}").as_str()),
    )
    .set_value_accesskit(value);
    h.run();
}

#[test]
fn jogging_alpha_about_a_pivot_keeps_the_pivot_still_and_the_session_keeps_it() {
    let mut h = harness(demo_app());
    let home = h.state().wb.jog.pose;
    assert_eq!(
        h.state().wb.jog.pivot,
        Vector3::zeros(),
        "the demo robot has no tool: the pivot starts at the platform origin"
    );
    let pivot = Vector3::new(20.0, -10.0, 30.0);
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        set_pivot(&mut h, name, pivot[k]);
    }
    assert_eq!(h.state().wb.jog.pivot, pivot);
    assert_eq!(
        h.state().wb.jog.pose,
        home,
        "moving the pivot moves nothing"
    );
    let fixed = home.point_in_base(&pivot);

    let mut worst: f64 = 0.0;
    let mut last = home;
    for (axes, label) in [(Axes::Base, "Base"), (Axes::Platform, "Platform / tool")] {
        h.get(By::new().label(label).role(Role::Button)).click();
        h.run();
        assert_eq!(h.state().wb.jog.axes, axes);
        // Three 1° steps of α (the default step is 1 mm / 1°), then one of β and of γ.
        for row in [ALPHA, ALPHA, ALPHA, BETA, GAMMA] {
            click_plus(&mut h, row);
            let wb = &h.state().wb;
            assert!(wb.jog.message.is_none(), "{:?}", wb.jog.message);
            let p = wb.jog.pose;
            assert!(
                (p.angles - last.angles).norm() > 0.5f64.to_radians(),
                "the platform turned"
            );
            worst = worst.max((p.point_in_base(&pivot) - fixed).norm());
            // The legs and the limits follow the pose as before.
            assert_eq!(wb.jog.legs, wb.robot().unwrap().commanded_legs(&p));
            last = p;
        }
    }
    eprintln!("the pivot moved at most {worst:.1e} mm over 10 turn steps");
    assert!(worst < 1e-9, "the pivot moved {worst} mm");
    // The pose fields show the pivot frame: x of the first field is the pivot's x in base.
    let x_field = h.get_all_by_role(Role::SpinButton).next().unwrap().value();
    assert_eq!(x_field, Some(format!("{:.3}", fixed.x)));

    // The session keeps the pivot and the axes.
    let text = serde_json::to_string(&h.state().wb.session()).unwrap();
    let origin = Path::new("pivot.hexcal.json");
    let mut other = Workbench::demo();
    other
        .apply_session(Session::parse(&text, origin).unwrap(), origin)
        .unwrap();
    assert_eq!(other.jog.pivot, pivot);
    assert_eq!(other.jog.axes, Axes::Platform);

    // A session from before they were kept loads with the defaults.
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    let map = old.as_object_mut().unwrap();
    assert!(map.remove("jog_pivot_mm").is_some());
    assert!(map.remove("jog_axes").is_some());
    let mut before = Workbench::demo();
    before.jog.axes = Axes::Platform;
    before
        .apply_session(Session::parse(&old.to_string(), origin).unwrap(), origin)
        .unwrap();
    assert_eq!(before.jog.pivot, Vector3::zeros());
    assert_eq!(before.jog.axes, Axes::Base);

    // An unknown axes name is refused, naming the key.
    old.as_object_mut()
        .unwrap()
        .insert("jog_axes".into(), "tool".into());
    let err = Workbench::demo()
        .apply_session(Session::parse(&old.to_string(), origin).unwrap(), origin)
        .unwrap_err()
        .to_string();
    assert!(err.contains("jog_axes"), "{err}");
}
