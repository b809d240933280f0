//! What a study needs of a simulator, in either dimension: the demo study,
//! `simulate` and the demo's ground truth are each written once over
//! [`Simulated`], with [`super::Simulator`] (planar) and
//! [`super::spatial::Simulator3`] (in space) as its two instances.

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::{PlannedRecording, SimOptions, SubjectParams};
use crate::fit::{Planar, Space, Spatial};
use crate::session::Session;
use crate::truth::TrueWarps;

/// A generator of a synthetic study whose sessions are fitted in [`Self::Space`].
pub trait StudySimulator: Sync + Sized {
    /// The space the study is fitted in.
    type Space: Space;
    /// Its `truth.json`: the subjects' parameters and true warps.
    type Truth: Serialize + DeserializeOwned;
    /// Two recording names of the study, for messages ("names look like …").
    const EXAMPLE_NAMES: &'static str;

    fn new(options: SimOptions) -> Self;
    /// Every recording of the study, sorted by name.
    fn plan(&self) -> Vec<PlannedRecording>;
    /// Simulates one planned recording.
    fn recording(&self, planned: &PlannedRecording) -> Session;
    /// Subject `index`'s id, arm length, lag, noise and drift.
    fn subject(&self, index: usize) -> &SubjectParams;
    /// The ground truth of a study simulated with `options`.
    fn truth(options: &SimOptions) -> Self::Truth;
    /// The subjects' true warps of a truth, what the recovery measures fits against.
    fn warps(truth: &Self::Truth) -> TrueWarps<<Self::Space as Space>::Point>;
}

/// A space with a synthetic study: its simulator.
pub trait Simulated: Space {
    type Simulator: StudySimulator<Space = Self>;
}

impl Simulated for Planar {
    type Simulator = super::Simulator;
}

impl Simulated for Spatial {
    type Simulator = super::spatial::Simulator3;
}

impl StudySimulator for super::Simulator {
    type Space = Planar;
    type Truth = super::Truth;
    const EXAMPLE_NAMES: &'static str = "s01_m1_v1";

    fn new(options: SimOptions) -> Self {
        super::Simulator::new(options)
    }
    fn plan(&self) -> Vec<PlannedRecording> {
        super::Simulator::plan(self)
    }
    fn recording(&self, planned: &PlannedRecording) -> Session {
        super::Simulator::recording(self, planned)
    }
    fn subject(&self, index: usize) -> &SubjectParams {
        &self.subjects[index]
    }
    fn truth(options: &SimOptions) -> super::Truth {
        super::truth(options)
    }
    fn warps(truth: &super::Truth) -> TrueWarps {
        truth.warps()
    }
}

impl StudySimulator for super::spatial::Simulator3 {
    type Space = Spatial;
    type Truth = super::spatial::Truth3;
    const EXAMPLE_NAMES: &'static str = "s01_mh5_v1 or s01_mv6_v2";

    fn new(options: SimOptions) -> Self {
        super::spatial::Simulator3::new(options)
    }
    fn plan(&self) -> Vec<PlannedRecording> {
        super::spatial::Simulator3::plan(self)
    }
    fn recording(&self, planned: &PlannedRecording) -> Session {
        super::spatial::Simulator3::recording(self, planned)
    }
    fn subject(&self, index: usize) -> &SubjectParams {
        &self.subjects[index].planar
    }
    fn truth(options: &SimOptions) -> super::spatial::Truth3 {
        super::spatial::truth3(options)
    }
    fn warps(truth: &super::spatial::Truth3) -> TrueWarps<crate::fit::Point3> {
        truth.warps()
    }
}
