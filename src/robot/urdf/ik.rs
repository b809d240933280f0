//! Inverse kinematics of a chain's tip position: damped least squares
//! `Δq = Jᵀ(JJᵀ + λ²I)⁻¹ e` (Wampler 1986; Buss, *Introduction to inverse
//! kinematics*, 2004, §5), clamped to the joint limits each step, warm-started
//! from the previous solution. A joint held at a limit that the step pushes
//! past is taken out of that step (its column zeroed), so the others keep
//! moving; a step that would raise the residual is halved. Converged when
//! `‖e‖ ≤ 1e-4 m`; it gives up when the residual stops falling, and a
//! target counts as reached within 1 mm.

use nalgebra::{Matrix3, Matrix3xX, Vector3};

use super::chain::Chain;
use super::workspace::quasi_random_configuration;
use crate::fit::Point3;

/// The solver's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Converged at this residual, metres.
    pub tolerance_m: f64,
    /// A target within this residual counts as reached, metres.
    pub reached_m: f64,
    /// The damping `λ`, metres.
    pub damping_m: f64,
    /// At most this many iterations from one start.
    pub max_iterations: usize,
    /// The largest change of one joint in one step (rad or m).
    pub max_step: f64,
    /// Starts tried after the warm start fails (home, the limits' middle,
    /// then quasi-random configurations).
    pub restarts: usize,
    /// The solver gives up after this many steps in a row that each lower
    /// the residual by under 0.1 %.
    pub stalled_steps: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-4,
            reached_m: 1e-3,
            damping_m: 0.02,
            max_iterations: 100,
            max_step: 0.5,
            restarts: 6,
            stalled_steps: 8,
        }
    }
}

/// What the solver found: its best joint values and how far their tip is
/// from the target.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    pub q: Vec<f64>,
    /// `‖target − fk(q)‖`, metres.
    pub residual_m: f64,
    /// Iterations over every start.
    pub iterations: usize,
}

impl IkSolution {
    /// True when the tip is within `options.reached_m` of the target.
    pub fn reached(&self, options: &IkOptions) -> bool {
        self.residual_m <= options.reached_m
    }
}

impl Chain {
    /// Joint values within the limits that put the tip at `target` (base
    /// frame), starting from `warm`, then from the restarts while the target
    /// is not reached; the best found.
    pub fn ik_base(&self, target: Point3, warm: &[f64], options: &IkOptions) -> IkSolution {
        let mut jacobian = Matrix3xX::zeros(self.dof_count());
        let start: Vec<f64> = (0..self.dof_count())
            .map(|i| self.dofs[i].clamp(warm.get(i).copied().unwrap_or(0.0)))
            .collect();
        let mut best = self.ik_from(target, start, options, &mut jacobian);
        if best.reached(options) || !target.coords.iter().all(|c| c.is_finite()) {
            return best;
        }
        let mut iterations = best.iterations;
        for restart in 0..options.restarts {
            let start = match restart {
                0 => self.home(),
                1 => self.dofs.iter().map(|d| d.middle()).collect(),
                k => quasi_random_configuration(self, k - 2),
            };
            // A restart that does not converge in 40 iterations is in a
            // worse basin than the ones that do (which take 5–20).
            let restart_options = IkOptions {
                max_iterations: options.max_iterations.min(40),
                ..*options
            };
            let found = self.ik_from(target, start, &restart_options, &mut jacobian);
            iterations += found.iterations;
            if found.residual_m < best.residual_m {
                best = found;
            }
            if best.reached(options) {
                break;
            }
        }
        best.iterations = iterations;
        best
    }

    /// Damped least squares from one start.
    fn ik_from(
        &self,
        target: Point3,
        mut q: Vec<f64>,
        options: &IkOptions,
        jacobian: &mut Matrix3xX<f64>,
    ) -> IkSolution {
        let lambda2 = options.damping_m * options.damping_m;
        let mut error: Vector3<f64> = target - self.tip_position_base(&q);
        let mut residual = error.norm();
        let mut iterations = 0;
        let mut trial = q.clone();
        let mut step = vec![0.0; q.len()];
        let mut stalled = 0;
        while iterations < options.max_iterations
            && residual > options.tolerance_m
            && residual.is_finite()
        {
            iterations += 1;
            self.jacobian_base(&q, jacobian);
            // Joints at a limit that the gradient pushes past take no part.
            let gradient = jacobian.transpose() * error;
            for (i, dof) in self.dofs.iter().enumerate() {
                if let Some([lower, upper]) = dof.limits {
                    let pushes_out = (q[i] <= lower && gradient[i] < 0.0)
                        || (q[i] >= upper && gradient[i] > 0.0);
                    if pushes_out {
                        jacobian.column_mut(i).fill(0.0);
                    }
                }
            }
            let damped: Matrix3<f64> =
                &*jacobian * jacobian.transpose() + Matrix3::identity() * lambda2;
            let Some(y) = damped.cholesky().map(|c| c.solve(&error)) else {
                break;
            };
            let dq = jacobian.transpose() * y;
            let largest = dq.amax();
            let scale = if largest > options.max_step {
                options.max_step / largest
            } else {
                1.0
            };
            for (s, d) in step.iter_mut().zip(dq.iter()) {
                *s = d * scale;
            }
            // Halve a step that would raise the residual.
            let mut accepted = false;
            for _ in 0..6 {
                for ((t, &qi), (s, dof)) in
                    trial.iter_mut().zip(&q).zip(step.iter().zip(&self.dofs))
                {
                    *t = dof.clamp(qi + s);
                }
                let trial_error = target - self.tip_position_base(&trial);
                let trial_residual = trial_error.norm();
                if trial_residual < residual {
                    stalled = if residual - trial_residual < 1e-3 * residual.max(1e-6) {
                        stalled + 1
                    } else {
                        0
                    };
                    std::mem::swap(&mut q, &mut trial);
                    error = trial_error;
                    residual = trial_residual;
                    accepted = true;
                    break;
                }
                step.iter_mut().for_each(|s| *s *= 0.5);
            }
            if !accepted || stalled >= options.stalled_steps {
                break;
            }
        }
        IkSolution {
            q,
            residual_m: residual,
            iterations,
        }
    }

    /// [`Chain::ik_base`] for a target in the study frame.
    pub fn ik_study(&self, target_study: Point3, warm: &[f64], options: &IkOptions) -> IkSolution {
        self.ik_base(self.study_frame.to_base(target_study), warm, options)
    }
}
