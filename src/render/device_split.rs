//! One render on several devices (`Renderer::on_devices`, `sppm render --device 0,1`). Every
//! iteration, each device traces its own range of the iteration's photon paths (by index, so
//! the same paths whatever the split), sorts them into its own grid and gathers them at every
//! hit point. The per-hit-point sums of the pass are 64-bit fixed point (photon_gather.comp), so
//! the host adds them across the devices exactly, in any order, and every device then takes the
//! same progressive update from the same sums. The camera (PPM: direct) pass runs on every
//! device, so each has the visible points without an exchange: on identical devices they are
//! the same bits, and so is the image, whatever the split. The ranges follow each device's
//! measured time per photon path, so a slow device does not hold the others up.
//!
//! Across processes (`Renderer::on_ranks`, ranks.rs: MPI ranks on several machines) the devices
//! of all ranks share one split, in rank order, and the sums, the counters and the measurements
//! are added or gathered over the ranks as well.
//!
//! Owns the split, its measurements and the exchange; the lead renderer (the first device's,
//! of rank 0) keeps the totals, resolves and writes checkpoints, the others follow.

use std::time::{Duration, Instant};

use crate::gpu::Submission;
use crate::interface::*;

use super::passes::{PassId, PASSES};
use super::{RenderError, Renderer, Stage};

/// Weight of the newest measurement in each device's smoothed time per photon path.
const THROUGHPUT_SMOOTHING: f64 = 0.5;

/// How the photon paths of an iteration are split across the devices, and what the exchange
/// of the pass sums cost.
pub(super) struct DeviceSplit {
    /// Per device, smoothed photon paths per second of its first submission (camera, photon,
    /// grid and gather passes); None before it was measured.
    throughput: Vec<Option<f64>>,
    /// Fixed fractions of the photon paths per device (`Renderer::fix_device_shares`).
    fixed: Option<Vec<f64>>,
    /// The last iteration's photon paths and busy seconds per device.
    last: Vec<(u64, f64)>,
    /// Bytes read from and written to the devices per iteration for the exchange.
    exchange_bytes: u64,
    /// Host milliseconds of each iteration's exchange.
    exchange_ms: Vec<f64>,
    /// The added pass sums, as 64-bit words (kept to spare an allocation every iteration).
    sums: Vec<u64>,
}

/// One device's part of the last iteration (`Renderer::device_shares`).
#[derive(Clone, Debug)]
pub struct DeviceShare {
    pub device: String,
    /// Fraction of the iteration's photon paths it traced.
    pub photon_fraction: f64,
    /// Seconds from submission to the end of its camera, photon, grid and gather passes.
    pub busy_seconds: f64,
}

/// What the exchange of the pass sums costs per iteration (`Renderer::exchange_cost`).
#[derive(Clone, Debug)]
pub struct ExchangeCost {
    /// Bytes read back from every device and written to every device.
    pub bytes_per_iteration: u64,
    /// Host milliseconds of each iteration's exchange: the reads, the adds and the writes.
    pub ms: Vec<f64>,
}

impl DeviceSplit {
    pub fn new(devices: usize) -> DeviceSplit {
        DeviceSplit {
            throughput: vec![None; devices],
            fixed: None,
            last: Vec::new(),
            exchange_bytes: 0,
            exchange_ms: Vec::new(),
            sums: Vec::new(),
        }
    }

    /// Each device's fraction of the photon paths: fixed, or in proportion to its measured
    /// throughput (equal until every device is measured).
    fn fractions(&self) -> Vec<f64> {
        if let Some(fixed) = &self.fixed {
            return fixed.clone();
        }
        let n = self.throughput.len();
        match self
            .throughput
            .iter()
            .copied()
            .collect::<Option<Vec<f64>>>()
        {
            Some(t) if t.iter().all(|x| *x > 0.0) => {
                let total: f64 = t.iter().sum();
                t.iter().map(|x| x / total).collect()
            }
            _ => vec![1.0 / n as f64; n],
        }
    }

    /// The photon pass's workgroups `[first, end)` of each device, in device order, covering
    /// `0..groups`.
    fn ranges(&self, groups: u32) -> Vec<(u32, u32)> {
        let mut cumulative = 0.0;
        let mut first = 0;
        let fractions = self.fractions();
        let last = fractions.len() - 1;
        fractions
            .iter()
            .enumerate()
            .map(|(i, f)| {
                cumulative += f;
                let end = if i == last {
                    groups
                } else {
                    ((cumulative * groups as f64).round() as u32).clamp(first, groups)
                };
                let range = (first, end);
                first = end;
                range
            })
            .collect()
    }

