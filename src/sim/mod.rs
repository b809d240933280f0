//! The synthetic study: the planar PR2 arm ([`crate::robot`]) performing the eight
//! motions and synthetic subjects mimicking it, written as sessions with
//! ground truth. Pure and deterministic: the same seed, the same sessions.

pub mod chain;
pub mod raw;
mod simulated;
pub mod spatial;
pub mod subject;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::fit::Point;
use crate::fit::grid::{Grid, GridSpec};
use crate::robot::controller::JointController;
use crate::robot::motions::{Motion, recorded_motions};
use crate::robot::planar;
use crate::session::{JointStates, Session, SessionMeta, StampedPoint};
use crate::truth::{TrueWarp, TrueWarps};
pub use simulated::{Simulated, StudySimulator};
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
    plan_motions(options, &recorded_motions())
}

/// Every recording of a study of `motions`: subjects × motions × viewings,
/// named `s<subject>_m<motion id>_v<viewing>`, sorted by name.
pub fn plan_motions(options: &SimOptions, motions: &[Motion]) -> Vec<PlannedRecording> {
    let mut out = Vec::new();
    for subject in 0..options.subjects {
        for motion in motions {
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
pub const APPROACH_S: f64 = 3.0;
/// The robot hand's rest position, robot frame, metres.
const REST_HAND_M: Point = Point::new(0.45, 0.25);

/// Controller time step of the robot simulation, seconds.
const CONTROL_STEP_S: f64 = 0.001;

/// A position in `D` dimensions, metres.
pub type SimPoint<const D: usize> = nalgebra::Point<f64, D>;

/// The robot performing one motion: its controller run once on a fixed
/// 1 kHz grid (the same robot does the same pre-set trajectory for every
/// subject and viewing); recordings sample it at their own irregular stamps.
/// `D` = 2, `N` = 2 for the planar arm; `D` = 3, `N` = 3 for the arm in space.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotTrack<const D: usize = 2, const N: usize = 2> {
    /// Seconds from the start of the approach to the end of the motion.
    pub duration_s: f64,
    /// Joint angles at `i · CONTROL_STEP_S`, radians.
    pub joints_rad: Vec<[f64; N]>,
    /// The hand at the same instants (forward kinematics), metres.
    pub hand_m: Vec<SimPoint<D>>,
}

/// How an arm of `N` joints reaches a `D`-dimensional hand position.
pub(crate) struct Arm<const D: usize, const N: usize> {
    /// Joint angles for a hand position (the nearest reachable when out of reach).
    pub inverse_kinematics: fn(SimPoint<D>) -> [f64; N],
    pub forward_kinematics: fn([f64; N]) -> SimPoint<D>,
    /// The motion's planar path point placed in the arm's space.
    pub embed: fn(Point) -> SimPoint<D>,
}

impl RobotTrack {
    /// The planar PR2 performing `motion`.
    pub fn new(motion: &Motion) -> Self {
        RobotTrack::build(
            motion,
            &Arm {
                inverse_kinematics: |p| planar::inverse_kinematics(p).unwrap_or([0.5, 1.5]),
                forward_kinematics: planar::forward_kinematics,
                embed: |p| p,
            },
        )
    }
}

impl<const D: usize, const N: usize> RobotTrack<D, N> {
    /// The robot first moves from its rest pose to the path's start (a
    /// non-periodic lead-in that pins the alignment), then runs the motion;
    /// the desired joints come from inverse kinematics of the path and a PD
    /// controller tracks them.
    pub(crate) fn build(motion: &Motion, arm: &Arm<D, N>) -> Self {
        let path = motion.path();
        let duration_s = APPROACH_S + motion.duration_s;
        let start = path.hand_at(0.0);
        let hand_at = |t: f64| {
            (arm.embed)(if t < APPROACH_S {
                REST_HAND_M + (start - REST_HAND_M) * smoothstep(t / APPROACH_S)
            } else {
                path.hand_at(t - APPROACH_S)
            })
        };
        let desired = |t: f64| (arm.inverse_kinematics)(hand_at(t));
        let steps = (duration_s / CONTROL_STEP_S).ceil() as usize;
        let mut q_prev = desired(0.0);
        let mut controller = JointController::at_rest(q_prev);
        let mut joints_rad = Vec::with_capacity(steps + 1);
        joints_rad.push(controller.q);
        for i in 1..=steps {
            let q = desired(i as f64 * CONTROL_STEP_S);
            let velocity: [f64; N] = std::array::from_fn(|j| (q[j] - q_prev[j]) / CONTROL_STEP_S);
            controller.step(q, velocity, CONTROL_STEP_S);
            q_prev = q;
            joints_rad.push(controller.q);
        }
        let hand_m = joints_rad
            .iter()
            .map(|&q| (arm.forward_kinematics)(q))
            .collect();
        Self {
            duration_s,
            joints_rad,
            hand_m,
        }
    }

    /// Index and weight of time `t_s` on the grid (clamped to the track).
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let x = (t_s / CONTROL_STEP_S).clamp(0.0, (self.hand_m.len() - 1) as f64);
        let i = (x.floor() as usize).min(self.hand_m.len().saturating_sub(2));
        (i, x - i as f64)
    }

    /// The hand at time `t_s`, linearly interpolated.
    pub fn hand_at(&self, t_s: f64) -> SimPoint<D> {
        let (i, w) = self.locate(t_s);
        self.hand_m[i] + (self.hand_m[i + 1] - self.hand_m[i]) * w
    }

    /// The joints at time `t_s`, linearly interpolated.
    pub fn joints_at(&self, t_s: f64) -> [f64; N] {
        let (i, w) = self.locate(t_s);
        let (a, b) = (self.joints_rad[i], self.joints_rad[i + 1]);
        std::array::from_fn(|j| a[j] + (b[j] - a[j]) * w)
    }
}

/// A study's generator: its subjects and one robot track per motion.
#[derive(Clone, Debug)]
pub struct Simulator {
    pub options: SimOptions,
    pub subjects: Vec<SubjectParams>,
    tracks: std::collections::BTreeMap<String, RobotTrack>,
}

impl Simulator {
    pub fn new(options: SimOptions) -> Self {
        let tracks = recorded_motions()
            .iter()
            .map(|m| (m.id.clone(), RobotTrack::new(m)))
            .collect();
        Self {
            options,
            subjects: subjects(&options),
            tracks,
        }
    }

    /// Every recording of the study, sorted by name.
    pub fn plan(&self) -> Vec<PlannedRecording> {
        plan(&self.options)
    }

    /// Simulates one planned recording.
    pub fn recording(&self, planned: &PlannedRecording) -> Session {
        let subject = &self.subjects[planned.subject];
        match self.tracks.get(&planned.motion.id) {
            Some(track) => simulate_recording(&self.options, subject, planned, track),
            None => simulate_recording(
                &self.options,
                subject,
                planned,
                &RobotTrack::new(&planned.motion),
            ),
        }
    }
}

/// A synthetic subject mimicking a robot in `D` dimensions.
pub(crate) trait Mimic<const D: usize> {
    /// Where the subject puts their hand when the robot's is at `r`.
    fn perceive(&self, r: SimPoint<D>) -> SimPoint<D>;
    /// Id, arm length, lag, noise and drift (shared by both dimensions).
    fn params(&self) -> &SubjectParams;
}

impl Mimic<2> for SubjectParams {
    fn perceive(&self, r: Point) -> Point {
        SubjectParams::perceive(self, r)
    }
    fn params(&self) -> &SubjectParams {
        self
    }
}

/// Simulates one recording: the robot's track sampled at irregular ~1 kHz
/// stamps, the subject on a 120 Hz motion-capture clock of its own.
pub fn simulate_recording(
    options: &SimOptions,
    subject: &SubjectParams,
    planned: &PlannedRecording,
    track: &RobotTrack,
) -> Session {
    simulate_recording_in(
        options,
        subject,
        planned,
        track,
        &planar::JOINT_NAMES,
        |p| p,
    )
}

/// A robot's hand and joints over one motion, any time in `[0, duration]`.
pub(crate) trait Track<const D: usize> {
    fn duration_s(&self) -> f64;
    fn hand_at(&self, t_s: f64) -> SimPoint<D>;
    fn joints_at(&self, t_s: f64) -> Vec<f64>;
}

impl<const D: usize, const N: usize> Track<D> for RobotTrack<D, N> {
    fn duration_s(&self) -> f64 {
        self.duration_s
    }
    fn hand_at(&self, t_s: f64) -> SimPoint<D> {
        RobotTrack::hand_at(self, t_s)
    }
    fn joints_at(&self, t_s: f64) -> Vec<f64> {
        RobotTrack::joints_at(self, t_s).to_vec()
    }
}

/// [`simulate_recording`] in `D` dimensions, the motion's planar path placed by `embed`.
pub(crate) fn simulate_recording_in<const D: usize, const N: usize>(
    options: &SimOptions,
    subject: &impl Mimic<D>,
    planned: &PlannedRecording,
    track: &RobotTrack<D, N>,
    joint_names: &[&str; N],
    embed: fn(Point) -> SimPoint<D>,
) -> Session {
    simulate_on_track(
        options,
        subject,
        planned,
        track,
        joint_names,
        planar::ARM_M,
        &embed,
    )
}

/// [`simulate_recording_in`] on any robot's track: `joint_names` its
/// joints, `robot_arm_m` its arm's length for the session's metadata.
pub(crate) fn simulate_on_track<const D: usize>(
    options: &SimOptions,
    subject: &impl Mimic<D>,
    planned: &PlannedRecording,
    track: &impl Track<D>,
    joint_names: &[&str],
    robot_arm_m: f64,
    embed: &dyn Fn(Point) -> SimPoint<D>,
) -> Session {
    let params = subject.params();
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
    let duration_s = track.duration_s();
    let robot_clock_ns: i64 =
        1_700_000_000_000_000_000 + rng.random_range(0..1_000_000_000_000_000);
    let mut robot = Vec::with_capacity((duration_s * 1000.0) as usize + 16);
    let mut joints = JointStates {
        names: joint_names.iter().map(|s| s.to_string()).collect(),
        ..JointStates::default()
    };
    let end_ns = (duration_s * 1e9) as i64;
    let mut stamp_offset_ns = 0i64;
    loop {
        let t_s = stamp_offset_ns as f64 * 1e-9;
        let stamp_ns = robot_clock_ns + stamp_offset_ns;
        if robot.len() % JOINT_DECIMATION == 0 {
            joints.stamps_ns.push(stamp_ns);
            joints.positions_rad.push(track.joints_at(t_s));
        }
        robot.push(stamped(stamp_ns, track.hand_at(t_s)));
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
    let robot_at = |t: f64| track.hand_at(t.clamp(0.0, duration_s));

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
        subject.perceive(embed(Point::new(
            mean[0] / v.len() as f64,
            mean[1] / v.len() as f64,
        )))
    };
    let drift_step_m = params.drift_m_per_sqrt_s / 120f64.sqrt();
    // D independent draws, in coordinate order.
    let gaussian_vector = |rng: &mut ChaCha8Rng| {
        nalgebra::SVector::<f64, D>::from_iterator((0..D).map(|_| gaussian(rng)))
    };
    let mut drift = nalgebra::SVector::<f64, D>::zeros();
    let mut held: Option<SimPoint<D>> = None;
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
        drift += gaussian_vector(&mut rng) * drift_step_m;
        let intended = if let Some(p) = held {
            p
        } else {
            let alpha = smoothstep(t / LEARNING_S);
            let seen = robot_at(t - params.lag_s - (1.0 - alpha) * 0.4);
            let target = subject.perceive(seen);
            let p = centre + (target - centre) * (0.75 + 0.25 * alpha);
            if t >= stop_s {
                held = Some(p);
            }
            p
        };
        let noise = gaussian_vector(&mut rng) * params.noise_m;
        if gaps.iter().any(|&(a, b)| (a..b).contains(&i)) {
            continue;
        }
        human.push(stamped(
            mocap_clock_ns + (i as i64 * 1_000_000_000 + 60) / 120,
            intended + drift + noise,
        ));
    }

    Session {
        meta: SessionMeta {
            subject: params.id.clone(),
            motion: motion.id.clone(),
            viewing: planned.viewing.to_string(),
            human_arm_m: params.arm_m,
            robot_arm_m,
        },
        human,
        robot,
        joints: Some(joints),
    }
}

/// A session sample at `p`: x, y, and z when `D` = 3 (0 in the plane).
fn stamped<const D: usize>(stamp_ns: i64, p: SimPoint<D>) -> StampedPoint {
    StampedPoint {
        stamp_ns,
        position_m: Point::new(p[0], p[1]),
        z_m: if D > 2 { p[2] } else { 0.0 },
    }
}

/// Ground truth of a simulated study (`truth.json`).
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Truth {
    pub seed: u64,
    pub subjects: std::collections::BTreeMap<String, SubjectTruth>,
}

/// One subject's parameters and its true warp sampled on the 5 cm lattice
/// of the default workspace (in the JSON: `params`, `human_m`, `robot_m`).
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct SubjectTruth {
    pub params: SubjectParams,
    #[serde(flatten)]
    pub warp: TrueWarp,
}

impl Truth {
    /// The subjects' true warps, what the evaluation measures fits against.
    pub fn warps(&self) -> TrueWarps {
        self.subjects
            .iter()
            .map(|(id, subject)| (id.clone(), subject.warp.clone()))
            .collect()
    }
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
                    warp: TrueWarp { human_m, robot_m },
                },
            )
        })
        .collect();
    Truth {
        seed: options.seed,
        subjects,
    }
}
