//! The evaluation of one scenario: every sensor choice, with and without dithering and the
//! quality gate, with the fixed plan and with the moving pairs, each scored against the truth.
//!
//! This is the grid a planner reads to decide what a room needs: does fusion beat either
//! sensor alone, what does the gate buy, what does dithering buy, and do fewer moving pairs
//! track as well as the fixed plan. [`Evaluation::rows`] lays it out row by row;
//! `imss system` prints it as a table.

use crate::error::Result;
use crate::events::{Event, EventScores};
use crate::fusion::Mode;
use crate::moving::MovingRun;
use crate::score::ModeScore;
use crate::simulate::Streams;
use crate::system::System;
use crate::vision::Dithering;
use crate::world::WorldSpec;

/// The cameras a row of the evaluation ran with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cameras {
    /// The planned pairs, fixed (their number).
    Fixed(usize),
    /// The scenario's moving pairs, retargeted from the fused tracks (their number).
    Moving(usize),
    /// The same pairs standing at their first pose, never retargeted (their number).
    Standing(usize),
}

/// One sensor choice of the evaluation grid (a row of its table).
#[derive(Debug, Clone, Copy)]
pub struct Choice<'a> {
    /// The cameras.
    pub cameras: Cameras,
    /// Whether the pairs dithered (Papers II, III).
    pub dithered: bool,
    /// The quality gate the frames passed (`None`: every frame tracked).
    pub gate: Option<f64>,
    /// The sensors tracked with.
    pub mode: Mode,
    /// Whether the row is of the same room as the estimators model it ([`WorldSpec::ideal`]),
    /// not of the scenario's world.
    pub idealised: bool,
    /// The scores.
    pub score: &'a ModeScore,
}

/// Every run of one scenario that its report shows: the three sensor choices on the plain
/// streams, the gate turned off, dithering, and the moving pairs against the same pairs
/// standing.
///
/// # Example
/// ```no_run
/// use imss_system::{Evaluation, Mode, Scenario, System};
/// let system = System::new(Scenario::care_home())?;
/// let evaluation = Evaluation::new(&system)?;
/// let fused = evaluation.score(Mode::Fused);
/// let vision = evaluation.score(Mode::Vision);
/// println!("fused {:.3} m, vision alone {:.3} m", fused.mean_ospa, vision.mean_ospa);
/// for row in evaluation.rows() {
///     println!("{:?} dithered {} gate {:?} {}: {:.3} m", row.cameras, row.dithered, row.gate, row.mode.name(), row.score.mean_ospa);
/// }
/// # Ok::<(), imss_system::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The streams without dithering.
    pub plain: Streams,
    /// The streams with dithering.
    pub dithered: Streams,
    /// Vision, RFID and fused tracking of `plain`, gated, in the order of [`Mode::ALL`].
    pub scores: Vec<(Mode, ModeScore)>,
    /// The run's true events ([`System::true_events`]).
    pub truth: Vec<Event>,
    /// The events recognised in each of `scores`' tracks, scored against `truth`.
    pub events: Vec<(Mode, EventScores)>,
    /// Vision and fused tracking of `plain` without the quality gate.
    pub ungated: [ModeScore; 2],
    /// Vision and fused tracking of `dithered`, gated.
    pub dithered_scores: [ModeScore; 2],
    /// The closed loop with the scenario's moving pairs.
    pub moving: MovingRun,
    /// The same pairs standing at their first pose.
    pub still: MovingRun,
    /// Vision, RFID and fused tracking, gated, of the same room as the estimators model it
    /// (the scenario with [`WorldSpec::ideal`]); `None` when the scenario's world is that
    /// already.
    pub idealised: Option<Vec<(Mode, ModeScore)>>,
    /// The number of planned pairs, and of moving pairs.
    pairs: (usize, usize),
    /// The scenario's quality gate.
    gate: Option<f64>,
}

impl Evaluation {
    /// The steps of [`Evaluation::with_progress`].
    pub const STEPS: u64 = 11;

    /// Runs every part of the evaluation of `system`.
    ///
    /// # Errors
    /// Planner or tracker failures.
    pub fn new(system: &System) -> Result<Self> {
        Self::with_progress(system, |_| {})
    }

