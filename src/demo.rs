//! The built-in demo study: the simulator's study (2-D or 3-D) run in
//! memory and pre-processed as if read from a folder. The faces choose it
//! as a study source (`cli`, `live`); `io` knows nothing of the simulator.

use rayon::prelude::*;

use crate::io::study_folder::Loaded;
use crate::prep::{PrepError, PrepOptions, SamplePosition};
use crate::progress::{CpuClock, Progress};
use crate::sim::{self, SimOptions, StudySimulator};
use crate::study::{Recording, Study};

/// The built-in demo study in space `S`: its simulator
/// ([`sim::Simulated`]) run in memory, pre-processed. `read_cpu` of the
/// result is the simulation's time.
pub fn demo_study<S: sim::Simulated>(
    sim_options: &SimOptions,
    prep: &PrepOptions,
    progress: &dyn Progress,
) -> Result<Loaded<S::Point>, PrepError>
where
    S::Point: SamplePosition,
{
    simulated_study(
        || S::Simulator::new(*sim_options),
        S::Simulator::plan,
        S::Simulator::recording,
        prep,
        progress,
    )
}

/// Makes the simulator (`new`), then simulates and pre-processes every
/// recording of its `plan`, in parallel.
fn simulated_study<P: SamplePosition, Sim: Sync>(
    new: impl FnOnce() -> Sim,
    plan: impl FnOnce(&Sim) -> Vec<sim::PlannedRecording>,
    recording: impl Fn(&Sim, &sim::PlannedRecording) -> crate::session::Session + Sync,
    prep: &PrepOptions,
    progress: &dyn Progress,
) -> Result<Loaded<P>, PrepError> {
    let simulate_clock = CpuClock::default();
    let simulator = simulate_clock.time(new);
    let plan = plan(&simulator);
    let prepare_clock = CpuClock::default();
    progress.start("simulating", plan.len() as u64);
    let recordings: Result<Vec<Recording<P>>, PrepError> = plan
        .par_iter()
        .map(|planned| {
            let session = simulate_clock.time(|| recording(&simulator, planned));
            let recording =
                prepare_clock.time(|| Recording::prepare(planned.name.clone(), &session, prep));
            progress.advance(1);
            recording
        })
        .collect();
    progress.finish();
    Ok(Loaded {
        study: Study::from_recordings(recordings?),
        skipped: Vec::new(),
        read_cpu: simulate_clock.total(),
        prepare_cpu: prepare_clock.total(),
        cache: Default::default(),
        cache_warning: None,
    })
}
