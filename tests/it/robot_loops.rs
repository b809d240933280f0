//! The loops that drive a robot, with an arm from its URDF: the
//! teleoperation preview and the task studies. A two-link arm the test
//! writes with the built-in PR2's planar link lengths and joint limits must
//! drive as the built-in arm does; rings are placed where the arm reaches
//! every target, nearest first; the real SO-101 runs `task` and `teleop`.

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

use warpbench::fit::{Mapping, Point, Traditional};
use warpbench::io::urdf::parse_description;
use warpbench::robot::choice::Robot;
use warpbench::robot::planar;
use warpbench::robot::reach_check::{BuiltinPr2, ReachCheck};
use warpbench::robot::urdf::{Chain, ChainSpec};
use warpbench::task::TaskSpec;
use warpbench::task::ring::{PLACEMENT_STEP_M, check_reachable, place_rings};
use warpbench::teleop::chain_arm::ChainArm;
use warpbench::teleop::{drive, drive_arm};

use crate::support::{arg, stderr, warpbench};
use crate::urdf::shared_robots;

/// The built-in planar PR2 as a URDF: a shoulder about z with the pan
/// joint's limits (forward is `q = 0` in REP 103, the planar arm's π/2),
/// an elbow about z with the planar elbow's limits, 0.5 m and 0.321 m links.
pub(crate) fn planar_pr2_urdf() -> String {
    let [s0, s1] = planar::SHOULDER_LIMITS_RAD.map(|a| a - FRAC_PI_2);
    let [e0, e1] = planar::ELBOW_LIMITS_RAD;
    format!(
        r#"<?xml version="1.0"?>
<robot name="planar_pr2">
  <link name="base"/><link name="upper_arm"/><link name="forearm"/><link name="hand"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper_arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="{s0}" upper="{s1}" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="{}  0 0"/><axis xyz="0 0 1"/><limit lower="{e0}" upper="{e1}" effort="1" velocity="1"/></joint>
  <joint name="wrist" type="fixed"><parent link="forearm"/><child link="hand"/>
    <origin xyz="{} 0 0"/></joint>
</robot>"#,
        planar::UPPER_ARM_M,
        planar::FOREARM_M
    )
}

fn planar_pr2_chain() -> Arc<Chain> {
    Arc::new(
        Chain::from_description(
            &parse_description(&planar_pr2_urdf()).unwrap(),
            &ChainSpec::default(),
        )
        .unwrap(),
    )
}

/// A hand path (120 Hz) inside the planar arm's reach, then out past it
/// and back: a loop about (0.1, 0.5) m, a reach to 0.95 m, the loop again.
fn hand_path() -> Vec<Point> {
    let mut path = Vec::new();
    for k in 0..1200 {
        let a = std::f64::consts::TAU * f64::from(k) / 600.0;
        path.push(Point::new(
            0.1 + 0.15 * a.cos(),
            0.5 + 0.1 * (2.0 * a).sin(),
        ));
    }
    let (from, to) = (path[path.len() - 1], Point::new(0.0, 0.95));
    for k in 0..240 {
        let t = f64::from(k) / 239.0;
        let s = if t < 0.5 { 2.0 * t } else { 2.0 - 2.0 * t };
        path.push(from + (to - from) * s);
    }
    let again = path[..1200].to_vec();
    path.extend(again);
    path
}

