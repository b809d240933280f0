//! The synthetic study on an arm from its URDF: the paper's motions placed
//! and scaled inside the arm's reach in the study's plane
//! ([`Placement::find`]), the arm driven along them through its own inverse
//! kinematics, limits and controller ([`crate::teleop::chain_arm`]), and the
//! same synthetic subjects mimicking it. A subject sees the placed robot as
//! the built-in PR2's motion it stands for: their hands move as in the PR2
//! study, and the true mapping is the placement after the PR2 study's.

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use super::{
    APPROACH_S, CONTROL_STEP_S, Mimic, PlannedRecording, REST_HAND_M, SimOptions, SimPoint,
    SubjectParams, Track, Truth, simulate_on_track, smoothstep, subjects,
};
use crate::fit::Point;
use crate::robot::motions::{Motion, recorded_motions};
use crate::robot::planar;
use crate::robot::reach_check::ReachCheck;
use crate::robot::urdf::Chain;
use crate::session::Session;
use crate::teleop::DrivenArm;
use crate::teleop::chain_arm::ChainArm;

/// Where the motions go on the arm: a PR2-frame point `p` is placed at
/// `centre_m + scale·(p − pr2_centre_m)`, metres (study frame).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Placement {
    /// The middle of the motions' bounding box, built-in PR2 frame.
    pub pr2_centre_m: [f64; 2],
    /// Where that middle goes in the arm's study frame.
    pub centre_m: [f64; 2],
    /// The motions' size on the arm over their size on the PR2.
    pub scale: f64,
}

/// No placement of the motions the arm reaches.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "{robot}: no placement of the paper's motions lies inside its reach in the study's plane \
     (scales {largest:.3} down to {smallest:.3} tried)"
)]
pub struct NoPlacement {
    pub robot: String,
    pub largest: f64,
    pub smallest: f64,
}

/// Samples of each motion's path, seconds apart.
const PATH_SAMPLE_S: f64 = 0.25;
/// Each try shrinks the scale by this factor.
pub const SHRINK: f64 = 0.9;
/// Scales tried.
const SCALE_TRIES: usize = 16;
/// Cells a side of the grid the centres are tried on.
const CENTRE_CELLS: usize = 40;
/// Commands a second the arm is driven with along the placed path (the
/// controller runs at 1 kHz between them).
pub const COMMAND_RATE_HZ: f64 = 100.0;

impl Placement {
    /// A PR2-frame point placed on the arm.
    pub fn place(&self, p: Point) -> Point {
        let c = Point::from(self.pr2_centre_m);
        Point::from(self.centre_m) + (p - c) * self.scale
    }

    /// A point of the arm's study frame as the PR2's motion it stands for.
    pub fn unplace(&self, r: Point) -> Point {
        let c = Point::from(self.centre_m);
        Point::from(self.pr2_centre_m) + (r - c) / self.scale
    }

    /// Every point the motions pass through (their paths, `PATH_SAMPLE_S`
    /// apart, and the rest pose), built-in PR2 frame.
    fn motion_points(motions: &[Motion]) -> Vec<Point> {
        let mut points = vec![REST_HAND_M];
        for motion in motions {
            let path = motion.path();
            let samples = (motion.duration_s / PATH_SAMPLE_S).ceil() as usize;
            points.extend((0..=samples).map(|i| path.hand_at(i as f64 * PATH_SAMPLE_S)));
        }
        points
    }

