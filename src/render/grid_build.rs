//! Host side of the hash-grid build: shaders/grid_count.comp, grid_scan.comp (three phases)
//! and grid_scatter.comp, a counting sort of visible points into hash buckets.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::SCAN_BLOCK;

use super::Renderer;

impl Renderer<'_> {
    pub(super) fn grid_build(
        &self,
        rec: &mut Recorder,
        iteration: u32,
        timer: &mut Option<PassTimer>,
    ) {
        let points = self.frame.hit_points[0];
        let cells = self.frame.image[3];
        let bindings = &self.bindings;
        let count = &self.pipelines.grid_count;
        rec.dispatch(
            count,
            bindings,
            bytemuck::bytes_of(&self.push(iteration, 0)),
            count.groups_for(points),
            timer.as_mut(),
        );
        rec.barrier();
        let scan = &self.pipelines.grid_scan;
        for (phase, groups) in [(0, cells / SCAN_BLOCK), (1, 1), (2, cells / SCAN_BLOCK)] {
            rec.dispatch(
                scan,
                bindings,
                bytemuck::bytes_of(&self.push(iteration, phase)),
                groups,
                timer.as_mut(),
            );
            rec.barrier();
        }
        let scatter = &self.pipelines.grid_scatter;
        rec.dispatch(
            scatter,
            bindings,
            bytemuck::bytes_of(&self.push(iteration, 0)),
            scatter.groups_for(points),
            timer.as_mut(),
        );
        rec.barrier();
    }
}
