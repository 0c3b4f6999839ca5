//! The whole loop on one machine, every part a real program: LinuxCNC (Debian's
//! `linuxcnc-uspace`, its hexapod sample run headless by `common::linuxcnc`) drives a robot
//! whose legs are LinuxCNC's motor commands; hexcal's simulated CMM (`simulate
//! --serve-ippdme`) measures where a true robot with joint, offset, scale and quadratic errors
//! puts its platform for those legs. `hexcal measure` moves it by MDI `G0` and probes it:
//! a calibration plan with the nominal robot deployed, identification, the calibration
//! deployed, and the same accuracy targets measured before and after, `hexcal accuracy` on
//! both.

use hexcal::model::LEGS;

use super::linuxcnc::{available, run};
use super::measure::{SimulatedCmm, serve_with};
use crate::common::cli::Sandbox;
use crate::common::linuxcnc::{self, LinuxCnc, PYTHON, SEND};

const INCH: f64 = 25.4;

/// The accuracy targets about home: ISO 9283's cycles, each target visited once a cycle,
/// so that the repeated visits give RP as well as AP.
fn accuracy_plan(home: [f64; 6], cycles: usize) -> String {
    let offsets = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [8.0, -6.0, 6.0, 0.05, -0.04, 0.08],
        [-8.0, 6.0, -6.0, -0.05, 0.04, -0.08],
        [6.0, 8.0, 4.0, 0.03, 0.06, -0.05],
        [-6.0, -8.0, -4.0, -0.06, -0.03, 0.05],
    ];
    let mut t = String::from("pose,x,y,z,alpha,beta,gamma\n");
    for cycle in 1..=cycles {
        for (k, d) in offsets.iter().enumerate() {
            let p: Vec<String> = (0..6).map(|i| (home[i] + d[i]).to_string()).collect();
            t.push_str(&format!("t{k}c{cycle},{}\n", p.join(",")));
        }
    }
    t
}

/// `hexcal measure` of `plan` with LinuxCNC moving the robot.
fn measure(s: &Sandbox, cmm: &SimulatedCmm, lcnc: &LinuxCnc, robot: &str, plan: &str, out: &str) {
    let move_command = format!(
        "{PYTHON} {SEND} {} G21 G90 G0 X{{x}} Y{{y}} Z{{z}} A{{a}} B{{b}} C{{c}}",
        lcnc.socket().display()
    );
    let features = format!("{out}.features.csv");
    let done = s.run(&[
        "measure",
        "--robot",
        robot,
        "--plan",
        plan,
        "--cmm",
        &cmm.address,
        "--timeout",
        "60",
        "--out",
        out,
        "--features",
        &features,
        "--move-command",
        &move_command,
    ]);
    assert!(
        done.status.success(),
        "measure {plan} failed: {}\nLinuxCNC's driver: {}",
        String::from_utf8_lossy(&done.stderr),
        lcnc.log_text()
    );
}

/// Deploys `robot` into a copy of the headless sample, with the home switches where the
/// nominal robot's legs are at home, and starts LinuxCNC on it writing the robot-state file.
fn deploy_and_start(s: &Sandbox, robot: &str, dir: &str, home_legs: &[f64; LEGS]) -> LinuxCnc {
    let machine = linuxcnc::headless_sample(&s.path(&format!("{dir}-machine")));
    let h = home_legs.map(|x| x.to_string()).join(",");
    run(
        s,
        &[
            "deploy",
            "linuxcnc",
            "--robot",
            robot,
            "--config",
            &machine.to_string_lossy(),
            "--units",
            "inch",
            "--home-legs",
            &h,
            "--out",
            dir,
        ],
    );
    // What a user copies beside a config by hand: its G-code subroutines.
    linuxcnc::copy_dir(
        &s.path(&format!("{dir}-machine/remap_subs")),
        &s.path(&format!("{dir}/remap_subs")),
    );
    let env = [
        (
            "HEXCAL_LCNC_STATE",
            s.path("state").to_string_lossy().into_owned(),
        ),
        ("HEXCAL_LCNC_HOME_READINGS", h),
        ("HEXCAL_LCNC_MM_PER_UNIT", INCH.to_string()),
    ];
    LinuxCnc::start(&s.path(&format!("{dir}/hexapod.ini")), &s.path("."), &env)
        .unwrap_or_else(|e| panic!("LinuxCNC did not come up on {dir}: {e}"))
}