    /// Records an iteration's photon paths and busy seconds per device.
    fn measured(&mut self, last: Vec<(u64, f64)>) {
        for ((paths, seconds), smoothed) in last.iter().zip(&mut self.throughput) {
            if *paths == 0 || *seconds <= 0.0 {
                continue;
            }
            let now = *paths as f64 / seconds;
            *smoothed = Some(match *smoothed {
                Some(t) => t + THROUGHPUT_SMOOTHING * (now - t),
                None => now,
            });
        }
        self.last = last;
    }
}

/// Adds one device's pass sums, as little-endian 64-bit words, into `total`, wrapping. A
/// `PassSums` is 8 such words: M (with its zero pad above) and the `[lo, hi]` halves of each
/// fixed-point sum, so a word add is the exact 64-bit add of each (two's complement for the
/// Laplacian's); the all-reduce across ranks (ranks.rs) adds the same words.
fn add_words(total: &mut [u64], device: &[u8]) {
    for (t, word) in total.iter_mut().zip(device.chunks_exact(8)) {
        let bytes: [u8; 8] = word.try_into().expect("chunks_exact gives 8 bytes");
        *t = t.wrapping_add(u64::from_le_bytes(bytes));
    }
}

/// The counters the devices' photon paths add to: stored photons, photon rays, grid entries,
/// paths cut, paths done, flux cut and entries scanned (64-bit ones whole).
fn photon_counts(c: &Counters) -> [u64; 7] {
    let wide = |lo: u32, hi: u32| lo as u64 | (hi as u64) << 32;
    [
        c.photons_stored as u64,
        c.photon_rays as u64,
        c.grid_entries as u64,
        c.photon_paths_cut as u64,
        c.photon_paths_done as u64,
        wide(c.photon_flux_cut_lo, c.photon_flux_cut_hi),
        wide(c.grid_entries_scanned_lo, c.grid_entries_scanned_hi),
    ]
}

/// `lead`'s counters (the camera ones are the same on every device) with the photon counts
/// `counts` (`photon_counts`, summed over the devices).
fn with_photon_counts(lead: &Counters, counts: [u64; 7]) -> Counters {
    let [stored, rays, entries, cut, done, flux_cut, scanned] = counts;
    Counters {
        photons_stored: stored as u32,
        photon_rays: rays as u32,
        grid_entries: entries as u32,
        photon_paths_cut: cut as u32,
        photon_paths_done: done as u32,
        photon_flux_cut_lo: flux_cut as u32,
        photon_flux_cut_hi: (flux_cut >> 32) as u32,
        grid_entries_scanned_lo: scanned as u32,
        grid_entries_scanned_hi: (scanned >> 32) as u32,
        ..*lead
    }
}