/// The written arm driven through the loop equals the built-in arm: the
/// same hand and joints where both reach their commands (the solver's
/// 0.1 mm against the closed form), the same commands flagged away from the
/// edge of reach.
#[test]
fn a_written_planar_arm_drives_as_the_built_in_pr2() {
    let chain = planar_pr2_chain();
    let identity = Mapping::Traditional(Traditional {
        scale: 1.0,
        offset_m: [0.0, 0.0],
    });
    let human = hand_path();
    let rate_hz = warpbench::SAMPLE_RATE_HZ;
    let built_in = drive(&identity, &human, rate_hz);
    let written = drive_arm(
        |first| ChainArm::at_rest(chain.clone(), first),
        &identity,
        &human,
        rate_hz,
    );
    assert_eq!(built_in.len(), written.len());
    let mut compared = 0;
    let mut worst_m: f64 = 0.0;
    let mut worst_rad: f64 = 0.0;
    let mut flagged = 0;
    for (i, (b, w)) in built_in.iter().zip(&written).enumerate() {
        assert_eq!(b.commanded_m, w.commanded_m);
        let distance_m = b.commanded_m.coords.norm();
        if (distance_m - planar::ARM_M).abs() > 2e-3 {
            assert_eq!(
                b.clamped, w.clamped,
                "sample {i}, command at {distance_m:.4} m"
            );
        }
        flagged += usize::from(w.clamped);
        // Settled from any flagged stretch: 0.5 s of reached commands.
        let settled = i >= 60
            && built_in[i - 60..=i]
                .iter()
                .zip(&written[i - 60..=i])
                .all(|(b, w)| !b.clamped && !w.clamped);
        if settled {
            worst_m = worst_m.max((b.reached_m - w.reached_m).norm());
            // The same joints: the shoulder a quarter turn apart (REP 103's
            // forward is the planar arm's π/2), the elbow the same.
            let shoulder = w.joints_rad[0] + FRAC_PI_2 - b.joints_rad[0];
            let elbow = w.joints_rad[1] - b.joints_rad[1];
            worst_rad = worst_rad.max(shoulder.abs()).max(elbow.abs());
            compared += 1;
        }
    }
    assert!(flagged > 20, "the reach past 0.821 m is flagged: {flagged}");
    assert!(compared > 2000, "{compared} samples compared");
    assert!(
        worst_m < 3e-4,
        "the written arm's hand is {:.3} mm from the built-in's",
        worst_m * 1e3
    );
    // Near the straight arm the solver's 0.1 mm residual is a few mrad of elbow.
    assert!(worst_rad < 3e-3, "joints {worst_rad} rad apart");
    eprintln!(
        "written planar PR2 vs built-in in the loop: {:.3} mm, {worst_rad:.1e} rad over {compared} samples",
        worst_m * 1e3
    );
}

/// Rings about a centre the arm cannot serve (at the PR2's shoulder) are
/// moved to the nearest centre on the grid where every target is reached:
/// that centre passes the check, and no grid centre nearer does.
#[test]
fn rings_are_placed_at_the_nearest_centre_that_fits() {
    let spec = TaskSpec::default();
    let preferred = Point::new(0.05, 0.2);
    assert!(check_reachable(&spec, preferred, &BuiltinPr2).is_err());
    let placed = place_rings(&spec, preferred, &BuiltinPr2).unwrap();
    check_reachable(&spec, placed, &BuiltinPr2).unwrap();
    let offset = (placed - preferred) / PLACEMENT_STEP_M;
    assert!(
        (offset.x - offset.x.round()).abs() < 1e-9 && (offset.y - offset.y.round()).abs() < 1e-9,
        "on the grid: {offset}"
    );
    let steps = offset.norm().ceil() as i64;
    let mut nearer = 0;
    for i in -steps..=steps {
        for j in -steps..=steps {
            let d2 = (i * i + j * j) as f64;
            if d2 >= offset.norm_squared() - 1e-6 {
                continue;
            }
            let centre = preferred + nalgebra::Vector2::new(i as f64, j as f64) * PLACEMENT_STEP_M;
            assert!(
                check_reachable(&spec, centre, &BuiltinPr2).is_err(),
                "{centre} is nearer than {placed} and fits"
            );
            nearer += 1;
        }
    }
    assert!(nearer > 100, "{nearer} nearer centres checked");
    // A centre that already fits stays.
    let fits = Point::new(0.15, 0.52);
    assert_eq!(place_rings(&spec, fits, &BuiltinPr2).unwrap(), fits);
    // Rings no centre can serve: the preferred centre's error.
    let huge = TaskSpec {
        amplitudes_m: vec![2.0],
        ..TaskSpec::default()
    };
    let error = place_rings(&huge, fits, &BuiltinPr2)
        .unwrap_err()
        .to_string();
    assert!(error.contains("beyond the arm's reach"), "{error}");
}

