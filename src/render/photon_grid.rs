//! The photon grid: shaders/photon_count.comp, grid_scan.comp (three phases) and
//! photon_scatter.comp, a counting sort of the pass's stored photons into hash buckets, one
//! entry per photon and grid level that holds hit points (shaders/lib/grid.glsl). Owns the grid's
//! buffers and the photon capacity, the room the photon and grid buffers have, which grows with
//! what the passes need.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{
    FrameConstants, GridEntry, PhotonHit, BINDING_GRID_COUNT, BINDING_GRID_END,
    BINDING_GRID_ENTRIES, BINDING_SCAN_BLOCKS, GRID_ENTRY_LEVEL_SHIFT, GRID_ENTRY_TEXELS,
    PHOTON_TEXELS, SCAN_BLOCK, SCAN_TILE,
};
use crate::shaders;

use super::passes::{no_buffers, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderError, RenderSettings, Renderer, SettingsError};

pub(super) const PHOTON_COUNT: Pass = Pass {
    id: PassId::PhotonCount,
    name: "photon_count",
    spirv: shaders::PHOTON_COUNT,
    section_clocks_spirv: None,
    workgroup_size: None,
    invocations: Invocations::PhotonSlots,
    timed_spans: 1,
    buffers: no_buffers,
    capacity_buffers: |frame| vec![(BINDING_GRID_COUNT, "photon grid counts", cells_bytes(frame))],
    lasting: &[],
    zeroed_each_iteration: &[BINDING_GRID_COUNT],
    schedule: |_| Some("every iteration, one entry per photon and occupied grid level".into()),
};

pub(super) const GRID_SCAN: Pass = Pass {
    id: PassId::GridScan,
    name: "grid_scan",
    spirv: shaders::GRID_SCAN,
    section_clocks_spirv: None,
    workgroup_size: Some(SCAN_BLOCK),
    invocations: Invocations::ScanTiles,
    timed_spans: 3,
    buffers: no_buffers,
    capacity_buffers: scan_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule: |_| Some("every iteration, 3 phases".into()),
};

pub(super) const PHOTON_SCATTER: Pass = Pass {
    id: PassId::PhotonScatter,
    name: "photon_scatter",
    spirv: shaders::PHOTON_SCATTER,
    section_clocks_spirv: None,
    workgroup_size: None,
    invocations: Invocations::PhotonSlots,
    timed_spans: 1,
    buffers: no_buffers,
    capacity_buffers: |frame| {
        let entries = frame.grid_entry_capacity as u64 * GRID_ENTRY_BYTES;
        vec![(BINDING_GRID_ENTRIES, "photon grid entries", entries)]
    },
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule: |_| Some("every iteration".into()),
};

/// Bytes of one grid entry (`GridEntry`: a copy of the photon, with its level).
pub(super) const GRID_ENTRY_BYTES: u64 = std::mem::size_of::<GridEntry>() as u64;

/// A u32 per hash cell.
fn cells_bytes(frame: &FrameConstants) -> u64 {
    frame.hash_cells as u64 * 4
}

fn scan_buffers(frame: &FrameConstants) -> Vec<PlannedBuffer> {
    let tiles = (frame.hash_cells as u64 / SCAN_TILE as u64).max(1);
    vec![
        (BINDING_GRID_END, "photon grid ends", cells_bytes(frame)),
        (BINDING_SCAN_BLOCKS, "scan block sums", tiles * 4),
    ]
}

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
/// Headroom over the measured need when the buffers grow or are fitted.
const GROWTH: f64 = 1.5;
/// Buffers this many times larger than their fitted size are fitted to the need: the count and
/// scatter dispatches cover the whole photon capacity and the scan every hash cell, so room
/// nobody uses costs time every iteration (the first estimate, four photons per path, is two
/// to four times what the bundled scenes store).
const FIT_ABOVE: f64 = 2.0;
/// The fewest photons a capacity holds (the initial estimate's floor too).
const MIN_PHOTONS: u64 = 1024;

/// What bounds the photon buffers on a device.
#[derive(Clone, Copy, Debug)]
pub struct PhotonLimits {
    /// maxStorageBufferRange, bytes: the hash cells' count and end buffers, which the passes
    /// reach as storage buffers.
    pub max_range: u64,
    /// maxMemoryAllocationSize, bytes: the photon and grid-entry buffers, which the passes reach
    /// through texel views past maxStorageBufferRange (`PAST_RANGE_BUFFERS`, resources.rs).
    pub max_allocation: u64,
    /// Invocations one dispatch of photon_count or photon_scatter can have
    /// (maxComputeWorkGroupCount[0] times the workgroup size).
    pub max_invocations: u64,
    /// maxTexelBufferElements: the passes access the photons (`PHOTON_TEXELS` texels each)
    /// and the grid entries (`GRID_ENTRY_TEXELS` each) through texel views.
    pub max_texels: u64,
    /// A cap on the hash cells beyond the device's: `u64::MAX` but under the `hash-cells`
    /// test fault (src/gpu/faults.rs).
    pub max_hash_cells: u64,
}

