//! An iteration that takes seconds (`Renderer::abandon_iterations_when`; `sppm render`: over
//! 2 s) runs as one submission per stage, the photon pass split into parts of about
//! `STAGE_SECONDS`, so that a stop request (SIGINT, SIGTERM) abandons it between
//! two stages instead of waiting for all of it: the state is put back as the iteration found it
//! (the snapshot every submission starts with) and the render ends with the iterations done.
//! The stages record the same commands as one submission, so the bits are the same.

use std::time::{Duration, Instant};

use crate::interface::*;

use super::{PassId, RenderError, Renderer, Stage};

/// About how long one stage (one part of the photon pass) may take.
const STAGE_SECONDS: f64 = 0.5;

impl<'a> Renderer<'a> {
    /// Iterations that took longer than `longer_than` (the one before them did) run in stages
    /// and are abandoned between two of them once `stop` returns true; `Renderer::render` then
    /// returns with the iterations done.
    pub fn abandon_iterations_when(&mut self, stop: impl Fn() -> bool + 'a, longer_than: Duration) {
        self.stop_check = Some((Box::new(stop), longer_than));
    }

    /// Whether the next iteration runs in stages (`abandon_iterations_when`).
    pub(super) fn stages_next_iteration(&self) -> bool {
        self.stop_check
            .as_ref()
            .is_some_and(|(_, longer_than)| self.last_iteration_seconds > longer_than.as_secs_f64())
    }

    /// The stages of iteration `iteration`, the photon pass in parts of about `STAGE_SECONDS`
    /// at its last measured time (the whole iteration's, before it was timed).
    fn stages(&self) -> Vec<Stage> {
        let photon_seconds = self
            .stats
            .pass_ms
            .iter()
            .find(|(label, _)| *label == super::photon_pass::PASS.name)
            .and_then(|(_, ms)| ms.last())
            .map_or(self.last_iteration_seconds, |ms| ms / 1e3);
        let pass = &super::passes::PASSES[PassId::PhotonPass as usize];
        let groups = pass.workgroups(&self.frame, &self.plan).max(1) as u32;
        let parts = ((photon_seconds / STAGE_SECONDS).ceil() as u32).clamp(1, groups);
        let per_part = groups.div_ceil(parts);
        let mut stages = vec![Stage::VisiblePoints];
        stages.extend(
            (0..groups)
                .step_by(per_part as usize)
                .map(|first| Stage::Photons {
                    groups: Some((first, (first + per_part).min(groups))),
                }),
        );
        stages.extend([Stage::Grid, Stage::Gather]);
        stages
    }

    /// Runs iteration `self.stats.iterations` one stage per submission; returns its counters,
    /// or None when the stop check asked to stop in between (the state is then restored).
    pub(super) fn submit_staged(&mut self) -> Result<Option<Counters>, RenderError> {
        let iteration = self.stats.iterations;
        let start = Instant::now();
        if self.moving_scene.is_some() {
            self.pose_for_iteration(iteration)?;
        }
        self.ctx
            .submit_and_wait("the state snapshot of a staged iteration", |rec| {
                self.record_submission_start(rec)
            })?;
        for stage in self.stages() {
            if self.stop_check.as_ref().is_some_and(|(stop, _)| stop()) {
                self.restore_state("restoring the state of an abandoned iteration")?;
                self.stats.elapsed += start.elapsed();
                return Ok(None);
            }
            let what = format!("iteration {} stage {stage:?}", iteration + 1);
            self.ctx.submit_and_wait(&what, |rec| {
                // Orders this submission after the stage before it.
                rec.barrier();
                self.record_stage(rec, iteration, stage, &mut None);
            })?;
        }
        self.batch_elapsed = start.elapsed();
        self.batch_timings = None;
        if let Some(profile) = self.profile.get_mut() {
            profile.host_span("staged iteration", start, Some(iteration));
        }
        self.read_counters().map(Some)
    }
}
