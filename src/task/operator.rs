//! The simulated operator: a stated model of a person reaching for targets
//! through a mapping, driving the arm exactly as the teleoperation preview
//! does ([`crate::teleop::Arm`]: inverse kinematics inside the joint
//! limits, the 1 kHz PD loop, a command each hand sample).
//!
//! The person moves in aimed submovements (Meyer et al. 1988, "Optimality
//! in human motor performance"), each a straight minimum-jerk path in hand
//! space (Flash & Hogan 1985) of duration `base + per_m·d` for an intended
//! amplitude `d`. Its endpoint misses the aim by signal-dependent motor
//! noise (Harris & Wolpert 1998): standard deviations proportional to `d`,
//! larger along the movement than across it (Gordon, Ghilardi & Ghez 1994),
//! plus a small floor. The person sees the robot's hand with a visual
//! delay (Keele & Posner 1968: 190–260 ms before vision acts on an aimed
//! movement); once a submovement has ended, that delay has passed and the
//! robot is seen at rest outside the target, the next submovement aims
//! through the person's natural correspondence `g` (robot → hand): from
//! the current hand `h`, with the robot seen at `r` and the target at `T`,
//! `aim = h + g(T) − g(r)`, which is `h + J_g(r)·(T − r)` to first order
//! and exact for any size of step (the first-order form alone misses a
//! 10 mm target on the demo's warps even through the exact inverse of `g`).
//! When a trial ends (selection or time-out) the next target's first
//! submovement starts at once: the sequence is known.
//!
//! Every parameter is in [`OperatorParams`]; the noise is drawn from a
//! seeded generator, so a block is a pure function of its inputs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use super::TaskError;
use super::block::{BlockMeta, EventKind, TaskBlock};
use super::correspondence::Correspondence;
use super::live::{LiveBlock, Sample};
use crate::fit::Point;
use crate::robot::choice::Robot;
use crate::teleop::chain_arm::ChainArm;
use crate::teleop::{Arm, CONTROL_RATE_HZ, DrivenArm};

/// The operator model's parameters, each with its source.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OperatorParams {
    /// Visual feedback delay, seconds (Keele & Posner 1968: 190–260 ms).
    pub visual_delay_s: f64,
    /// Submovement duration at zero amplitude, seconds (our choice: a
    /// 0.15 m reach then takes 0.425 s, corrections of a few mm ~0.2 s,
    /// within the 0.3–0.6 s of unconstrained reaches, Flash & Hogan 1985).
    pub submovement_base_s: f64,
    /// Submovement duration per metre of intended amplitude, s/m.
    pub submovement_s_per_m: f64,
    /// Endpoint SD along the movement per metre of amplitude (Harris &
    /// Wolpert 1998: SD ∝ amplitude; our coefficient).
    pub noise_along_per_m: f64,
    /// Endpoint SD across the movement per metre of amplitude (Gordon et
    /// al. 1994: about half the SD along it).
    pub noise_across_per_m: f64,
    /// Endpoint SD floor per axis, metres (our choice: 0.5 mm).
    pub noise_floor_m: f64,
    /// The seen robot counts as at rest below this speed, m/s (our choice).
    pub rest_speed_m_s: f64,
    /// The hand's sample rate, Hz (the motion capture rate of the study).
    pub rate_hz: f64,
}

impl Default for OperatorParams {
    fn default() -> Self {
        Self {
            visual_delay_s: 0.2,
            submovement_base_s: 0.25,
            submovement_s_per_m: 2.0,
            noise_along_per_m: 0.08,
            noise_across_per_m: 0.04,
            noise_floor_m: 0.0005,
            rest_speed_m_s: 0.02,
            rate_hz: crate::SAMPLE_RATE_HZ,
        }
    }
}

impl OperatorParams {
    /// The same person without motor noise.
    pub fn noiseless(self) -> Self {
        Self {
            noise_along_per_m: 0.0,
            noise_across_per_m: 0.0,
            noise_floor_m: 0.0,
            ..self
        }
    }
}

/// Minimum jerk from 0 to 1 over `τ ∈ [0, 1]`: `10τ³ − 15τ⁴ + 6τ⁵` (Flash & Hogan 1985).
pub fn minimum_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// What the hand is doing.
#[derive(Clone, Copy, Debug)]
enum Motion {
    /// A submovement from `from` to `to`, started at sample `start`, lasting `samples`.
    Moving {
        from: Point,
        to: Point,
        start: usize,
        samples: usize,
    },
    /// Held still since sample `since`.
    Holding { since: usize },
}

/// The simulated person and the arm it drives, sample by sample.
struct Run<'a, A: DrivenArm> {
    mapping: &'a (dyn Fn(Point) -> Point + Sync),
    operator: &'a dyn Correspondence,
    params: OperatorParams,
    rng: ChaCha8Rng,
    arm: A,
    ticks_done: u64,
    hand: Point,
    motion: Motion,
    /// Sample index of the newest sample.
    k: usize,
    live: LiveBlock,
}