impl PhotonLimits {
    /// Photons the buffers may hold: an allocation, its texel view, a dispatch's invocations,
    /// and the GRID_ENTRY_LEVEL_SHIFT bits of a grid entry's photon index.
    fn max_photons(&self) -> u64 {
        let photon_bytes = std::mem::size_of::<PhotonHit>() as u64;
        (self.max_allocation / photon_bytes)
            .min(self.max_texels / PHOTON_TEXELS as u64)
            .min(self.max_invocations)
            .min((1 << GRID_ENTRY_LEVEL_SHIFT) - 1)
    }

    /// Grid entries the buffer may hold: an allocation and its texel view (`GRID_ENTRY_TEXELS`
    /// texels each).
    fn max_entries(&self) -> u64 {
        (self.max_allocation / GRID_ENTRY_BYTES).min(self.max_texels / GRID_ENTRY_TEXELS as u64)
    }

    /// Hash cells: a u32 each in the count and end buffers and a texel of their views.
    fn max_cells(&self) -> u64 {
        (self.max_range / 4)
            .min(self.max_texels)
            .min(self.max_hash_cells)
    }
}

impl PhotonCapacity {
    /// Capacity for `settings` before anything is measured, within `limits`.
    pub fn initial(settings: &RenderSettings, limits: PhotonLimits) -> PhotonCapacity {
        let paths = settings.photons_per_iteration as u64;
        let photons =
            (paths * INITIAL_PHOTONS_PER_PATH.min(settings.max_depth as u64)).max(MIN_PHOTONS);
        PhotonCapacity::holding(photons, 2 * photons, limits)
    }