/// `task --urdf` with the real SO-101: the rings go where the SO-101
/// reaches every target (the demo's robot paths lie beyond its 0.37 m),
/// the report names the robot; a centre given out of reach is refused with
/// the limit named and nothing written.
#[test]
fn task_with_the_so101_places_its_rings_in_reach() {
    let Some(robots) = shared_robots() else {
        return;
    };
    let urdf = robots.join("so101/so101_new_calib.urdf");
    let out = warpbench([
        "task",
        "--urdf",
        arg(&urdf),
        "--subject",
        "01",
        "--model",
        "similarity",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let model = &value["operator_model"];
    assert!(
        model["robot"].as_str().unwrap().contains("gripper_link"),
        "{model}"
    );
    let centre = &model["ring_centres_m"]["01"];
    let centre = Point::new(centre[0].as_f64().unwrap(), centre[1].as_f64().unwrap());
    let chain = Robot::Chain(Arc::new(
        warpbench::io::urdf::load_chain(&urdf, &ChainSpec::default()).unwrap(),
    ));
    check_reachable(&TaskSpec::default(), centre, &chain).unwrap();
    assert!(
        centre.coords.norm() < 0.374,
        "{centre} inside the SO-101's reach"
    );
    let trials = value["subjects"]["01"]["similarity"]["conditions"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(trials, 6, "every condition ran");
    assert!(ReachCheck::<Point>::robot_name(&chain).contains("so101"));

    let dir = tempfile::tempdir().unwrap();
    let written = dir.path().join("tasks");
    let refused = warpbench([
        "task",
        "--urdf",
        arg(&urdf),
        "--subject",
        "01",
        "--centre-m",
        "0,0.6",
        "--out",
        arg(&written),
    ]);
    assert!(!refused.status.success());
    let message = stderr(&refused);
    assert!(
        message.contains("not reachable") && message.contains("beyond the arm's reach of 0.37"),
        "{message}"
    );
    assert!(!written.exists() || std::fs::read_dir(&written).unwrap().next().is_none());
}

/// `teleop --urdf` with the written planar PR2 reports what the built-in
/// arm does (the same recording, test and models) within the solver's
/// tolerance; with the SO-101, whose reach is under half the demo's robot
/// paths, nearly every command is flagged.
#[test]
fn teleop_with_a_urdf_arm_reports_its_tracking() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("planar_pr2.urdf");
    std::fs::write(&urdf, planar_pr2_urdf()).unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "teleop",
            "--recording",
            "s01_m1_v1",
            "--model",
            "affine",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = warpbench(args);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["models"]["affine"]
            .clone()
    };
    let built_in = run(&[]);
    let written = run(&["--urdf", arg(&urdf)]);
    let number = |v: &serde_json::Value, key: &str| v[key]["median"].as_f64().unwrap();
    for key in ["tracking_error_m", "centred_tracking_error_m"] {
        let (b, w) = (number(&built_in, key), number(&written, key));
        assert!((b - w).abs() < 5e-4, "{key}: built-in {b}, written {w}");
    }
    let clamped = |v: &serde_json::Value| v["clamped_fraction"].as_f64().unwrap();
    assert!(
        (clamped(&built_in) - clamped(&written)).abs() < 0.005,
        "{built_in} vs {written}"
    );
    assert_eq!(
        written["peak_joint_speed_rad_s"].as_array().unwrap().len(),
        2
    );
    let Some(robots) = shared_robots() else {
        return;
    };
    let so101 = run(&["--urdf", arg(&robots.join("so101/so101_new_calib.urdf"))]);
    assert!(clamped(&so101) > 0.9, "{so101}");
    assert_eq!(so101["peak_joint_speed_rad_s"].as_array().unwrap().len(), 5);
}

/// The window's loop drives the robot it is given: the written planar PR2
/// comes to rest on a pointer's command with the built-in arm's elbow and
/// hand (0.3 mm), its joints drawn through the elbow.
#[cfg(feature = "gui")]
#[test]
fn the_window_loop_drives_a_urdf_arm() {
    use std::time::{Duration, Instant};
    use warpbench::gui::teleop_loop::{LoopInput, TeleopLoop};
    let looper = TeleopLoop::spawn(|| {}).unwrap();
    looper.send(LoopInput::Robot(Robot::Chain(planar_pr2_chain())));
    looper.send(LoopInput::Mapping(Some(Mapping::Traditional(
        Traditional {
            scale: 1.0,
            offset_m: [0.0, 0.0],
        },
    ))));
    let hand = Point::new(0.2, 0.55);
    looper.send(LoopInput::Hand(hand));
    let start = Instant::now();
    let state = loop {
        let state = looper.state();
        if state.inputs_taken >= 3 && state.reached_m.is_some_and(|r| (r - hand).norm() < 2e-4) {
            break state;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the arm did not reach the command: {state:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(!state.clamped);
    let q = planar::inverse_kinematics(hand).unwrap();
    let expected = [Point::origin(), planar::elbow_m(q), hand];
    assert_eq!(state.arm_m.len(), 3, "{:?}", state.arm_m);
    for (drawn, expected) in state.arm_m.iter().zip(expected) {
        assert!((drawn - expected).norm() < 3e-4, "{drawn} vs {expected}");
    }
    assert_eq!(state.joints_rad.len(), 2);
}

/// Reads `dir/name.mcap`.
fn session(dir: &std::path::Path, name: &str) -> warpbench::session::Session {
    warpbench::io::mcap::read_session(&dir.join(format!("{name}.mcap"))).unwrap()
}

/// `simulate --urdf` with the written planar PR2 (the motions at full size:
/// its reach is the PR2's) and the SO-101 (shrunk into its reach): every
/// point of the placed motions is reached by the arm's inverse kinematics;
/// after the approach the arm's hand follows the placed motion within
/// 3 mm times the scale (its controller's lag); the joint states are the
/// description's joints, within their limits, and their forward kinematics
/// is the robot stream; the truth is the built-in study's placed.
#[test]
fn simulate_places_the_motions_in_the_arms_reach() {
    use warpbench::robot::motions::recorded_motions;
    use warpbench::sim::chain::Placement;
    let dir = tempfile::tempdir().unwrap();
    let planar_urdf = dir.path().join("planar_pr2.urdf");
    std::fs::write(&planar_urdf, planar_pr2_urdf()).unwrap();
    let mut arms = vec![(planar_urdf, 1.0)];
    if let Some(robots) = shared_robots() {
        arms.push((robots.join("so101/so101_new_calib.urdf"), 0.46));
    }
    let name = "s01_m3_v1";
    let common = ["simulate", "--subjects", "1", "--only", name, "--out"];
    let built_in = dir.path().join("built_in");
    let out = warpbench(common.iter().copied().chain([arg(&built_in)]));
    assert!(out.status.success(), "{}", stderr(&out));
    let truth = |dir: &std::path::Path| -> Vec<[f64; 2]> {
        let t: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("truth.json")).unwrap()).unwrap();
        serde_json::from_value(t["subjects"]["01"]["robot_m"].clone()).unwrap()
    };
    let motions = recorded_motions();
    for (urdf, about_scale) in arms {
        let chain = warpbench::io::urdf::load_chain(&urdf, &ChainSpec::default()).unwrap();
        let placement = Placement::find(&chain, &motions).unwrap();
        assert!(
            (placement.scale - about_scale).abs() < 0.03,
            "{}: {placement:?}",
            urdf.display()
        );
        let mut warm = chain.home();
        for motion in &motions {
            let path = motion.path();
            for k in 0..=(motion.duration_s / 0.1) as usize {
                let p = placement.place(path.hand_at(k as f64 * 0.1));
                let outside = ReachCheck::<Point>::outside(&chain, p, &mut warm);
                assert!(
                    outside.is_none(),
                    "motion {} at {p:?}: {outside:?}",
                    motion.id
                );
            }
        }
        let out_dir = dir.path().join(chain.robot_name.clone());
        let out = warpbench(
            common
                .iter()
                .copied()
                .chain([arg(&out_dir), "--urdf", arg(&urdf)]),
        );
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("at {:.3} of the PR2's size", placement.scale)),
            "{}",
            stderr(&out)
        );
        let simulated = session(&out_dir, name);
        let motion = motions.iter().find(|m| m.id == "3").unwrap();
        let path = motion.path();
        let first_ns = simulated.robot[0].stamp_ns;
        let mut lag_m: f64 = 0.0;
        for p in &simulated.robot {
            let t_s = (p.stamp_ns - first_ns) as f64 * 1e-9 - warpbench::sim::APPROACH_S;
            if t_s > 0.5 {
                let placed = placement.place(path.hand_at(t_s));
                lag_m = lag_m.max((placed - p.position_m).norm());
            }
        }
        assert!(
            lag_m < 3e-3 * placement.scale,
            "{}: {lag_m} m",
            chain.robot_name
        );
        let joints = simulated.joints.as_ref().unwrap();
        let names: Vec<&str> = chain.dofs.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(joints.names, names);
        for (stamp, q) in joints.stamps_ns.iter().zip(&joints.positions_rad) {
            let hand = simulated
                .robot
                .iter()
                .find(|p| p.stamp_ns == *stamp)
                .unwrap();
            let fk = chain.polyline_planar_m(q);
            let gap_m = (fk[fk.len() - 1] - hand.position_m).norm();
            assert!(gap_m < 1e-5, "{} at {stamp}: {gap_m} m", chain.robot_name);
            for (d, v) in chain.dofs.iter().zip(q) {
                assert_eq!(d.clamp(*v), *v, "{}: {v} past its limits", d.name);
            }
        }
        for (pr2, arm) in truth(&built_in).iter().zip(truth(&out_dir)) {
            let p = placement.place(Point::new(pr2[0], pr2[1]));
            assert!((p.x - arm[0]).abs() < 1e-12 && (p.y - arm[1]).abs() < 1e-12);
        }
    }
}