impl<A: DrivenArm> Run<'_, A> {
    fn samples(&self, seconds: f64) -> usize {
        (seconds * self.params.rate_hz).round() as usize
    }

    /// The robot as the person sees it now: `visual_delay_s` ago.
    fn seen(&self) -> (Point, f64) {
        let d = self.samples(self.params.visual_delay_s);
        let robot = &self.live.block().robot;
        let i = self.k.saturating_sub(d).min(robot.len() - 1);
        let j = i.saturating_sub(1);
        let speed = (robot[i].position_m - robot[j].position_m).norm() * self.params.rate_hz;
        (robot[i].position_m, speed)
    }

    /// Starts a submovement towards target `target_m`, the robot seen at `seen_m`.
    fn aim(&mut self, target_m: Point, seen_m: Point) {
        let p = self.params;
        let aim = self.hand + (self.operator.hand_for(target_m) - self.operator.hand_for(seen_m));
        let step = aim - self.hand;
        let d = step.norm();
        let along = if d > 0.0 {
            step / d
        } else {
            nalgebra::Vector2::new(1.0, 0.0)
        };
        let across = nalgebra::Vector2::new(-along.y, along.x);
        let mut normal = || -> f64 { StandardNormal.sample(&mut self.rng) };
        let (e1, e2, e3, e4) = (normal(), normal(), normal(), normal());
        let end = aim
            + along * (p.noise_along_per_m * d * e1)
            + across * (p.noise_across_per_m * d * e2)
            + nalgebra::Vector2::new(e3, e4) * p.noise_floor_m;
        let samples = self
            .samples(p.submovement_base_s + p.submovement_s_per_m * d)
            .max(1);
        self.motion = Motion::Moving {
            from: self.hand,
            to: end,
            start: self.k,
            samples,
        };
    }

    /// One hand sample: the hand moves, the arm is commanded and runs its
    /// ticks to the end of the sample, the block records it (and may end a
    /// trial: how is returned).
    fn advance(&mut self) -> Option<EventKind> {
        self.k += 1;
        let k = self.k;
        if let Motion::Moving {
            from,
            to,
            start,
            samples,
        } = self.motion
        {
            let tau = (k - start) as f64 / samples as f64;
            self.hand = from + (to - from) * minimum_jerk(tau);
            if k >= start + samples {
                self.motion = Motion::Holding { since: k };
            }
        }
        let rate_hz = self.params.rate_hz;
        self.arm.command((self.mapping)(self.hand), Some(rate_hz));
        let ticks_end = ((k as f64 / rate_hz) * CONTROL_RATE_HZ).round() as u64;
        self.arm.run_ticks(ticks_end - self.ticks_done);
        self.ticks_done = ticks_end;
        self.live.sample(Sample {
            time_s: sample_time_s(k, rate_hz),
            hand_m: self.hand,
            reached_m: self.arm.reached_m(),
            clamped: self.arm.clamped(),
        })
    }

    /// One trial: the first submovement at once, corrections as the person
    /// sees the robot, until the block's dwell selects or the time-out.
    fn trial(&mut self, target_m: Point, width_m: f64) {
        let delay = self.samples(self.params.visual_delay_s);
        let radius = width_m / 2.0;
        let (seen, _) = self.seen();
        self.aim(target_m, seen);
        while self.advance().is_none() {
            if let Motion::Holding { since } = self.motion
                && self.k >= since + delay
            {
                let (seen, speed) = self.seen();
                if speed < self.params.rest_speed_m_s && (seen - target_m).norm() > radius {
                    self.aim(target_m, seen);
                }
            }
        }
    }
}

/// Sample `k`'s time at `rate_hz`, on whole nanoseconds (as a task session
/// stores it, so a block read back from its file scores to the same numbers).
pub fn sample_time_s(k: usize, rate_hz: f64) -> f64 {
    (k as f64 * 1e9 / rate_hz).round() / 1e9
}

/// Runs one block: the person of `operator` drives `robot`'s arm through
/// `mapping` (human → robot) over every condition of `meta.spec`, rings
/// about `meta.centre_m`, noise seeded by `meta.seed`. The hand starts at
/// rest where the person puts it for the ring's centre. Checks the design
/// and that every target is reachable before anything runs.
pub fn run_block(
    meta: BlockMeta,
    mapping: &(dyn Fn(Point) -> Point + Sync),
    operator: &dyn Correspondence,
    params: &OperatorParams,
    robot: &Robot,
) -> Result<TaskBlock, TaskError> {
    if !(params.rate_hz.is_finite() && params.rate_hz >= 10.0) {
        return Err(TaskError::BadSpec(format!(
            "operator sample rate {} Hz: give at least 10 Hz",
            params.rate_hz
        )));
    }
    meta.spec.check()?;
    let centre = Point::new(meta.centre_m[0], meta.centre_m[1]);
    let hand = operator.hand_for(centre);
    match robot {
        Robot::BuiltinPr2 => run_with(
            meta,
            (mapping, operator, params),
            hand,
            Arm::at_rest(mapping(hand)),
            robot,
        ),
        Robot::Chain(chain) => run_with(
            meta,
            (mapping, operator, params),
            hand,
            ChainArm::at_rest(chain.clone(), mapping(hand)),
            robot,
        ),
    }
}

/// [`run_block`] with the arm at rest for the hand's start.
fn run_with<A: DrivenArm>(
    meta: BlockMeta,
    (mapping, operator, params): (
        &(dyn Fn(Point) -> Point + Sync),
        &dyn Correspondence,
        &OperatorParams,
    ),
    hand: Point,
    arm: A,
    robot: &Robot,
) -> Result<TaskBlock, TaskError> {
    let rng = ChaCha8Rng::seed_from_u64(meta.seed.unwrap_or(0));
    let live = LiveBlock::start(
        meta,
        Sample {
            time_s: 0.0,
            hand_m: hand,
            reached_m: arm.reached_m(),
            clamped: arm.clamped(),
        },
        robot,
    )?;
    let mut run = Run {
        mapping,
        operator,
        params: *params,
        rng,
        arm,
        ticks_done: 0,
        hand,
        motion: Motion::Holding { since: 0 },
        k: 0,
        live,
    };
    while let Some((target_m, width_m)) = run.live.target() {
        run.trial(target_m, width_m);
    }
    run.live.finish()
}
