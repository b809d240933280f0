//! The 3-D synthetic study (DESIGN.md §2.1, issue 14): the PR2's right arm
//! in space ([`super::pr2_spatial`]) performs the recorded motions in a
//! horizontal plane below the shoulder (`h3`…`h7`) and in a vertical plane
//! in front of it (`v3`…`v7`); synthetic subjects mimic it with a
//! distortion that has a vertical part, so their true warp is 3-D.
//!
//! The straight motions (1 and 2) are left out: a straight path determines
//! no rotation about itself in space, so every segment of such a recording
//! fails the 3-D segment rule and tests 1 and 2 could not fit its variable
//! similarity.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::subject::SubjectParams;
use super::{
    Arm, Mimic, PlannedRecording, RobotTrack, SimOptions, SimPoint, VIEWINGS, mix, pr2_spatial,
    recorded_motions, simulate_recording_in, subject_id,
};
use crate::fit::{Point, Point3};
use crate::session::Session;
use crate::truth::{TrueWarp3, TrueWarps3};

/// The planar paths' centre, robot frame, metres (the subjects' workspace centre).
const PATH_CENTRE_M: [f64; 2] = super::subject::ROBOT_WORKSPACE_CENTRE_M;
/// The paths are drawn at this scale about their centre: the 3-D arm, whose
/// upper arm pitches instead of lying in the plane, reaches less far than
/// the planar arm; at 0.75 every path point stays ≥ 0.3 rad inside every
/// URDF joint limit (the elbow-down solution).
pub const PATH_SCALE: f64 = 0.75;
/// Height of the horizontal plane, robot frame, metres (below the shoulder).
pub const HORIZONTAL_Z_M: f64 = -0.1;
/// The horizontal plane's paths are moved this far forward, metres.
pub const HORIZONTAL_FORWARD_M: f64 = 0.1;
/// Distance of the vertical plane in front of the shoulder, robot frame, metres.
pub const VERTICAL_Y_M: f64 = 0.6;
/// The vertical plane's centre height, robot frame, metres.
pub const VERTICAL_CENTRE_Z_M: f64 = -0.05;

/// A planar path point scaled about the paths' centre: its offset from it.
fn scaled(p: Point) -> (f64, f64) {
    (
        (p.x - PATH_CENTRE_M[0]) * PATH_SCALE,
        (p.y - PATH_CENTRE_M[1]) * PATH_SCALE,
    )
}

/// A planar path point in the horizontal plane.
fn horizontal(p: Point) -> Point3 {
    let (dx, dy) = scaled(p);
    Point3::new(
        PATH_CENTRE_M[0] + dx,
        PATH_CENTRE_M[1] + HORIZONTAL_FORWARD_M + dy,
        HORIZONTAL_Z_M,
    )
}

/// A planar path point in the vertical plane: its y becomes the height.
fn vertical(p: Point) -> Point3 {
    let (dx, dy) = scaled(p);
    Point3::new(
        PATH_CENTRE_M[0] + dx,
        VERTICAL_Y_M,
        VERTICAL_CENTRE_Z_M + dy,
    )
}

fn embedding(motion_id: &str) -> fn(Point) -> Point3 {
    if motion_id.starts_with('v') {
        vertical
    } else {
        horizontal
    }
}

fn arm(motion_id: &str) -> Arm<3, 3> {
    Arm {
        inverse_kinematics: |p| pr2_spatial::inverse_kinematics(p).0,
        forward_kinematics: pr2_spatial::forward_kinematics,
        embed: embedding(motion_id),
    }
}

/// One synthetic subject in space: the planar subject's similarity and
/// directional error in the horizontal, plus a turn about the vertical-plane
/// axis, a vertical extent error and a tilt (the hand sinks towards one side).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubjectParams3 {
    /// Arm length, lag, noise, drift, the horizontal similarity and directional error.
    pub planar: SubjectParams,
    /// The robot's height about which the vertical distortion acts, robot frame, metres.
    pub centre_z_m: f64,
    /// Vertical offset of the subject's hand, human frame, metres.
    pub offset_z_m: f64,
    /// Vertical extent: the subject's vertical motions are this many times the intended size.
    pub extent_z: f64,
    /// Height change per metre of lateral position (x), human frame.
    pub tilt_z_per_m: f64,
}

impl SubjectParams3 {
    fn random(index: usize, options: &SimOptions) -> Self {
        use rand::Rng;
        let mut rng = ChaCha8Rng::seed_from_u64(mix(options.seed, &[1, index as u64]));
        let planar = SubjectParams::random(subject_id(index), &mut rng);
        let mut rng = ChaCha8Rng::seed_from_u64(mix(options.seed, &[3, index as u64]));
        Self {
            planar,
            centre_z_m: -0.075,
            offset_z_m: rng.random_range(-0.03..0.03),
            extent_z: rng.random_range(0.8..0.95),
            tilt_z_per_m: rng.random_range(-0.25..-0.1),
        }
    }

    /// Where the subject puts their hand when the robot's is at `r`: the
    /// planar subject's distortion of `(x, y)`, and
    /// `z_h = (z_r − z_c)/c·e_z + z_c/c + δ + τ·x_h` (`c` the similarity's scale).
    pub fn perceive3(&self, r: Point3) -> Point3 {
        let horizontal = self.planar.perceive(Point::new(r.x, r.y));
        let scale = self.planar.similarity.scale;
        let z = (r.z - self.centre_z_m) / scale * self.extent_z
            + self.centre_z_m / scale
            + self.offset_z_m
            + self.tilt_z_per_m * horizontal.x;
        Point3::new(horizontal.x, horizontal.y, z)
    }