    fn holding(photons: u64, entries: u64, limits: PhotonLimits) -> PhotonCapacity {
        let photon_limit = limits.max_photons();
        let photons = photons.min(photon_limit).max(1) as u32;
        let entries = entries.min(limits.max_entries()).max(1) as u32;
        let cell_limit = limits.max_cells().min(u32::MAX as u64) as u32;
        let hash_cells = (entries / HASH_ENTRIES_PER_CELL)
            .max(SCAN_TILE)
            .checked_next_power_of_two()
            .unwrap_or(1 << 31)
            .min(cell_limit.next_power_of_two().max(SCAN_TILE));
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
    /// would pass the device's limits.
    /// Whether buffers of this capacity fit `limits` (a checkpoint's, from another device).
    pub fn fits(&self, limits: PhotonLimits) -> bool {
        self.photons >= 1
            && self.entries >= 1
            && self.photons as u64 <= limits.max_photons()
            && self.entries as u64 <= limits.max_entries()
            && self.hash_cells.is_power_of_two()
            && self.hash_cells >= SCAN_TILE
            && self.hash_cells as u64
                <= limits.max_cells().next_power_of_two().max(SCAN_TILE as u64)
    }

    /// A smaller capacity when this one is more than `FIT_ABOVE` times what a pass that needed
    /// `photons` and `entries` calls for (the need with `GROWTH` headroom); None otherwise.
    /// Never below what that pass needed, so it still fits.
    pub fn fitted(
        &self,
        photons: u32,
        entries: u32,
        limits: PhotonLimits,
    ) -> Option<PhotonCapacity> {
        let room = |need: u32| ((need as f64 * GROWTH) as u64).max(need as u64);
        let fitted = PhotonCapacity::holding(
            room(photons).max(MIN_PHOTONS),
            room(entries).max(2 * MIN_PHOTONS),
            limits,
        );
        let oversized = |have: u32, fit: u32| have as f64 > FIT_ABOVE * fit as f64;
        let shrink =
            oversized(self.photons, fitted.photons) || oversized(self.entries, fitted.entries);
        (shrink && fitted.holds(photons, entries)).then_some(fitted)
    }

    pub fn grown(
        &self,
        photons: u32,
        entries: u32,
        limits: PhotonLimits,
    ) -> Result<PhotonCapacity, RenderError> {
        let max_allocation = limits.max_allocation;
        let want = |need: u32, have: u32| ((need as f64 * GROWTH) as u64).max(have as u64);
        let photon_bytes = photons as u64 * std::mem::size_of::<PhotonHit>() as u64;
        let entry_bytes = entries as u64 * GRID_ENTRY_BYTES;
        if photons as u64 > limits.max_photons() || entries as u64 > limits.max_entries() {
            return Err(RenderError::Settings(SettingsError(format!(
                "one photon pass stored {photons} photons ({photon_bytes} bytes) in {entries} grid entries ({entry_bytes} bytes), more than one buffer, texel view or dispatch of this device holds (maxMemoryAllocationSize {max_allocation} bytes, maxTexelBufferElements {}, {} photons); use fewer --photons per iteration", limits.max_texels, limits.max_photons()
            ))));
        }
        Ok(PhotonCapacity::holding(
            want(photons, self.photons),
            want(entries, self.entries),
            limits,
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
        let push = self.push(iteration, 0);
        self.dispatch_pass(rec, PassId::PhotonCount, &push, None, timer.as_mut());
        rec.barrier();
        // The scan's phases differ in shape (phase 1 is one workgroup), so it is recorded here.
        let cells = self.frame.hash_cells;
        let bindings = &self.bindings;
        let scan = &self.pipelines[PassId::GridScan];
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
        self.dispatch_pass(rec, PassId::PhotonScatter, &push, None, timer.as_mut());
        rec.barrier();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: PhotonLimits = PhotonLimits {
        max_range: 128 << 20,
        max_allocation: 1 << 30,
        max_invocations: 65535 * 64,
        max_texels: 128 << 20,
        max_hash_cells: u64::MAX,
    };

    fn paths(photons_per_iteration: u32) -> RenderSettings {
        RenderSettings {
            photons_per_iteration,
            ..RenderSettings::default()
        }
    }

    #[test]
    fn initial_capacity_holds_four_photons_per_path_unless_the_depth_allows_fewer() {
        let settings = paths(10_000);
        let c = PhotonCapacity::initial(&settings, LIMITS);
        assert_eq!((c.photons, c.entries), (40_000, 80_000));
        assert!(c.hash_cells.is_power_of_two() && c.hash_cells % SCAN_TILE == 0);
        let shallow = RenderSettings {
            max_depth: 2,
            ..settings
        };
        assert_eq!(PhotonCapacity::initial(&shallow, LIMITS).photons, 20_000);
    }

    #[test]
    fn an_oversized_capacity_is_fitted_to_the_need_and_a_close_one_kept() {
        let c = PhotonCapacity::initial(&paths(100_000), LIMITS);
        assert_eq!((c.photons, c.entries), (400_000, 800_000));
        // A pass that stored one photon per path, in two grid levels.
        let fitted = c
            .fitted(100_000, 200_000, LIMITS)
            .expect("four times the need");
        assert_eq!((fitted.photons, fitted.entries), (150_000, 300_000));
        assert!(fitted.holds(100_000, 200_000));
        assert!(fitted.hash_cells < c.hash_cells && fitted.hash_cells.is_power_of_two());
        // Within FIT_ABOVE of the fitted size: kept, so a capacity does not shrink and grow by turns.
        assert_eq!(fitted.fitted(120_000, 240_000, LIMITS), None);
        assert_eq!(c.fitted(200_000, 400_000, LIMITS), None);
        // Never below the floor.
        let tiny = c.fitted(1, 1, LIMITS).expect("far too large");
        assert_eq!(tiny.photons as u64, MIN_PHOTONS);
    }

    #[test]
    fn grown_capacity_holds_the_need_and_refuses_what_no_buffer_holds() {
        let c = PhotonCapacity::initial(&paths(1000), LIMITS);
        let grown = c.grown(123_456, 400_000, LIMITS).expect("fits");
        assert!(grown.holds(123_456, 400_000));
        assert!(!c.holds(123_456, 400_000));
        // Never smaller than before.
        let same = c.grown(10, 10, LIMITS).expect("fits");
        assert!(same.photons >= c.photons && same.entries >= c.entries);
        let err = c
            .grown(LIMITS.max_photons() as u32 + 1, 10, LIMITS)
            .unwrap_err();
        assert!(err.to_string().contains("--photons"), "{err}");
        // The photon and entry buffers are reached through texel views only: past
        // maxStorageBufferRange, within maxMemoryAllocationSize.
        let past_range = (LIMITS.max_range / GRID_ENTRY_BYTES + 1) as u32;
        assert!(c.grown(past_range, past_range, LIMITS).is_ok());
        let err = c
            .grown(
                10,
                (LIMITS.max_allocation / GRID_ENTRY_BYTES + 1) as u32,
                LIMITS,
            )
            .unwrap_err();
        assert!(err.to_string().contains("maxMemoryAllocationSize"), "{err}");
    }
}