impl<'a> Renderer<'a> {
    /// This device, then the others.
    fn devices(&self) -> impl Iterator<Item = &Renderer<'a>> {
        std::iter::once(self).chain(self.peers.iter())
    }

    /// The devices' names, joined by " + " when there are several.
    pub fn device_label(&self) -> String {
        let names: Vec<&str> = self.devices().map(|d| d.ctx.info.name.as_str()).collect();
        match self.ranks {
            Some(ranks) => format!(
                "{} (rank {} of {})",
                names.join(" + "),
                ranks.rank(),
                ranks.count()
            ),
            None => names.join(" + "),
        }
    }

    /// Whether the lead says `flag` (the lead's own `flag` in one process).
    pub(super) fn lead_decides(&self, flag: bool) -> bool {
        self.ranks.map_or(flag, |r| r.lead_says(flag))
    }

    /// Whether `flag` holds on any rank (on this one in one process).
    fn on_any_rank(&self, flag: bool) -> bool {
        let mut count = [flag as u64];
        if let Some(r) = self.ranks {
            r.sum(&mut count);
        }
        count[0] > 0
    }

    /// This process's devices' places in the split: the first one's, and how many.
    fn local_devices(&self) -> (usize, usize) {
        let local = 1 + self.peers.len();
        (self.ranks.map_or(0, |r| r.rank()) * local, local)
    }

    /// Splits the photon paths across the devices in the fractions `shares` (in device order,
    /// summing to 1) instead of by measured throughput: the tests show the bits do not depend
    /// on the split. Ignored on one device.
    pub fn fix_device_shares(&mut self, shares: &[f64]) {
        if let Some(split) = &mut self.split {
            let total: f64 = shares.iter().sum();
            if shares.len() == split.throughput.len() && total > 0.0 {
                split.fixed = Some(shares.iter().map(|s| s / total).collect());
            }
        }
    }

    /// Each device's part of the last iteration (those of other ranks named by their rank);
    /// empty on one device or before an iteration.
    pub fn device_shares(&self) -> Vec<DeviceShare> {
        let Some(split) = &self.split else {
            return Vec::new();
        };
        let (first, local) = self.local_devices();
        let names: Vec<String> = self.devices().map(|d| d.ctx.info.name.clone()).collect();
        let total: u64 = split.last.iter().map(|(paths, _)| paths).sum();
        split
            .last
            .iter()
            .enumerate()
            .map(|(i, (paths, seconds))| DeviceShare {
                device: match i.checked_sub(first).filter(|k| *k < local) {
                    Some(k) => names[k].clone(),
                    None => format!("rank {}", i / local),
                },
                photon_fraction: *paths as f64 / total.max(1) as f64,
                busy_seconds: *seconds,
            })
            .collect()
    }

    /// The exchange's bytes and times per iteration; None on one device.
    pub fn exchange_cost(&self) -> Option<ExchangeCost> {
        self.split.as_ref().map(|s| ExchangeCost {
            bytes_per_iteration: s.exchange_bytes,
            ms: s.exchange_ms.clone(),
        })
    }

    /// The first submission of a split iteration: the visible points, this device's photon
    /// paths (workgroups `range`), its grid and its pass sums.
    fn record_split_sums(&self, rec: &mut crate::gpu::Recorder, iteration: u32, range: (u32, u32)) {
        self.record_submission_start(rec);
        let photons = Stage::Photons {
            groups: Some(range),
        };
        for stage in [
            Stage::VisiblePoints,
            photons,
            Stage::Grid,
            Stage::GatherSums,
        ] {
            self.record_stage(rec, iteration, stage, &mut None);
        }
        // The sums to the host for the exchange, in the same submission.
        let sums = self.buffers().get(BINDING_PASS_SUMS);
        rec.copy_buffer(sums, 0, self.exchange_buffer(), 0, sums.size);
        rec.barrier_to_host();
    }

    /// The second submission of a split iteration: the added sums from the host, then the
    /// update.
    fn record_split_update(&self, rec: &mut crate::gpu::Recorder, iteration: u32) {
        let sums = self.buffers().get(BINDING_PASS_SUMS);
        rec.barrier();
        rec.copy_buffer(self.exchange_buffer(), 0, sums, 0, sums.size);
        rec.barrier();
        self.record_stage(rec, iteration, Stage::UpdateFromSums, &mut None);
    }

    fn exchange_buffer(&self) -> &crate::gpu::GpuBuffer {
        self.exchange_buffer
            .as_ref()
            .expect("a render on several devices has its exchange buffer")
    }

    /// Waits for one submission per device; returns the seconds from `start` until each was
    /// done (polled, so that a fast device's time is not the slowest's).
    fn wait_for_all(submissions: Vec<Submission>, start: Instant) -> Result<Vec<f64>, RenderError> {
        let mut done: Vec<Option<f64>> = vec![None; submissions.len()];
        while done.iter().any(Option::is_none) {
            for (submission, seconds) in submissions.iter().zip(&mut done) {
                if seconds.is_none() && submission.is_done()? {
                    *seconds = Some(start.elapsed().as_secs_f64());
                }
            }
            if done.iter().any(Option::is_none) {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        for submission in submissions {
            submission.wait()?;
        }
        Ok(done.into_iter().flatten().collect())
    }

    /// Adds every device's pass sums (of every rank), which the first submission left in its
    /// exchange buffer, and writes the total into every exchange buffer; returns the bytes read
    /// and written there and, across ranks, through the all-reduce.
    fn exchange_pass_sums(&mut self) -> Result<u64, RenderError> {
        let bytes = self.frame.hit_point_count as usize * std::mem::size_of::<PassSums>();
        let split = self.split.as_mut().expect("a split render has its split");
        // As 64-bit words (`add_words`).
        let mut total = std::mem::take(&mut split.sums);
        total.clear();
        total.resize(bytes / 8, 0);
        let mut moved = 0;
        for device in self.devices() {
            add_words(&mut total, &device.exchange_buffer().mapped()?[..bytes]);
            moved += bytes as u64;
        }
        if let Some(ranks) = self.ranks {
            ranks.sum(&mut total);
            moved += 2 * bytes as u64;
        }
        let added: &[u8] = bytemuck::cast_slice(&total);
        let peers = self.peers.iter_mut().map(|p| &mut p.exchange_buffer);
        for buffer in std::iter::once(&mut self.exchange_buffer).chain(peers) {
            let host = buffer
                .as_mut()
                .expect("a render on several devices has its exchange buffer")
                .mapped_mut()?;
            host[..bytes].copy_from_slice(added);
            moved += bytes as u64;
        }
        self.split
            .as_mut()
            .expect("a split render has its split")
            .sums = total;
        Ok(moved)
    }

    /// The iteration's counters: the photon counts summed over this process's devices and the
    /// ranks, the camera counts the lead's.
    fn counters_over_ranks(&self, counters: &[Counters]) -> Counters {
        let mut counts = [0u64; 7];
        for c in counters {
            for (sum, count) in counts.iter_mut().zip(photon_counts(c)) {
                *sum += count;
            }
        }
        if let Some(ranks) = self.ranks {
            ranks.sum(&mut counts);
        }
        with_photon_counts(&counters[0], counts)
    }

    /// Every device's (photon paths, busy seconds) of the iteration, of every rank in order.
    fn measurements_over_ranks(&self, local: Vec<(u64, f64)>) -> Vec<(u64, f64)> {
        let Some(ranks) = self.ranks else {
            return local;
        };
        let flat: Vec<f64> = local.iter().flat_map(|(p, s)| [*p as f64, *s]).collect();
        ranks
            .gather(&flat)
            .chunks(2)
            .map(|pair| (pair[0] as u64, pair[1]))
            .collect()
    }

    /// The first submission of iteration `iteration` on every device, each its `ranges` entry
    /// of the photon pass's workgroups; returns their counters and busy seconds from `start`.
    fn submit_split_sums(
        &self,
        iteration: u32,
        ranges: &[(u32, u32)],
        start: Instant,
    ) -> Result<(Vec<Counters>, Vec<f64>), RenderError> {
        let what = format!(
            "iteration {} on {} devices (camera, photon, grid and gather passes)",
            iteration + 1,
            self.split.as_ref().map_or(1, |s| s.throughput.len())
        );
        let submissions = self
            .devices()
            .zip(ranges)
            .map(|(d, range)| {
                d.ctx
                    .submit(&what, |rec| d.record_split_sums(rec, iteration, *range))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let busy = Renderer::wait_for_all(submissions, start)?;
        let counters = self
            .devices()
            .map(|d| d.read_counters())
            .collect::<Result<Vec<_>, _>>()?;
        Ok((counters, busy))
    }

    /// After an overflow on some device (of some rank): every device put back as the iteration
    /// found it, those whose photons did not fit (`counters`) with larger buffers.
    fn restore_after_overflow(&mut self, counters: &[Counters]) -> Result<(), RenderError> {
        let mut peers = std::mem::take(&mut self.peers);
        let devices = std::iter::once(&mut *self).chain(peers.iter_mut());
        let restored = devices.zip(counters).try_for_each(|(d, c)| {
            if d.fits(c) {
                d.restore_state("restoring the state before an overflowed submission")
            } else {
                d.restore_and_grow(c.photons_peak, c.grid_entries_peak)
            }
        });
        self.peers = peers;
        restored
    }

    /// One iteration on every device: each device's share of the photon paths and its pass
    /// sums, the exchange, then the same update on every device. An iteration whose photons
    /// did not fit some device's buffers is run again on all, from the state it started with.
    pub(super) fn run_split_iteration(&mut self) -> Result<(), RenderError> {
        let iteration = self.stats.iterations;
        if self.moving_scene.is_some() {
            self.pose_for_iteration(iteration)?;
            for peer in &mut self.peers {
                peer.pose_for_iteration(iteration)?;
            }
        }
        let pass = &PASSES[PassId::PhotonPass as usize];
        let groups = pass.workgroups(&self.frame, &self.plan).max(1) as u32;
        let workgroup = self.pipelines[PassId::PhotonPass].workgroup_size as u64;
        let photons = self.frame.photons_per_pass as u64;
        let (first_device, local) = self.local_devices();
        let (counters, busy, ranges, start) = loop {
            let split = self.split.as_ref().expect("a split render has its split");
            let ranges = split.ranges(groups)[first_device..first_device + local].to_vec();
            let start = Instant::now();
            let (counters, busy) = self.submit_split_sums(iteration, &ranges, start)?;
            let overflowed = !self.devices().zip(&counters).all(|(d, c)| d.fits(c));
            if !self.on_any_rank(overflowed) {
                break (counters, busy, ranges, start);
            }
            // The wasted submission still counts against --time.
            self.stats.elapsed += start.elapsed();
            self.restore_after_overflow(&counters)?;
        };
        let exchange_start = Instant::now();
        let moved = self.exchange_pass_sums()?;
        let exchange_ms = exchange_start.elapsed().as_secs_f64() * 1e3;
        let what = format!("iteration {} update from the added sums", iteration + 1);
        let updates = self
            .devices()
            .map(|d| {
                d.ctx
                    .submit(&what, |rec| d.record_split_update(rec, iteration))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Renderer::wait_for_all(updates, start)?;
        let paths = ranges
            .iter()
            .map(|(first, end)| {
                (*end as u64 * workgroup).min(photons) - (*first as u64 * workgroup).min(photons)
            })
            .collect::<Vec<_>>();
        let measured = self.measurements_over_ranks(paths.into_iter().zip(busy).collect());
        let combined = self.counters_over_ranks(&counters);
        let split = self.split.as_mut().expect("a split render has its split");
        split.measured(measured);
        split.exchange_bytes = moved;
        split.exchange_ms.push(exchange_ms);
        self.batch_elapsed = start.elapsed();
        self.batch_timings = None;
        if let Some(profile) = self.profile.get_mut() {
            profile.host_span("split iteration", start, Some(iteration));
        }
        self.finish_batch(1, &combined)?;
        let (iterations, emitted) = (self.stats.iterations, self.stats.photons_emitted);
        for peer in &mut self.peers {
            // What the peers' push constants read.
            peer.stats.iterations = iterations;
            peer.stats.photons_emitted = emitted;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_every_workgroup_once_in_device_order() {
        let mut split = DeviceSplit::new(3);
        for groups in [0, 1, 2, 5, 1000] {
            let ranges = split.ranges(groups);
            assert_eq!(ranges.len(), 3);
            assert_eq!(ranges[0].0, 0);
            assert_eq!(ranges[2].1, groups);
            for pair in ranges.windows(2) {
                assert_eq!(pair[0].1, pair[1].0, "{ranges:?}");
            }
        }
        split.measured(vec![(100, 1.0), (300, 1.0), (0, 1.0)]);
        // The third device is not measured yet: equal shares.
        assert_eq!(split.ranges(300), vec![(0, 100), (100, 200), (200, 300)]);
        split.measured(vec![(100, 1.0), (300, 1.0), (600, 1.0)]);
        assert_eq!(split.ranges(1000), vec![(0, 100), (100, 400), (400, 1000)]);
    }

    #[test]
    fn pass_sums_add_as_words_with_carry_and_wrap_for_negative_values() {
        let device = |sums: PassSums| bytemuck::bytes_of(&sums).to_vec();
        let one = PassSums {
            photons: 3,
            phi_r: [u32::MAX, 0],
            laplacian_g: [u32::MAX, u32::MAX], // -1
            ..PassSums::default()
        };
        let other = PassSums {
            photons: 4,
            phi_r: [1, 0],
            laplacian_g: [5, 0],
            ..PassSums::default()
        };
        let mut total = vec![0u64; std::mem::size_of::<PassSums>() / 8];
        add_words(&mut total, &device(one));
        add_words(&mut total, &device(other));
        let sum: &PassSums = bytemuck::from_bytes(bytemuck::cast_slice(&total));
        assert_eq!(sum.photons, 7);
        assert_eq!(sum.pad0, 0);
        // The carry out of the low half reaches the high one.
        assert_eq!(sum.phi_r, [0, 1]);
        // -1 + 5 = 4 in two's complement.
        assert_eq!(sum.laplacian_g, [4, 0]);
        assert_eq!(sum.phi_g, [0, 0]);
    }

    #[test]
    fn photon_counts_round_trip_and_keep_the_lead_camera_counts() {
        let lead = Counters {
            camera_rays: 11,
            photons_stored: 2,
            photon_flux_cut_lo: u32::MAX,
            photon_flux_cut_hi: 1,
            ..Counters::default()
        };
        let mut counts = photon_counts(&lead);
        counts[5] += 1;
        let back = with_photon_counts(&lead, counts);
        assert_eq!(back.camera_rays, 11);
        assert_eq!(back.photons_stored, 2);
        assert_eq!((back.photon_flux_cut_lo, back.photon_flux_cut_hi), (0, 2));
    }
}
