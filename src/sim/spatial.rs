//! The 3-D synthetic study (docs/design.md §2.1): the PR2's right arm
//! in space ([`crate::robot::spatial`]) performs the recorded motions in two
//! horizontal planes below the shoulder (`h5`, `h6` and, lower, `l5`, `l6`)
//! and in a vertical plane in front of it (`v5`, `v6`); synthetic subjects
//! mimic it with a distortion that has a vertical part, so their true warp
//! is 3-D.
//!
//! Three planes, not two: each recording's hand drifts (the subjects'
//! random walk), and the drift of a plane's few recordings shifts that
//! plane against the others — an error in scale and tilt the
//! 28-parameter variable similarity follows. With the low plane the study
//! has 12 recordings a subject (the paper's 14 were all in one plane) and
//! two heights of horizontal motion; measured on the demo, the variable
//! similarity's recovery became the best of the four for 7 of 9 subjects
//! (3 of 9 with two planes).
//!
//! Only the motions that curve throughout (5, the circle, and 6, the figure
//! eight) are performed: a straight path determines no rotation about
//! itself in space, so the segments along a line or a polygon's edges fail
//! the 3-D segment rule (docs/design.md §2.1), and tests 1 and 2 could not fit a
//! variable similarity to one recording (or its half).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::subject::SubjectParams;
use super::{
    Arm, Mimic, PlannedRecording, RobotTrack, SimOptions, SimPoint, mix, simulate_recording_in,
    subject_id,
};
use crate::fit::{Point, Point3};
use crate::robot::motions::recorded_motions;
use crate::robot::spatial as arm3;
use crate::session::Session;
use crate::truth::{TrueWarp, TrueWarps};

/// The planar paths' centre, robot frame, metres (the subjects' workspace centre).
const PATH_CENTRE_M: [f64; 2] = super::subject::ROBOT_WORKSPACE_CENTRE_M;
/// The paths are drawn at this scale about their centre: the 3-D arm, whose
/// upper arm pitches instead of lying in the plane, reaches less far than
/// the planar arm; at 0.75 every path point of the upper horizontal and the
/// vertical plane stays ≥ 0.3 rad inside every URDF joint limit (the
/// elbow-down solution), and of the low plane ≥ 0.12 rad.
pub const PATH_SCALE: f64 = 0.75;
/// Height of the horizontal plane, robot frame, metres (below the shoulder).
pub const HORIZONTAL_Z_M: f64 = -0.1;
/// Height of the low horizontal plane, robot frame, metres. Its paths stay
/// ≥ 0.12 rad inside every joint limit (near the body a hand this low needs
/// the shoulder lift close to its limit; the other planes keep 0.3 rad).
pub const LOW_Z_M: f64 = -0.25;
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

/// A planar path point in the low horizontal plane.
fn low_horizontal(p: Point) -> Point3 {
    let q = horizontal(p);
    Point3::new(q.x, q.y, LOW_Z_M)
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
    match motion_id.as_bytes().first() {
        Some(b'v') => vertical,
        Some(b'l') => low_horizontal,
        _ => horizontal,
    }
}

/// Where a planar path point of the motion `motion_id` (`h5`, `l6`, `v5` …)
/// is in space, robot frame, metres.
pub fn embed(motion_id: &str, p: Point) -> Point3 {
    embedding(motion_id)(p)
}

fn arm(motion_id: &str) -> Arm<3, 3> {
    Arm {
        inverse_kinematics: |p| arm3::inverse_kinematics(p).0,
        forward_kinematics: arm3::forward_kinematics,
        embed: embedding(motion_id),
    }
}

/// One synthetic subject in space. The planar subject's similarity acts on
/// `(x, y)` (z scaled alike), then about a centre the subject's errors act
/// in 3-D: the Ghez-style directional error, a turn about the vertical axis
/// growing with x; an elevation error, a turn about the lateral (x) axis
/// growing with height; and the extent error, a uniform scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubjectParams3 {
    /// Arm length, lag, noise, drift, the horizontal similarity, directional and extent errors.
    pub planar: SubjectParams,
    /// The robot's height the similarity keeps fixed, robot frame, metres.
    pub centre_z_m: f64,
    /// Vertical offset of the subject's hand, human frame, metres.
    pub offset_z_m: f64,
    /// Elevation error: radians of turn about the lateral axis per metre of
    /// height above the distortion centre (human frame).
    pub elevation_rad_per_m: f64,
}

