//! The synthetic study (issue 3): a planar PR2 arm performing the eight
//! motions and synthetic subjects mimicking it, written as sessions with
//! ground truth. Pure and deterministic: the same seed, the same sessions.

pub mod motions;
pub mod pr2;
pub mod subject;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::fit::Point;
use crate::fit::grid::{Grid, GridSpec};
use crate::session::{JointStates, Session, SessionMeta, StampedPoint};
pub use motions::{Motion, MotionPath, Speed, motions, recorded_motions};
pub use subject::SubjectParams;

/// Viewings of each motion per subject.
pub const VIEWINGS: u32 = 2;
/// Default seed of `simulate` and of the built-in demo study.
pub const DEFAULT_SEED: u64 = 2012;
/// Default number of subjects (the paper's nine).
pub const DEFAULT_SUBJECTS: usize = 9;
/// Joint states are recorded with every n-th hand sample.
const JOINT_DECIMATION: usize = 10;

/// A study's generator settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimOptions {
    pub seed: u64,
    pub subjects: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            subjects: DEFAULT_SUBJECTS,
        }
    }
}

/// SplitMix64 finaliser: independent streams from (seed, labels).
fn mix(seed: u64, labels: &[u64]) -> u64 {
    let mut z = seed;
    for &label in labels {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15).wrapping_add(label);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

fn gaussian(rng: &mut impl Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// Subject ids `01`, `02`, …
pub fn subject_id(index: usize) -> String {
    format!("{:02}", index + 1)
}

/// The study's subjects.
pub fn subjects(options: &SimOptions) -> Vec<SubjectParams> {
    (0..options.subjects)
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(mix(options.seed, &[1, i as u64]));
            SubjectParams::random(subject_id(i), &mut rng)
        })
        .collect()
}

/// One planned recording of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedRecording {
    /// File stem, e.g. `s01_m3_v2`.
    pub name: String,
    pub subject: usize,
    pub motion: Motion,
    pub viewing: u32,
}

