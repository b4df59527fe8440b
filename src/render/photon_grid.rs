//! Host side of the photon grid: shaders/photon_count.comp, grid_scan.comp (three phases) and
//! photon_scatter.comp, a counting sort of the pass's stored photons into hash buckets, one
//! entry per photon and grid level that holds hit points (shaders/lib/grid.glsl); and the sizes
//! of the photon and grid buffers, which follow what the passes need.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{PhotonHit, GRID_ENTRY_LEVEL_SHIFT, SCAN_TILE};

use super::{RenderError, RenderSettings, Renderer};

/// Room for the photons of one pass and their grid entries. The passes count what they needed
/// even past it (`Counters::photons_peak`, `grid_entries_peak`); a submission that needed more
/// is run again from its start with larger buffers (`Renderer::run_batch`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhotonCapacity {
    pub photons: u32,
    pub entries: u32,
    /// Hash buckets, a power of two (`HASH_ENTRIES_PER_CELL` entries of the capacity each).
    pub hash_cells: u32,
}

/// Photons a pass may store before it is measured: this many per photon path (the bundled
/// scenes store 1.5 to 3), unless the paths' depth limit allows fewer.
const INITIAL_PHOTONS_PER_PATH: u64 = 4;
/// Entries of the capacity per hash bucket: a gather scans a bucket's every entry, the scan
/// every bucket.
const HASH_ENTRIES_PER_CELL: u32 = 2;
/// Headroom over the measured need when the buffers grow.
const GROWTH: f64 = 1.5;

impl PhotonCapacity {
    /// Capacity for `settings` before anything is measured, within `max_range` bytes per buffer.
    pub fn initial(settings: &RenderSettings, max_range: u64) -> PhotonCapacity {
        let paths = settings.photons_per_iteration as u64;
        let photons = (paths * INITIAL_PHOTONS_PER_PATH.min(settings.max_depth as u64)).max(1024);
        PhotonCapacity::holding(photons, 2 * photons, max_range)
    }

    fn holding(photons: u64, entries: u64, max_range: u64) -> PhotonCapacity {
        // Grid entries keep the photon index in GRID_ENTRY_LEVEL_SHIFT bits.
        let photon_limit =
            (max_range / std::mem::size_of::<PhotonHit>() as u64).min(1 << GRID_ENTRY_LEVEL_SHIFT);
        let entry_limit = max_range / 4;
        let photons = photons.min(photon_limit).max(1) as u32;
        let entries = entries.min(entry_limit).max(1) as u32;
        let hash_cells = (entries / HASH_ENTRIES_PER_CELL)
            .max(SCAN_TILE)
            .checked_next_power_of_two()
            .unwrap_or(1 << 31)
            .min((entry_limit as u32).next_power_of_two().max(SCAN_TILE));
        PhotonCapacity {
            photons,
            entries,
            hash_cells,
        }
    }

    /// Whether a submission whose passes needed `photons` and `entries` at most fit.
    pub fn holds(&self, photons: u32, entries: u32) -> bool {
        photons <= self.photons && entries <= self.entries
    }

    /// A capacity that holds `photons` and `entries` with headroom, or an error when one buffer
    /// would pass the device's `max_range`.
    pub fn grown(
        &self,
        photons: u32,
        entries: u32,
        max_range: u64,
    ) -> Result<PhotonCapacity, RenderError> {
        let want = |need: u32, have: u32| ((need as f64 * GROWTH) as u64).max(have as u64);
        let photon_bytes = photons as u64 * std::mem::size_of::<PhotonHit>() as u64;
        let entry_bytes = entries as u64 * 4;
        if photon_bytes > max_range
            || entry_bytes > max_range
            || photons >= 1 << GRID_ENTRY_LEVEL_SHIFT
        {
            return Err(RenderError::Settings(format!(
                "one photon pass stored {photons} photons ({photon_bytes} bytes) in {entries} grid entries ({entry_bytes} bytes), more than the device's maxStorageBufferRange of {max_range} bytes; use fewer --photons per iteration"
            )));
        }
        Ok(PhotonCapacity::holding(
            want(photons, self.photons),
            want(entries, self.entries),
            max_range,
        ))
    }
}

impl Renderer<'_> {
    /// Counting sort of the stored photons into the hash buckets: count, scan, scatter.
    pub(super) fn photon_grid(
        &self,
        rec: &mut Recorder,
        iteration: u32,
        timer: &mut Option<PassTimer>,
    ) {
        let photons = self.frame.photon_grid[0];
        let cells = self.frame.image[3];
        let bindings = &self.bindings;
        let count = &self.pipelines.photon_count;
        rec.dispatch(
            count,
            bindings,
            bytemuck::bytes_of(&self.push(iteration, 0)),
            count.groups_for(photons),
            timer.as_mut(),
        );
        rec.barrier();
        let scan = &self.pipelines.grid_scan;
        for (phase, groups) in [(0, cells / SCAN_TILE), (1, 1), (2, cells / SCAN_TILE)] {
            rec.dispatch(
                scan,
                bindings,
                bytemuck::bytes_of(&self.push(iteration, phase)),
                groups,
                timer.as_mut(),
            );
            rec.barrier();
        }
        let scatter = &self.pipelines.photon_scatter;
        rec.dispatch(
            scatter,
            bindings,
            bytemuck::bytes_of(&self.push(iteration, 0)),
            scatter.groups_for(photons),
            timer.as_mut(),
        );
        rec.barrier();
    }
}
