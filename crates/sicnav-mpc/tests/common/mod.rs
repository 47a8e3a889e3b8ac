//! Shared by the integration tests: the first observation of a reference corridor episode.

use sicnav_sim::{run_episode, Action, Observation, Planner, ScenarioConfig};

/// Records the first observation of an episode and stands still.
struct Capture(Option<Observation>);

impl Planner for Capture {
    fn name(&self) -> &str {
        "capture"
    }
    fn reset(&mut self, first: &Observation) {
        self.0 = Some(first.clone());
    }
    fn plan(&mut self, _o: &Observation) -> Action {
        Action { v: 0.0, omega: 0.0 }
    }
}

/// The first observation of episode `index` of the reference corridor.
pub fn first_observation(index: u64) -> Observation {
    let mut c = Capture(None);
    run_episode(&ScenarioConfig::reference(), index, &mut c).expect("episode");
    c.0.expect("observation")
}