    /// The true mapping human → robot, the inverse of [`Self::perceive3`].
    pub fn true_mapping3(&self, h: Point3) -> Point3 {
        let horizontal = self.planar.true_mapping(Point::new(h.x, h.y));
        let scale = self.planar.similarity.scale;
        let z = (h.z - self.offset_z_m - self.tilt_z_per_m * h.x - self.centre_z_m / scale) * scale
            / self.extent_z
            + self.centre_z_m;
        Point3::new(horizontal.x, horizontal.y, z)
    }
}

impl Mimic<3> for SubjectParams3 {
    fn perceive(&self, r: SimPoint<3>) -> SimPoint<3> {
        self.perceive3(r)
    }
    fn params(&self) -> &SubjectParams {
        &self.planar
    }
}

/// True when a motion's waypoints lie on one line.
fn is_straight(motion: &super::Motion) -> bool {
    let points: Vec<Point> = motion
        .waypoints_m
        .iter()
        .map(|&[x, y]| Point::new(x, y))
        .collect();
    let n = points.len().max(1) as f64;
    let mean = points
        .iter()
        .fold(Point::origin(), |acc, p| acc + p.coords / n);
    let scatter = points.iter().fold(nalgebra::Matrix2::zeros(), |acc, p| {
        let d = p - mean;
        acc + d * d.transpose()
    });
    scatter.symmetric_eigenvalues().min() < 1e-6 * scatter.trace().max(f64::MIN_POSITIVE)
}

/// Every recording of the 3-D study: subjects × (h3…h7, v3…v7) × viewings, sorted by name.
pub fn plan3(options: &SimOptions) -> Vec<PlannedRecording> {
    let mut out = Vec::new();
    for subject in 0..options.subjects {
        for plane in ["h", "v"] {
            for motion in recorded_motions().iter().filter(|m| !is_straight(m)) {
                let mut motion = motion.clone();
                motion.id = format!("{plane}{}", motion.id);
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
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The 3-D study's generator: its subjects and one robot track per motion and plane.
#[derive(Clone, Debug)]
pub struct Simulator3 {
    pub options: SimOptions,
    pub subjects: Vec<SubjectParams3>,
    tracks: std::collections::BTreeMap<String, RobotTrack<3, 3>>,
}

impl Simulator3 {
    pub fn new(options: SimOptions) -> Self {
        let tracks = plan3(&SimOptions {
            subjects: 1,
            ..options
        })
        .into_iter()
        .filter(|p| p.viewing == 1)
        .map(|p| {
            let track = RobotTrack::build(&p.motion, &arm(&p.motion.id));
            (p.motion.id, track)
        })
        .collect();
        Self {
            options,
            subjects: (0..options.subjects)
                .map(|i| SubjectParams3::random(i, &options))
                .collect(),
            tracks,
        }
    }

    pub fn plan(&self) -> Vec<PlannedRecording> {
        plan3(&self.options)
    }

    /// Simulates one planned recording (a session whose streams carry z).
    pub fn recording(&self, planned: &PlannedRecording) -> Session {
        let subject = &self.subjects[planned.subject];
        let embed = embedding(&planned.motion.id);
        let names = &pr2_spatial::JOINT_NAMES;
        match self.tracks.get(&planned.motion.id) {
            Some(track) => {
                simulate_recording_in(&self.options, subject, planned, track, names, embed)
            }
            None => {
                let track = RobotTrack::build(&planned.motion, &arm(&planned.motion.id));
                simulate_recording_in(&self.options, subject, planned, &track, names, embed)
            }
        }
    }
}

/// Ground truth of a simulated 3-D study (`truth.json` with `"dims": 3`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Truth3 {
    pub dims: u8,
    pub seed: u64,
    pub subjects: std::collections::BTreeMap<String, SubjectTruth3>,
}

/// One subject's parameters and its true warp sampled on a 5 cm 3-D lattice.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SubjectTruth3 {
    pub params: SubjectParams3,
    #[serde(flatten)]
    pub warp: TrueWarp3,
}

impl Truth3 {
    pub fn warps(&self) -> TrueWarps3 {
        self.subjects
            .iter()
            .map(|(id, subject)| (id.clone(), subject.warp.clone()))
            .collect()
    }
}

/// The lattice of the 3-D truth, human frame, metres: x −0.25…0.45,
/// y 0.15…0.75, z −0.35…0.15, every 5 cm.
fn lattice() -> Vec<Point3> {
    let steps = |lo: f64, hi: f64| {
        let n = ((hi - lo) / 0.05).round() as usize;
        (0..=n).map(move |i| lo + 0.05 * i as f64)
    };
    let mut out = Vec::new();
    for x in steps(-0.25, 0.45) {
        for y in steps(0.15, 0.75) {
            for z in steps(-0.35, 0.15) {
                out.push(Point3::new(x, y, z));
            }
        }
    }
    out
}

/// The truth of a 3-D study's subjects.
pub fn truth3(options: &SimOptions) -> Truth3 {
    let points = lattice();
    let subjects = (0..options.subjects)
        .map(|i| {
            let params = SubjectParams3::random(i, options);
            let robot_m = points
                .iter()
                .map(|&p| params.true_mapping3(p).into())
                .collect();
            let human_m = points.iter().map(|&p| p.into()).collect();
            (
                params.planar.id.clone(),
                SubjectTruth3 {
                    params,
                    warp: TrueWarp3 { human_m, robot_m },
                },
            )
        })
        .collect();
    Truth3 {
        dims: 3,
        seed: options.seed,
        subjects,
    }
}