/// Every recording of the study: subjects × motions 1–7 × viewings, sorted by name.
pub fn plan(options: &SimOptions) -> Vec<PlannedRecording> {
    let motions = recorded_motions();
    let mut out = Vec::new();
    for subject in 0..options.subjects {
        for motion in &motions {
            for viewing in 1..=VIEWINGS {
                out.push(PlannedRecording {
                    name: format!("s{}_m{}_v{}", subject_id(subject), motion.id, viewing),
                    subject,
                    motion: motion.clone(),
                    viewing,
                });
            }
        }
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// Smooth 0 → 1 over `[0, 1]`.
fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Seconds of the learning transient at the start.
const LEARNING_S: f64 = 20.0;
/// Seconds the robot takes from its rest pose to the start of the path.
pub const APPROACH_S: f64 = 2.0;
/// The robot hand's rest position, robot frame, metres.
const REST_HAND_M: Point = Point::new(0.3, 0.3);

/// Simulates one recording: the robot under its controller at irregular
/// ~1 kHz stamps, the subject on a 120 Hz motion-capture clock of its own.
pub fn simulate_recording(
    options: &SimOptions,
    subject: &SubjectParams,
    planned: &PlannedRecording,
) -> Session {
    let motion = &planned.motion;
    let mut rng = ChaCha8Rng::seed_from_u64(mix(
        options.seed,
        &[
            2,
            planned.subject as u64,
            motion.id.bytes().map(u64::from).sum(),
            u64::from(planned.viewing),
        ],
    ));
    let path = motion.path();
    // The robot first moves from its rest pose to the path's start (a
    // non-periodic lead-in that pins the alignment), then runs the motion.
    let duration_s = APPROACH_S + motion.duration_s;
    let start = path.hand_at(0.0);
    let hand_at = |t: f64| {
        if t < APPROACH_S {
            REST_HAND_M + (start - REST_HAND_M) * smoothstep(t / APPROACH_S)
        } else {
            path.hand_at(t - APPROACH_S)
        }
    };
    // Robot: desired joints by inverse kinematics of the path, PD-tracked.
    let desired = |t: f64| pr2::inverse_kinematics(hand_at(t)).unwrap_or([0.5, 1.5]);
    let mut q_prev = desired(0.0);
    let mut controller = pr2::JointController::at_rest(q_prev);
    let robot_clock_ns: i64 =
        1_700_000_000_000_000_000 + rng.random_range(0..1_000_000_000_000_000);
    let mut robot = Vec::with_capacity((duration_s * 1000.0) as usize + 16);
    let mut joints = JointStates {
        names: pr2::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        ..JointStates::default()
    };
    let end_ns = (duration_s * 1e9) as i64;
    let (mut t_s, mut stamp_offset_ns) = (0.0f64, 0i64);
    loop {
        let next_t = stamp_offset_ns as f64 * 1e-9;
        // Substeps of at most 1 ms; the desired velocity by finite difference.
        while t_s < next_t {
            let dt = (next_t - t_s).min(0.001);
            let q = desired(t_s + dt);
            let velocity = [(q[0] - q_prev[0]) / dt, (q[1] - q_prev[1]) / dt];
            controller.step(q, velocity, dt);
            q_prev = q;
            t_s += dt;
        }
        let stamp_ns = robot_clock_ns + stamp_offset_ns;
        if robot.len() % JOINT_DECIMATION == 0 {
            joints.stamps_ns.push(stamp_ns);
            joints.positions_rad.push(controller.q.to_vec());
        }
        robot.push(StampedPoint {
            stamp_ns,
            position_m: pr2::forward_kinematics(controller.q),
        });
        if stamp_offset_ns >= end_ns {
            break;
        }
        // Irregular ~1 kHz: 1 ms ± 0.3 ms, and now and then a hiccup of 2–6 ms.
        let mut step_ns = 1_000_000 + rng.random_range(-300_000..300_000);
        if rng.random_bool(0.002) {
            step_ns += rng.random_range(2_000_000..6_000_000);
        }
        stamp_offset_ns = (stamp_offset_ns + step_ns).min(end_ns);
    }

    // The robot hand as the subject sees it, at any time in [0, T].
    let robot_at = |t: f64| -> Point {
        let target_ns = robot_clock_ns + (t.clamp(0.0, duration_s) * 1e9) as i64;
        let i = robot
            .partition_point(|s| s.stamp_ns <= target_ns)
            .clamp(1, robot.len().max(2) - 1);
        let (a, b) = (&robot[i - 1], &robot[i.min(robot.len() - 1)]);
        if b.stamp_ns == a.stamp_ns {
            return a.position_m;
        }
        let w =
            ((target_ns - a.stamp_ns) as f64 / (b.stamp_ns - a.stamp_ns) as f64).clamp(0.0, 1.0);
        a.position_m + (b.position_m - a.position_m) * w
    };

    // Human: motion capture starts 3–6 s early and ends 2–4 s late.
    let lead_s = rng.random_range(3.0..6.0);
    let tail_s = rng.random_range(2.0..4.0);
    let stop_s = duration_s - rng.random_range(0.6..1.6);
    let mocap_clock_ns: i64 = 3_600_000_000_000 + rng.random_range(0..1_000_000_000_000);
    let samples = ((lead_s + duration_s + tail_s) * 120.0) as usize;
    let centre = {
        let v = &motion.waypoints_m;
        let mean = v
            .iter()
            .fold([0.0, 0.0], |acc, p| [acc[0] + p[0], acc[1] + p[1]]);
        subject.perceive(Point::new(
            mean[0] / v.len() as f64,
            mean[1] / v.len() as f64,
        ))
    };
    let drift_step_m = subject.drift_m_per_sqrt_s / 120f64.sqrt();
    let mut drift = nalgebra::Vector2::zeros();
    let mut held: Option<Point> = None;
    let mut human = Vec::with_capacity(samples);
    // Marker dropouts: 2–8 gaps of 1–30 samples.
    let mut gaps: Vec<(usize, usize)> = (0..rng.random_range(2..=8))
        .map(|_| {
            let start = rng.random_range(0..samples);
            (start, start + rng.random_range(1..=30))
        })
        .collect();
    gaps.sort_unstable();
    for i in 0..samples {
        let t = i as f64 / 120.0 - lead_s;
        drift += nalgebra::Vector2::new(gaussian(&mut rng), gaussian(&mut rng)) * drift_step_m;
        let intended = if let Some(p) = held {
            p
        } else {
            let alpha = smoothstep(t / LEARNING_S);
            let seen = robot_at(t - subject.lag_s - (1.0 - alpha) * 0.4);
            let target = subject.perceive(seen);
            let p = centre + (target - centre) * (0.75 + 0.25 * alpha);
            if t >= stop_s {
                held = Some(p);
            }
            p
        };
        let noise =
            nalgebra::Vector2::new(gaussian(&mut rng), gaussian(&mut rng)) * subject.noise_m;
        if gaps.iter().any(|&(a, b)| (a..b).contains(&i)) {
            continue;
        }
        human.push(StampedPoint {
            stamp_ns: mocap_clock_ns + (i as i64 * 1_000_000_000 + 60) / 120,
            position_m: intended + drift + noise,
        });
    }

    Session {
        meta: SessionMeta {
            subject: subject.id.clone(),
            motion: motion.id.clone(),
            viewing: planned.viewing.to_string(),
            human_arm_m: subject.arm_m,
            robot_arm_m: pr2::ARM_M,
        },
        human,
        robot,
        joints: Some(joints),
    }
}

/// Ground truth of a simulated study (`truth.json`).
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Truth {
    pub seed: u64,
    pub subjects: std::collections::BTreeMap<String, SubjectTruth>,
}

/// One subject's parameters and its true warp sampled on the 5 cm lattice.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct SubjectTruth {
    pub params: SubjectParams,
    /// Lattice points of the default workspace, human frame, metres.
    pub human_m: Vec<[f64; 2]>,
    /// Their images under the true mapping, robot frame, metres.
    pub robot_m: Vec<[f64; 2]>,
}

/// The truth of a study's subjects.
pub fn truth(options: &SimOptions) -> Truth {
    let lattice = GridSpec {
        vertices_per_pitch: 1,
        ..GridSpec::default()
    };
    let grid = Grid::regular(&lattice).unwrap_or_default();
    // The x = const lines alone hold every lattice point once.
    let lines_x = ((lattice.x_max_m - lattice.x_min_m) / lattice.pitch_m).round() as usize + 1;
    let points: Vec<Point> = grid.lines.iter().take(lines_x).flatten().copied().collect();
    let subjects = subjects(options)
        .into_iter()
        .map(|params| {
            let robot_m = points
                .iter()
                .map(|&p| params.true_mapping(p))
                .map(|p| [p.x, p.y])
                .collect();
            let human_m = points.iter().map(|p| [p.x, p.y]).collect();
            (
                params.id.clone(),
                SubjectTruth {
                    params,
                    human_m,
                    robot_m,
                },
            )
        })
        .collect();
    Truth {
        seed: options.seed,
        subjects,
    }
}