    /// The largest scale (from the arm's reach over the PR2's, at most 1,
    /// shrunk by [`SHRINK`] each try) with a centre where `robot` reaches
    /// every point of the motions: the motions' own middle first, then the
    /// centres of the plane's reached cells nearest their middle first; a
    /// candidate passes the cells first (a point in a reached cell or beside
    /// one), then every point is checked by inverse kinematics.
    pub fn find(chain: &Chain, motions: &[Motion]) -> Result<Self, NoPlacement> {
        let robot: &dyn ReachCheck<Point> = chain;
        let points = Self::motion_points(motions);
        let (min, max) = points.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p.x), lo[1].min(p.y)],
                    [hi[0].max(p.x), hi[1].max(p.y)],
                )
            },
        );
        let pr2_centre_m = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
        let bound_m = chain.reach_bound_m();
        let (cells, side_m) = crate::reach::region::reachable_cells(robot, bound_m, CENTRE_CELLS);
        let cell_of = |p: Point| {
            (
                ((p.x + bound_m) / side_m).floor() as i64,
                ((p.y + bound_m) / side_m).floor() as i64,
            )
        };
        // The reached cells and their neighbours: a point reached near the
        // edge may lie in a cell whose centre is not (the solve decides).
        let reached: std::collections::BTreeSet<(i64, i64)> = cells
            .iter()
            .map(|&c| cell_of(c))
            .flat_map(|(i, j)| {
                (-1..=1).flat_map(move |di| (-1..=1).map(move |dj| (i + di, j + dj)))
            })
            .collect();
        let middle = cells
            .iter()
            .fold(nalgebra::Vector2::zeros(), |acc, c| acc + c.coords)
            / cells.len().max(1) as f64;
        // Where the motions are on the PR2 first (an arm that reaches them
        // there keeps them), then the reached cells from their middle out.
        let mut centres = cells.clone();
        centres.sort_by(|a, b| {
            (a.coords - middle)
                .norm()
                .total_cmp(&(b.coords - middle).norm())
                .then(a.x.total_cmp(&b.x))
                .then(a.y.total_cmp(&b.y))
        });
        centres.insert(0, Point::from(pr2_centre_m));
        let largest = (bound_m / planar::ARM_M).min(1.0);
        let mut scale = largest;
        for _ in 0..SCALE_TRIES {
            for &centre in &centres {
                let placement = Self {
                    pr2_centre_m,
                    centre_m: [centre.x, centre.y],
                    scale,
                };
                let placed: Vec<Point> = points.iter().map(|&p| placement.place(p)).collect();
                if !placed.iter().all(|&p| reached.contains(&cell_of(p))) {
                    continue;
                }
                let mut warm = robot.start();
                if placed
                    .iter()
                    .all(|&p| robot.outside(p, &mut warm).is_none())
                {
                    return Ok(placement);
                }
            }
            scale *= SHRINK;
        }
        Err(NoPlacement {
            robot: robot.robot_name(),
            largest,
            smallest: scale / SHRINK,
        })
    }
}

/// The arm performing one placed motion on a 1 kHz grid: from the placed
/// rest pose to the path's start, then the path, commanded at
/// [`COMMAND_RATE_HZ`] through the arm's inverse kinematics. Between grid
/// points the joints are interpolated and the hand is their forward
/// kinematics (so a recording's joint states give its hand exactly).
#[derive(Clone, Debug)]
pub struct ChainTrack {
    chain: Arc<Chain>,
    pub duration_s: f64,
    /// The joints at `i · 1 ms`, the chain's degrees of freedom in order.
    pub joints_rad: Vec<Vec<f64>>,
}

impl ChainTrack {
    pub fn build(chain: &Arc<Chain>, placement: &Placement, motion: &Motion) -> Self {
        let path = motion.path();
        let duration_s = APPROACH_S + motion.duration_s;
        let start = path.hand_at(0.0);
        let hand_at = |t: f64| {
            placement.place(if t < APPROACH_S {
                REST_HAND_M + (start - REST_HAND_M) * smoothstep(t / APPROACH_S)
            } else {
                path.hand_at(t - APPROACH_S)
            })
        };
        let steps = (duration_s / CONTROL_STEP_S).ceil() as usize;
        let ticks_per_command = (1.0 / (COMMAND_RATE_HZ * CONTROL_STEP_S)).round() as usize;
        let mut arm = ChainArm::at_rest(chain.clone(), hand_at(0.0));
        let mut joints_rad = Vec::with_capacity(steps + 1);
        joints_rad.push(arm.joints_rad());
        for i in 1..=steps {
            if (i - 1) % ticks_per_command == 0 {
                let t = ((i - 1) as f64 * CONTROL_STEP_S + 1.0 / COMMAND_RATE_HZ).min(duration_s);
                arm.command(hand_at(t), Some(COMMAND_RATE_HZ));
            }
            arm.run_ticks(1);
            joints_rad.push(arm.joints_rad());
        }
        Self {
            chain: chain.clone(),
            duration_s,
            joints_rad,
        }
    }

