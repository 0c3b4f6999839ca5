//! The Analysis tab's accuracy section: a measurement of commanded targets imported, an
//! earlier one beside it to compare, the figures as `hexcal accuracy` prints them, and both
//! kept by a session.

use egui_kittest::kittest::Queryable;
use hexcal::ui::request::Dialog;
use hexcal::ui::state::Workbench;

use crate::common::cli::{Sandbox, assert_success, text};
use crate::common::ui::{click_tab, demo_app, harness};

/// Three targets about the demo robot's home, each measured twice, `off_mm` from where
/// they were sent (a different direction per target) and `jitter_mm` apart between cycles.
fn measurement(off_mm: f64, jitter_mm: f64) -> String {
    let mut t = String::from(
        "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,alpha,beta,gamma\n",
    );
    let targets = [
        [0.0, 0.0, 100.0, 0.0, 0.0, 0.0],
        [5.0, -3.0, 104.0, 0.02, 0.0, -0.03],
        [-4.0, 6.0, 96.0, 0.0, -0.04, 0.05],
    ];
    for cycle in 0..2 {
        let j = if cycle == 0 { jitter_mm } else { -jitter_mm };
        for (k, c) in targets.iter().enumerate() {
            let mut m = *c;
            m[k] += off_mm + j;
            m[3 + k] += 2e-4;
            let cells: Vec<String> = c.iter().chain(m.iter()).map(f64::to_string).collect();
            t.push_str(&format!("t{k}c{cycle},{}\n", cells.join(",")));
        }
    }
    t
}

fn summary_line(s: &Sandbox, file: &str) -> String {
    let out = s.run(&["accuracy", "--measurements", file]);
    assert_success(&out);
    text(&out.stdout)
        .lines()
        .last()
        .unwrap_or_default()
        .to_string()
}

#[test]
fn an_accuracy_measurement_shows_what_hexcal_accuracy_prints_beside_the_earlier_one() {
    let s = Sandbox::new();
    s.write("before.csv", measurement(0.25, 0.002));
    s.write("after.csv", measurement(0.0015, 0.0005));
    let cli_after = summary_line(&s, "after.csv");
    let cli_before = summary_line(&s, "before.csv");
    assert!(cli_after.starts_with("mean AP 1.5"), "{cli_after}");

    let mut h = harness(demo_app());
    h.run();
    click_tab(&mut h, "Analysis");
    assert!(
        h.query_by_label_contains("No accuracy measurement yet")
            .is_some(),
        "the section says what to do first"
    );
    h.state_mut()
        .dialog_chosen(Dialog::ImportAccuracy, &[s.path("after.csv")]);
    h.run();
    assert!(
        h.query_by_label(&cli_after).is_some(),
        "the window does not show '{cli_after}'"
    );
    // Each figure of the command line's table is a cell of the window's.
    let out = s.run(&["accuracy", "--measurements", "after.csv"]);
    let table = text(&out.stdout);
    for line in table.lines().filter(|l| l.starts_with('t')) {
        for figure in line.split_whitespace().skip(2) {
            assert!(
                h.query_all_by_label(figure).next().is_some(),
                "the window lacks {figure} of '{line}'"
            );
        }
    }
    h.state_mut()
        .dialog_chosen(Dialog::ImportAccuracyEarlier, &[s.path("before.csv")]);
    h.run();
    assert!(
        h.query_by_label_contains(&cli_before).is_some(),
        "the earlier measurement's summary '{cli_before}' is not shown"
    );
    assert!(h.query_by_label("Compare with earlier…").is_some());

    // A bad file is one message naming it, and what was shown stays.
    s.write(
        "legs.csv",
        "pose,l1,l2,l3,l4,l5,l6\n1,100,100,100,100,100,100\n",
    );
    h.state_mut()
        .dialog_chosen(Dialog::ImportAccuracy, &[s.path("legs.csv")]);
    h.run();
    let last = h.state().wb.notes.items.last().unwrap().text.clone();
    assert!(
        last.contains("legs.csv") && last.contains("cmd_x"),
        "{last}"
    );
    assert!(h.query_by_label(&cli_after).is_some());

    // A session keeps both.
    let session = s.path("a.hexcal.json");
    h.state_mut().wb.save_session(&session).unwrap();
    let mut other = Workbench::demo();
    other.load_session(&session).unwrap();
    let a = other
        .analysis
        .accuracy
        .as_ref()
        .expect("the measurement is back");
    let e = other
        .analysis
        .accuracy_earlier
        .as_ref()
        .expect("the earlier one too");
    assert_eq!(
        hexcal::present::analyses::accuracy_summary(&a.result),
        cli_after
    );
    assert_eq!(
        hexcal::present::analyses::accuracy_summary(&e.result),
        cli_before
    );
}
