//! The arm's joint-space controller: a PD loop with velocity feed-forward on
//! a unit-inertia arm (computed-torque style), shared by the simulated robot
//! ([`crate::sim`]) and the teleoperation loop ([`crate::teleop`]).

/// A joint-space PD controller with velocity feed-forward on a unit-inertia
/// arm (computed-torque style): `q̈ = Kp·(q_d − q) + Kd·(q̇_d − q̇)`.
/// `N` joints: 2 for the planar arm, 3 for the arm in space ([`super::spatial`]).
#[derive(Clone, Copy, Debug)]
pub struct JointController<const N: usize = 2> {
    pub q: [f64; N],
    pub qd: [f64; N],
    /// Proportional gain, 1/s² (natural frequency ω = √Kp).
    pub kp: f64,
    /// Derivative gain, 1/s.
    pub kd: f64,
}

impl<const N: usize> JointController<N> {
    /// At rest at `q`, with a ~6 Hz, well-damped loop.
    pub fn at_rest(q: [f64; N]) -> Self {
        let (kp, kd) = default_gains();
        Self {
            q,
            qd: [0.0; N],
            kp,
            kd,
        }
    }

    /// One semi-implicit Euler step of `dt_s` towards the desired state.
    pub fn step(&mut self, desired: [f64; N], desired_velocity: [f64; N], dt_s: f64) {
        self.step_with_acceleration(desired, desired_velocity, [0.0; N], dt_s);
    }

    /// [`Self::step`] with the desired acceleration fed forward as well, the
    /// full computed-torque law `q̈ = q̈_d + Kp·(q_d − q) + Kd·(q̇_d − q̇)`:
    /// the tracking error then obeys `ë + Kd·ė + Kp·e = 0` and does not
    /// overshoot a smooth reference (with velocity alone it is driven by
    /// `−q̈_d` and runs ahead of a decelerating one).
    pub fn step_with_acceleration(
        &mut self,
        desired: [f64; N],
        desired_velocity: [f64; N],
        desired_acceleration: [f64; N],
        dt_s: f64,
    ) {
        computed_torque_step(
            (&mut self.q, &mut self.qd),
            (&desired, &desired_velocity, &desired_acceleration),
            (self.kp, self.kd),
            dt_s,
        );
    }
}

/// The gains of [`JointController::at_rest`]: `(Kp, Kd)` of a ~6 Hz loop
/// damped at ζ = 0.9.
pub fn default_gains() -> (f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * 6.0;
    (omega * omega, 2.0 * 0.9 * omega)
}

/// One semi-implicit Euler step of the computed-torque law
/// `q̈ = q̈_d + Kp·(q_d − q) + Kd·(q̇_d − q̇)` on joints of any number (the
/// law [`JointController`] runs; a chain from a description has as many
/// joints as it drives).
pub fn computed_torque_step(
    (q, qd): (&mut [f64], &mut [f64]),
    (desired, desired_velocity, desired_acceleration): (&[f64], &[f64], &[f64]),
    (kp, kd): (f64, f64),
    dt_s: f64,
) {
    for i in 0..q.len() {
        let acceleration =
            desired_acceleration[i] + kp * (desired[i] - q[i]) + kd * (desired_velocity[i] - qd[i]);
        qd[i] += acceleration * dt_s;
        q[i] += qd[i] * dt_s;
    }
}