    /// [`Evaluation::new`], calling `step` with the name of each of its
    /// [`Evaluation::STEPS`] steps as it starts (for a progress bar).
    ///
    /// # Errors
    /// As [`Evaluation::new`].
    pub fn with_progress(system: &System, mut step: impl FnMut(&str)) -> Result<Self> {
        step("simulating the sensors");
        let plain = system.simulate(Dithering::Off)?;
        step("simulating the dithered sensors");
        let dithered = system.simulate(Dithering::On)?;
        let mut scores = Vec::new();
        for &m in &Mode::ALL {
            step(&format!("tracking ({})", m.name()));
            scores.push((m, system.track(&plain, m)?));
        }
        step("scoring the events");
        let truth = system.true_events()?;
        let events = scores
            .iter()
            .map(|(m, s)| Ok((*m, system.score_events(&truth, &s.events)?)))
            .collect::<Result<Vec<_>>>()?;
        step("tracking without the quality gate");
        let ungated = [system.track_with(&plain, Mode::Vision, None)?, system.track_with(&plain, Mode::Fused, None)?];
        step("tracking the dithered streams");
        let dithered_scores = [system.track(&dithered, Mode::Vision)?, system.track(&dithered, Mode::Fused)?];
        step("the moving pairs");
        let moving = system.run_moving(Dithering::Off)?;
        step("the moving pairs standing still");
        let still = system.run_standing()?;
        step("the same room as the models see it");
        let scenario = &system.scenario;
        let idealised = if scenario.world == WorldSpec::ideal() {
            None
        } else {
            let mut ideal = scenario.clone();
            ideal.world = WorldSpec::ideal();
            let ideal = System::new(ideal)?;
            let streams = ideal.simulate(Dithering::Off)?;
            Some(Mode::ALL.iter().map(|&m| Ok((m, ideal.track(&streams, m)?))).collect::<Result<Vec<_>>>()?)
        };
        let gate = scenario.quality.gate;
        Ok(Self {
            plain,
            dithered,
            scores,
            truth,
            events,
            ungated,
            dithered_scores,
            moving,
            still,
            idealised,
            pairs: (system.plan.pairs.len(), scenario.moving.pairs),
            gate,
        })
    }

    /// The score of one sensor choice on the plain streams, gated.
    pub fn score(&self, mode: Mode) -> &ModeScore {
        self.scores.iter().find(|(k, _)| *k == mode).map_or(&self.scores[0].1, |(_, s)| s)
    }

    /// The grid, row by row: each sensor choice gated; vision and fused ungated; vision and
    /// fused dithered; the moving pairs and the same pairs standing (fused); each sensor
    /// choice gated in the idealised room, when the scenario's world is not that.
    pub fn rows(&self) -> Vec<Choice<'_>> {
        let (fixed, moving) = (Cameras::Fixed(self.pairs.0), self.pairs.1);
        let row =
            |cameras, dithered, gate, mode, score| Choice { cameras, dithered, gate, mode, score, idealised: false };
        let mut rows: Vec<Choice<'_>> = self.scores.iter().map(|(m, s)| row(fixed, false, self.gate, *m, s)).collect();
        rows.push(row(fixed, false, None, Mode::Vision, &self.ungated[0]));
        rows.push(row(fixed, false, None, Mode::Fused, &self.ungated[1]));
        rows.push(row(fixed, true, self.gate, Mode::Vision, &self.dithered_scores[0]));
        rows.push(row(fixed, true, self.gate, Mode::Fused, &self.dithered_scores[1]));
        rows.push(row(Cameras::Moving(moving), false, self.gate, Mode::Fused, &self.moving.score));
        rows.push(row(Cameras::Standing(moving), false, self.gate, Mode::Fused, &self.still.score));
        for (m, s) in self.idealised.iter().flatten() {
            rows.push(Choice { idealised: true, ..row(fixed, false, self.gate, *m, s) });
        }
        rows
    }
}

impl System {
    /// [`System::run_moving`] with the moving pairs standing still at their first pose (the
    /// replanning period set beyond the run): what the moving pairs are compared with.
    ///
    /// # Errors
    /// As [`System::run_moving`].
    pub fn run_standing(&self) -> Result<MovingRun> {
        let mut still = self.scenario.clone();
        still.moving.replan_seconds = 2.0 * self.scenario.duration;
        System::new(still)?.run_moving(Dithering::Off)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn the_grid_has_every_choice_once_and_fusion_is_best_gated() {
        let mut scenario = Scenario::care_home();
        scenario.duration = 6.0;
        let system = System::new(scenario).expect("plans");
        let mut steps = Vec::new();
        let e = Evaluation::with_progress(&system, |s| steps.push(s.to_owned())).expect("runs");
        assert_eq!(steps.len() as u64, Evaluation::STEPS);
        let rows = e.rows();
        assert_eq!(rows.len(), 12);
        assert_eq!(rows.iter().filter(|r| r.idealised).count(), 3);
        assert_eq!(rows.iter().filter(|r| r.dithered).count(), 2);
        assert_eq!(rows.iter().filter(|r| r.gate.is_none()).count(), 2);
        assert!(matches!(rows[7].cameras, Cameras::Moving(_)));
        assert!(matches!(rows[8].cameras, Cameras::Standing(_)));
        assert!(e.score(Mode::Fused).ospa.len() == e.plain.frames.len());
        assert!(e.score(Mode::Fused).mean_ospa <= e.score(Mode::Rfid).mean_ospa);
    }
}