fn rotate_xy(v: nalgebra::Vector3<f64>, angle_rad: f64) -> nalgebra::Vector3<f64> {
    let (s, c) = angle_rad.sin_cos();
    nalgebra::Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn rotate_yz(v: nalgebra::Vector3<f64>, angle_rad: f64) -> nalgebra::Vector3<f64> {
    let (s, c) = angle_rad.sin_cos();
    nalgebra::Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z)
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
            elevation_rad_per_m: rng.random_range(1.0..2.0),
        }
    }

    /// The similarity undone: `(x, y)` by the planar subject's, z scaled by
    /// `1/c` about [`Self::centre_z_m`] and offset.
    fn intended(&self, r: Point3) -> Point3 {
        let xy = self.planar.undo_similarity(Point::new(r.x, r.y));
        let c = self.planar.similarity.scale;
        Point3::new(xy.x, xy.y, r.z / c + self.offset_z_m)
    }

    /// The distortion's centre, human frame.
    fn centre3(&self) -> Point3 {
        let c = self.planar.centre();
        let scale = self.planar.similarity.scale;
        Point3::new(c.x, c.y, self.centre_z_m / scale + self.offset_z_m)
    }

    fn elevation_error_rad(&self, z_m: f64) -> f64 {
        self.elevation_rad_per_m * (z_m - self.centre3().z)
    }

    /// Where the subject puts their hand when the robot's is at `r`:
    /// `h = c + e·R_x(ψ(i_z))·R_z(φ(i_x))·(i − c)`, `i` the intended position.
    pub fn perceive3(&self, r: Point3) -> Point3 {
        let i = self.intended(r);
        let c = self.centre3();
        let v = rotate_xy(i - c, self.planar.directional_error_rad(i.x));
        c + rotate_yz(v, self.elevation_error_rad(i.z)) * self.planar.extent
    }

    /// The true mapping human → robot, the inverse of [`Self::perceive3`]:
    /// the distortion inverted by fixed-point iteration, then the similarity.
    pub fn true_mapping3(&self, h: Point3) -> Point3 {
        let c = self.centre3();
        let d = (h - c) / self.planar.extent;
        let mut i = c + d;
        for _ in 0..80 {
            let v = rotate_yz(d, -self.elevation_error_rad(i.z));
            i = c + rotate_xy(v, -self.planar.directional_error_rad(i.x));
        }
        let xy = self.planar.similarity.apply(Point::new(i.x, i.y));
        let scale = self.planar.similarity.scale;
        Point3::new(xy.x, xy.y, (i.z - self.offset_z_m) * scale)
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

/// True when a motion's path bends everywhere: a smooth closed curve (the
/// circle, the figure eight), not a polygon or a line, whose straight edges
/// fail the 3-D segment rule.
fn curves_throughout(motion: &super::Motion) -> bool {
    motion.waypoints_m.len() >= MIN_CURVE_WAYPOINTS
}

/// Fewest waypoints of a path drawn as a smooth curve (the polygons have at most 4).
const MIN_CURVE_WAYPOINTS: usize = 16;

/// The 3-D study's motions: the curving ones in each plane, their ids
/// prefixed by the plane (h5, h6, l5, l6, v5, v6).
pub fn motions() -> Vec<super::Motion> {
    let curving: Vec<super::Motion> = recorded_motions()
        .into_iter()
        .filter(curves_throughout)
        .collect();
    ["h", "l", "v"]
        .iter()
        .flat_map(|plane| {
            curving.iter().map(move |motion| super::Motion {
                id: format!("{plane}{}", motion.id),
                ..motion.clone()
            })
        })
        .collect()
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
        let tracks = motions()
            .into_iter()
            .map(|motion| {
                let track = RobotTrack::build(&motion, &arm(&motion.id));
                (motion.id, track)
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

    /// Every recording of the 3-D study: subjects × [`motions`] × viewings, sorted by name.
    pub fn plan(&self) -> Vec<PlannedRecording> {
        super::plan_motions(&self.options, &motions())
    }

    /// Simulates one planned recording (a session whose streams carry z).
    pub fn recording(&self, planned: &PlannedRecording) -> Session {
        let subject = &self.subjects[planned.subject];
        let embed = embedding(&planned.motion.id);
        let names = &arm3::JOINT_NAMES;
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
    pub warp: TrueWarp<Point3>,
}

impl Truth3 {
    pub fn warps(&self) -> TrueWarps<Point3> {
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
                    warp: TrueWarp { human_m, robot_m },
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
