//! The eight robot motions of the paper's Fig. 3 (a practice motion and
//! motions 1–7), kept as data in `assets/motions.json`.

use serde::Deserialize;

use crate::fit::Point;

/// How the hand's speed along the path varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Speed {
    /// Constant speed along the path (motions 1–5).
    Constant,
    /// Speed swinging ±50 % twice per loop (motions 6–7).
    Varied,
}

/// One motion: a closed path traversed `repetitions` times in `duration_s`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Motion {
    pub id: String,
    pub name: String,
    pub speed: Speed,
    pub repetitions: u32,
    pub duration_s: f64,
    /// Robot shoulder frame, metres.
    pub waypoints_m: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct MotionFile {
    motions: Vec<Motion>,
}

/// The motions, practice first. The file is compiled in and checked by a test.
pub fn motions() -> Vec<Motion> {
    serde_json::from_str::<MotionFile>(include_str!("../../assets/motions.json"))
        .map_or_else(|_| Vec::new(), |f| f.motions)
}

/// The seven recorded motions (1–7), without the practice motion.
pub fn recorded_motions() -> Vec<Motion> {
    motions()
        .into_iter()
        .filter(|m| m.id != "practice")
        .collect()
}

impl Motion {
    /// The path with its arc lengths precomputed, for sampling in time.
    pub fn path(&self) -> MotionPath {
        let vertices: Vec<Point> = self
            .waypoints_m
            .iter()
            .map(|&[x, y]| Point::new(x, y))
            .collect();
        let mut cumulative_m = vec![0.0];
        for i in 0..vertices.len() {
            let next = vertices[(i + 1) % vertices.len()];
            let last = cumulative_m[cumulative_m.len() - 1];
            cumulative_m.push(last + (next - vertices[i]).norm());
        }
        MotionPath {
            motion: self.clone(),
            vertices,
            cumulative_m,
        }
    }
}

/// A motion's closed path, ready to sample.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionPath {
    pub motion: Motion,
    vertices: Vec<Point>,
    /// Arc length at each vertex, the loop's length last.
    cumulative_m: Vec<f64>,
}

impl MotionPath {
    /// Length of the closed path, metres.
    pub fn loop_length_m(&self) -> f64 {
        self.cumulative_m[self.cumulative_m.len() - 1]
    }

    /// Position along the closed path at `fraction` ∈ [0, 1) of its length.
    pub fn point_at(&self, fraction: f64) -> Point {
        let n = self.vertices.len();
        if n < 2 || self.loop_length_m() <= 0.0 {
            return self.vertices.first().copied().unwrap_or_else(Point::origin);
        }
        let s = fraction.rem_euclid(1.0) * self.loop_length_m();
        let i = self.cumulative_m.partition_point(|&c| c <= s).clamp(1, n) - 1;
        let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
        let len = self.cumulative_m[i + 1] - self.cumulative_m[i];
        if len <= 0.0 {
            return a;
        }
        a + (b - a) * ((s - self.cumulative_m[i]) / len)
    }

    /// The hand's desired position at time `t_s` after the motion starts.
    pub fn hand_at(&self, t_s: f64) -> Point {
        let m = &self.motion;
        let loops = (t_s.clamp(0.0, m.duration_s) / m.duration_s) * f64::from(m.repetitions);
        let phase = match m.speed {
            Speed::Constant => loops,
            // φ = u + A·sin(4πu)/(4π): speed 1 + A·cos(4πu), A = 0.5.
            Speed::Varied => {
                let u = loops.fract();
                loops.floor()
                    + u
                    + 0.5 * (4.0 * std::f64::consts::PI * u).sin() / (4.0 * std::f64::consts::PI)
            }
        };
        self.point_at(phase)
    }
}
