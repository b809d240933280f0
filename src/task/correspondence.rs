//! A person's natural correspondence `g`: for the robot's hand at `r`,
//! where this person puts their own hand. The simulated operator aims
//! through it. It is the synthetic subjects' own perception where a study
//! has a truth, or else the inverse of a mapping fitted to the subject's
//! held-out recordings (solved by Newton's method).

use nalgebra::{Matrix2, Vector2};

use crate::fit::{Mapping, Point};
use crate::sim::SubjectParams;

/// `g`: robot hand position → the person's hand position, metres.
pub trait Correspondence: Sync {
    fn hand_for(&self, robot_m: Point) -> Point;
}

/// A synthetic subject perceives the robot's hand at `r` and puts their
/// own at `D(r)` ([`SubjectParams::perceive`]): its `g` exactly.
impl Correspondence for SubjectParams {
    fn hand_for(&self, robot_m: Point) -> Point {
        self.perceive(robot_m)
    }
}

/// Finite-difference step of the Jacobians, metres.
const JACOBIAN_STEP_M: f64 = 1e-6;
/// Newton stops when the residual is under this, metres.
const NEWTON_TOLERANCE_M: f64 = 1e-12;
const NEWTON_ITERATIONS: usize = 30;

/// The Jacobian `∂f_i/∂h_j` of `f` at `h` by central differences.
pub fn jacobian(f: &impl Fn(Point) -> Point, h: Point) -> Matrix2<f64> {
    let step = JACOBIAN_STEP_M;
    let dx = (f(h + Vector2::new(step, 0.0)) - f(h - Vector2::new(step, 0.0))) / (2.0 * step);
    let dy = (f(h + Vector2::new(0.0, step)) - f(h - Vector2::new(0.0, step))) / (2.0 * step);
    Matrix2::from_columns(&[dx, dy])
}

/// `g = f⁻¹` of a fitted mapping `f` (human → robot): `g(r)` solves
/// `f(h) = r` by Newton's method from the linearisation of `f` about
/// `around_m` (a human position inside the data the mapping was fitted to).
#[derive(Clone, Debug)]
pub struct InverseMapping {
    pub mapping: Mapping,
    around_m: Point,
    image_m: Point,
    inverse_jacobian: Matrix2<f64>,
}

impl InverseMapping {
    /// `None` when `f` is singular at `around_m`.
    pub fn new(mapping: Mapping, around_m: Point) -> Option<Self> {
        let f = |h| mapping.apply(h);
        let inverse_jacobian = jacobian(&f, around_m).try_inverse()?;
        Some(Self {
            mapping,
            around_m,
            image_m: f(around_m),
            inverse_jacobian,
        })
    }
}

impl Correspondence for InverseMapping {
    fn hand_for(&self, robot_m: Point) -> Point {
        let f = |h| self.mapping.apply(h);
        let mut h = self.around_m + self.inverse_jacobian * (robot_m - self.image_m);
        for _ in 0..NEWTON_ITERATIONS {
            let residual = robot_m - f(h);
            if residual.norm() < NEWTON_TOLERANCE_M {
                break;
            }
            let Some(inverse) = jacobian(&f, h).try_inverse() else {
                break;
            };
            h += inverse * residual;
        }
        h
    }
}
