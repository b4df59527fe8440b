//! Per-pass GPU time from timestamp queries (DESIGN.md §6 profile).

use ash::vk;

use super::commands::Recorder;
use super::context::{vk_err, GpuContext, GpuError};

/// One timed dispatch of a submission.
#[derive(Clone, Copy, Debug)]
pub struct PassTime {
    pub label: &'static str,
    pub iteration: u32,
    /// From the submission's first timestamp to this dispatch's start.
    pub start_ms: f64,
    pub ms: f64,
}

/// A pool of begin/end timestamp pairs, one pair per timed dispatch, read after the submit.
pub struct PassTimer {
    pool: vk::QueryPool,
    capacity: u32,
    /// Label and iteration of each timed dispatch since the reset.
    labels: Vec<(&'static str, u32)>,
    iteration: u32,
    period_ns: f64,
    /// timestampValidBits of the queue, as a mask (counters wrap at that width).
    valid_mask: u64,
}

impl PassTimer {
    /// None when the device's queue has no timestamps.
    pub fn new(ctx: &GpuContext, pairs: u32) -> Result<Option<Self>, GpuError> {
        let Some(period_ns) = ctx.timestamp_period_ns else {
            return Ok(None);
        };
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(pairs * 2);
        let pool = unsafe { ctx.device.create_query_pool(&info, None) }
            .map_err(vk_err("creating the timestamp query pool"))?;
        ctx.set_name(pool, "sppm pass timestamps");
        Ok(Some(PassTimer {
            pool,
            capacity: pairs,
            labels: Vec::new(),
            iteration: 0,
            period_ns,
            valid_mask: ctx.timestamp_valid_mask,
        }))
    }

    /// Resets the pool at the start of a command buffer.
    pub fn reset(&mut self, rec: &mut Recorder) {
        self.labels.clear();
        unsafe {
            rec.ctx
                .device
                .cmd_reset_query_pool(rec.cmd, self.pool, 0, self.capacity * 2)
        };
    }

    /// The iteration the dispatches recorded from now on belong to (the profile trace's spans).
    pub(crate) fn set_iteration(&mut self, iteration: u32) {
        self.iteration = iteration;
    }

    pub(crate) fn begin(&mut self, rec: &mut Recorder, label: &'static str) {
        let index = self.labels.len() as u32;
        if index >= self.capacity {
            return;
        }
        self.labels.push((label, self.iteration));
        // BOTTOM_OF_PIPE: the start is taken once earlier work has finished, so a pass's time
        // does not include the tail of the one before it.
        unsafe {
            rec.ctx.device.cmd_write_timestamp(
                rec.cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.pool,
                index * 2,
            )
        };
    }

    pub(crate) fn end(&mut self, rec: &mut Recorder) {
        let index = self.labels.len() as u32;
        if index == 0 || index > self.capacity {
            return;
        }
        unsafe {
            rec.ctx.device.cmd_write_timestamp(
                rec.cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.pool,
                (index - 1) * 2 + 1,
            )
        };
    }

    /// Every timed dispatch since the last reset, in recording order.
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<PassTime>, GpuError> {
        if self.labels.is_empty() {
            return Ok(Vec::new());
        }
        let mut ticks = vec![0u64; self.labels.len() * 2];
        unsafe {
            ctx.device.get_query_pool_results(
                self.pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(vk_err("reading pass timestamps"))?;
        let to_ms = |from: u64, to: u64| {
            (to.wrapping_sub(from) & self.valid_mask) as f64 * self.period_ns * 1e-6
        };
        Ok(self
            .labels
            .iter()
            .enumerate()
            .map(|(i, (label, iteration))| PassTime {
                label,
                iteration: *iteration,
                start_ms: to_ms(ticks[0], ticks[2 * i]),
                ms: to_ms(ticks[2 * i], ticks[2 * i + 1]),
            })
            .collect())
    }

    pub fn destroy(&self, ctx: &GpuContext) {
        unsafe { ctx.device.destroy_query_pool(self.pool, None) };
    }
}