fn json(s: &Sandbox, name: &str) -> serde_json::Value {
    serde_json::from_str(&s.read_string(name)).unwrap()
}

#[test]
fn a_robot_calibrated_through_linuxcnc_lands_at_its_targets_after_deploying() {
    if !available("the whole loop through LinuxCNC") {
        return;
    }
    let s = Sandbox::new();
    let nominal = crate::common::fixtures::sspm_path();
    let nominal_arg = nominal.to_string_lossy().into_owned();
    let sspm = hexcal::io::read_robot(&nominal).unwrap().robot;
    let home_legs = sspm.commanded_legs(&sspm.home);
    let cmm = serve_with(
        &s.path("cmm"),
        &s.path("state"),
        11,
        &["--scale-error", "300ppm", "--quadratic-error", "2e-6"],
    );
    run(
        &s,
        &[
            "plan",
            "--robot",
            &nominal_arg,
            "--poses",
            "36",
            "--seed",
            "2",
            // A box whose straight moves LinuxCNC can make (its G0 goes along the line in
            // pose space; the default box's far poses are refused on the way).
            "--box",
            "15,12,6,8",
            "--out",
            "plan.csv",
        ],
    );
    s.write("targets.csv", accuracy_plan(sspm.home.to_array(), 3));

    let lcnc = deploy_and_start(&s, &nominal_arg, "nominal", &home_legs);
    measure(&s, &cmm, &lcnc, &nominal_arg, "plan.csv", "calibration.csv");
    measure(&s, &cmm, &lcnc, &nominal_arg, "targets.csv", "before.csv");
    drop(lcnc);

    run(
        &s,
        &[
            "identify",
            "--robot",
            &nominal_arg,
            "--measurements",
            "calibration.csv",
            "--model",
            "joints,scale,quadratic",
            "--out-robot",
            "cal.toml",
            "--json",
            "identify.json",
        ],
    );
    let residual = json(&s, "identify.json")["after"]["rms_position_mm"]
        .as_f64()
        .unwrap();

    let lcnc = deploy_and_start(&s, "cal.toml", "calibrated", &home_legs);
    measure(&s, &cmm, &lcnc, "cal.toml", "targets.csv", "after.csv");
    drop(lcnc);

    for m in ["before", "after"] {
        run(
            &s,
            &[
                "accuracy",
                "--measurements",
                &format!("{m}.csv"),
                "--json",
                &format!("{m}.json"),
            ],
        );
    }
    let (before, after) = (json(&s, "before.json"), json(&s, "after.json"));
    let figure = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    let rp = |v: &serde_json::Value| {
        v["poses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["rp_mm"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    eprintln!(
        "whole loop through LinuxCNC: mean AP {:.4} mm before, {:.4} mm after (worst {:.4} / {:.4} mm), RP {:.4} / {:.4} mm, identification residual {residual:.4} mm rms",
        figure(&before, "mean_ap_mm"),
        figure(&after, "mean_ap_mm"),
        figure(&before, "worst_ap_mm"),
        figure(&after, "worst_ap_mm"),
        rp(&before),
        rp(&after),
    );
    assert_eq!(after["poses"].as_array().unwrap().len(), 5);
    assert!(
        figure(&before, "mean_ap_mm") > 10.0 * figure(&after, "mean_ap_mm"),
        "deploying did not help: {before} / {after}"
    );
    // At the model's residual: what is left is the clearance and the CMM's noise, which
    // the identification could not remove either.
    assert!(
        figure(&after, "mean_ap_mm") < 3.0 * residual,
        "after deploying {} mm mean AP, the model's residual {residual} mm",
        figure(&after, "mean_ap_mm")
    );
}