    fn locate(&self, t_s: f64) -> (usize, f64) {
        let last = self.joints_rad.len() - 1;
        let x = (t_s / CONTROL_STEP_S).clamp(0.0, last as f64);
        let i = (x.floor() as usize).min(last.saturating_sub(1));
        (i, x - i as f64)
    }
}

impl Track<2> for ChainTrack {
    fn duration_s(&self) -> f64 {
        self.duration_s
    }
    fn hand_at(&self, t_s: f64) -> SimPoint<2> {
        let q = self.joints_at(t_s);
        self.chain
            .study_frame
            .to_planar(self.chain.tip_position_base(&q))
    }
    fn joints_at(&self, t_s: f64) -> Vec<f64> {
        let (i, w) = self.locate(t_s);
        let (a, b) = (&self.joints_rad[i], &self.joints_rad[i + 1]);
        a.iter().zip(b).map(|(a, b)| a + (b - a) * w).collect()
    }
}

/// A subject mimicking the placed arm: they see its hand as the PR2's
/// motion it stands for.
struct PlacedSubject<'a> {
    params: &'a SubjectParams,
    placement: Placement,
}

impl Mimic<2> for PlacedSubject<'_> {
    fn perceive(&self, r: Point) -> Point {
        self.params.perceive(self.placement.unplace(r))
    }
    fn params(&self) -> &SubjectParams {
        self.params
    }
}

/// A study's generator on an arm from its URDF: the placement, the
/// subjects, one track per motion (built on first use).
pub struct ChainSimulator {
    pub options: SimOptions,
    pub subjects: Vec<SubjectParams>,
    pub placement: Placement,
    chain: Arc<Chain>,
    /// The chain's reach (the largest distance of its sampled workspace
    /// from the study frame's origin), the sessions' robot arm length.
    reach_m: f64,
    tracks: BTreeMap<String, (Motion, OnceLock<ChainTrack>)>,
}

impl ChainSimulator {
    pub fn new(options: SimOptions, chain: Arc<Chain>) -> Result<Self, NoPlacement> {
        let motions = recorded_motions();
        let placement = Placement::find(&chain, &motions)?;
        let reach_m = chain.workspace().reach_m;
        let tracks = motions
            .into_iter()
            .map(|m| (m.id.clone(), (m, OnceLock::new())))
            .collect();
        Ok(Self {
            options,
            subjects: subjects(&options),
            placement,
            chain,
            reach_m,
            tracks,
        })
    }

    /// Every recording of the study, as the PR2's plan.
    pub fn plan(&self) -> Vec<PlannedRecording> {
        super::plan(&self.options)
    }

    /// Simulates one planned recording.
    pub fn recording(&self, planned: &PlannedRecording) -> Session {
        let own;
        let track = match self.tracks.get(&planned.motion.id) {
            Some((motion, track)) => {
                track.get_or_init(|| ChainTrack::build(&self.chain, &self.placement, motion))
            }
            None => {
                own = ChainTrack::build(&self.chain, &self.placement, &planned.motion);
                &own
            }
        };
        let subject = PlacedSubject {
            params: &self.subjects[planned.subject],
            placement: self.placement,
        };
        let names: Vec<&str> = self.chain.dofs.iter().map(|d| d.name.as_str()).collect();
        let placement = self.placement;
        simulate_on_track(
            &self.options,
            &subject,
            planned,
            track,
            &names,
            self.reach_m,
            &move |p| placement.place(p),
        )
    }

    /// The truth: each subject's true warp of the PR2 study, placed.
    pub fn truth(&self) -> Truth {
        let mut truth = super::truth(&self.options);
        for subject in truth.subjects.values_mut() {
            for r in &mut subject.warp.robot_m {
                let p = self.placement.place(Point::new(r[0], r[1]));
                *r = [p.x, p.y];
            }
        }
        truth
    }
}
