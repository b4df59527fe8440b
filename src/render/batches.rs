//! Submissions: a batch of iterations recorded into one command buffer, run and waited for,
//! its counters read back and checked, and the photon buffers grown and the batch re-run when
//! its photons did not fit; the batch size follows the measured iteration time.

use super::*;

impl Renderer<'_> {
    /// Runs `count` iterations in one submission (a long one in stages, staged_iteration.rs)
    /// and waits for them; false when a stop abandoned it. A submission whose photons did not
    /// fit their buffers is run again, from the state it started with, with larger ones.
    pub(super) fn run_batch(&mut self, count: u32) -> Result<bool, RenderError> {
        if self.split.is_some() {
            debug_assert_eq!(count, 1);
            self.run_split_iteration()?;
            return Ok(true);
        }
        loop {
            let counters = if count == 1 && self.stages_next_iteration() {
                match self.submit_staged()? {
                    Some(counters) => counters,
                    None => return Ok(false),
                }
            } else {
                self.submit_batch(count)?
            };
            let photons_cut_short = self.photon_paths_cut_short(&counters, count);
            let camera_cut_short = self.camera_paths_cut_short(&counters, count);
            if self.fits(&counters) && !photons_cut_short && !camera_cut_short {
                self.finish_batch(count, &counters)?;
                self.fit_capacity(&counters)?;
                return Ok(true);
            }
            // The wasted submission still counts against --time.
            self.stats.elapsed += self.batch_elapsed;
            if photons_cut_short || camera_cut_short {
                self.restore_state("restoring the state before paths were cut short")?;
                if photons_cut_short {
                    self.halve_paths_per_invocation();
                }
                if camera_cut_short {
                    self.halve_camera_paths_per_invocation();
                }
            } else {
                self.restore_and_grow(counters.photons_peak, counters.grid_entries_peak)?;
            }
        }
    }

    /// Records and waits for `count` iterations; returns the counters they left.
    fn submit_batch(&mut self, count: u32) -> Result<Counters, RenderError> {
        let first = self.stats.iterations;
        let start = Instant::now();
        if self.moving_scene.is_some() {
            // One iteration per submission: the scene is posed at its time before it.
            debug_assert_eq!(count, 1);
            self.pose_for_iteration(first)?;
        }
        let mut timer = self.timer.take();
        let what = format!(
            "iterations {} to {} (camera, photon, grid and gather passes)",
            first + 1,
            first + count
        );
        let result = self.ctx.submit_and_wait(&what, |rec| {
            if let Some(t) = timer.as_mut() {
                t.reset(rec);
            }
            self.record_submission_start(rec);
            for i in 0..count {
                self.record_iteration(rec, first + i, &mut timer);
            }
        });
        self.batch_elapsed = start.elapsed();
        let timings = match (&timer, &result) {
            (Some(t), Ok(())) => Some(t.read(self.ctx)?),
            _ => None,
        };
        self.timer = timer;
        result?;
        if let Some(profile) = self.profile.get_mut() {
            let name = format!("submit and wait: {count} iteration(s)");
            let submitted_us = profile.host_span(&name, start, Some(first));
            profile.gpu_spans(submitted_us, timings.as_deref().unwrap_or(&[]));
        }
        self.batch_timings = timings;
        self.read_counters()
    }

    /// What every submission of iterations starts with: the lasting state copied aside (to
    /// run it again after an overflow, or to abandon it), the counters zeroed.
    pub(super) fn record_submission_start(&self, rec: &mut Recorder) {
        self.buffers().record_snapshot(rec, false);
        rec.fill(
            self.buffers().get(BINDING_COUNTERS),
            0,
            ash::vk::WHOLE_SIZE,
            0,
        );
        rec.barrier();
    }

    /// Puts the lasting state back as the last submission found it (`record_submission_start`).
    pub(super) fn restore_state(&self, what: &str) -> Result<(), RenderError> {
        self.ctx.submit_and_wait(what, |rec| {
            self.buffers().record_snapshot(rec, true);
        })?;
        Ok(())
    }

    /// Whether the photons of a submission that left `counters` fitted their buffers.
    pub(super) fn fits(&self, counters: &Counters) -> bool {
        self.capacity
            .holds(counters.photons_peak, counters.grid_entries_peak)
    }

    /// The counters the last submission left.
    pub(super) fn read_counters(&self) -> Result<Counters, RenderError> {
        Ok(*bytemuck::from_bytes(
            &self.ctx.download(self.buffers().get(BINDING_COUNTERS))?
                [..std::mem::size_of::<Counters>()],
        ))
    }

    /// Puts back the state the last submission started from and makes room for `photons`
    /// photons and `entries` grid entries per pass.
    pub(super) fn restore_and_grow(
        &mut self,
        photons: u32,
        entries: u32,
    ) -> Result<(), RenderError> {
        let start = Instant::now();
        self.restore_state("restoring the state before an overflowed submission")?;
        let capacity =
            self.capacity
                .grown(photons, entries, photon_limits(self.ctx, &self.settings))?;
        self.set_capacity(capacity)?;
        if let Some(profile) = self.profile.get_mut() {
            profile.host_span("restore and grow the photon buffers", start, None);
        }
        Ok(())
    }

    /// Makes the photon and grid buffers smaller when they are far larger than the passes of
    /// the last submission needed (`PhotonCapacity::fitted`). The sums do not change: the
    /// gather counts each photon from its own cell, whatever bucket that cell hashes to.
    fn fit_capacity(&mut self, counters: &Counters) -> Result<(), RenderError> {
        let limits = photon_limits(self.ctx, &self.settings);
        let (photons, entries) = (counters.photons_peak, counters.grid_entries_peak);
        if let Some(capacity) = self.capacity.fitted(photons, entries, limits) {
            self.set_capacity(capacity)?;
        }
        Ok(())
    }

    /// Replaces the photon and grid buffers with ones of `capacity` (the device must be idle).
    pub(super) fn set_capacity(&mut self, capacity: PhotonCapacity) -> Result<(), RenderError> {
        self.capacity = capacity;
        self.frame.hash_cells = self.capacity.hash_cells;
        self.frame.photon_capacity = self.capacity.photons;
        self.frame.grid_entry_capacity = self.capacity.entries;
        let ctx = self.ctx;
        let bindings = &self.bindings;
        let buffers = self
            .buffers
            .as_mut()
            .expect("buffers exist for the renderer's whole life");
        buffers.resize_photon_buffers(ctx, bindings, &self.frame)?;
        ctx.upload(
            buffers.get(BINDING_FRAME),
            0,
            bytemuck::bytes_of(&self.frame),
        )?;
        Ok(())
    }

    /// Adds a finished submission's counters and timings to the render's totals.
    pub(super) fn finish_batch(
        &mut self,
        count: u32,
        counters: &Counters,
    ) -> Result<(), RenderError> {
        if let Some(timings) = self.batch_timings.take() {
            let frame = &self.frame;
            let workgroup = self.plan.workgroup_size;
            self.dispatch_sizes.measured(&timings, |name| {
                let pass = pass_named(name).filter(|p| p.invocations.bounded())?;
                Some(pass.invocations.count(frame, workgroup))
            });
            for t in timings {
                self.stats.record_pass(t.label, t.ms);
            }
        }
        let elapsed = self.batch_elapsed;
        check_paths_done(
            counters,
            self.camera_paths_launched(count),
            count as u64 * self.settings.photons_per_iteration as u64,
            count as u64 * self.settings.hit_point_count(),
        )?;
        self.stats.iterations += count;
        self.stats.photon_paths_per_invocation = self.frame.photon_paths_per_invocation;
        self.stats.camera_paths_per_invocation = self.frame.camera_paths_per_invocation;
        self.stats.photons_emitted += count as u64 * self.settings.photons_per_iteration as u64;
        self.stats.camera_rays += counters.camera_rays as u64;
        self.stats.photon_rays += counters.photon_rays as u64;
        self.stats.grid_entries += counters.grid_entries as u64;
        for (section, sum) in self.stats.photon_section_cycles.iter_mut().enumerate() {
            *sum += counters.photon_section_cycles(section as u32);
        }
        self.stats.grid_entries_scanned += ((counters.grid_entries_scanned_hi as u64) << 32)
            | counters.grid_entries_scanned_lo as u64;
        self.stats.camera_paths_cut += counters.camera_paths_cut as u64;
        self.stats.photon_paths_cut += counters.photon_paths_cut as u64;
        let flux_cut =
            ((counters.photon_flux_cut_hi as u64) << 32) | counters.photon_flux_cut_lo as u64;
        self.stats.photon_flux_cut += flux_cut as f64 * self.frame.fixed_to_flux as f64;
        self.stats.elapsed += elapsed;
        // Aim for about a quarter second per submission: responsive progress, little overhead.
        let per_iteration = elapsed.as_secs_f64() / count as f64;
        self.last_iteration_seconds = per_iteration;
        // The u32 ray counters hold one submission: at most 2^26 photon paths of <= 32 rays.
        let cap = ((1u32 << 26) / self.settings.photons_per_iteration.max(1)).clamp(1, MAX_BATCH);
        self.batch = ((0.25 / per_iteration.max(1e-6)) as u32).clamp(1, cap);
        Ok(())
    }
}