/// A command that is not finite (a mapping's overflow) is no motion: the
/// built-in arm and an arm from its URDF hold their joints, finite, and
/// flag it; the next finite command drives them again.
#[test]
fn a_non_finite_command_is_held_and_flagged() {
    use warpbench::teleop::{Arm, DrivenArm};
    let start = Point::new(0.1, 0.5);
    let mut built_in = Arm::at_rest(start);
    let mut chain = ChainArm::at_rest(planar_pr2_chain(), start);
    for bad in [
        Point::new(f64::NAN, 0.4),
        Point::new(f64::INFINITY, 0.4),
        Point::new(0.1, f64::NEG_INFINITY),
    ] {
        let (before_b, before_c) = (built_in.joints_rad(), chain.joints_rad());
        built_in.command(bad, Some(120.0));
        built_in.run_ticks(8);
        DrivenArm::command(&mut chain, bad, Some(120.0));
        chain.run_ticks(8);
        assert!(built_in.clamped() && chain.clamped());
        assert_eq!(built_in.joints_rad(), before_b);
        let moved: f64 = chain
            .joints_rad()
            .iter()
            .zip(&before_c)
            .map(|(a, b)| (a - b).abs())
            .sum();
        assert!(moved < 1e-9, "{moved}");
        assert!(built_in.reached_m().coords.iter().all(|c| c.is_finite()));
        assert!(chain.reached_m().coords.iter().all(|c| c.is_finite()));
    }
    let next = Point::new(0.2, 0.5);
    built_in.command(next, None);
    DrivenArm::command(&mut chain, next, None);
    built_in.run_ticks(3000);
    chain.run_ticks(3000);
    assert!(!built_in.clamped() && !chain.clamped());
    assert!((built_in.reached_m() - next).norm() < 1e-3);
    assert!((chain.reached_m() - next).norm() < 1e-3);
}
