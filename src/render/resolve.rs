//! The resolve pass (shaders/resolve.comp), run whenever an image is wanted:
//! L = L_direct / iterations + tau / (N_e pi R^2), and with `--error` the error estimate, per
//! pixel. Owns the resolved image and the error estimate the host reads back, and reads them.

use std::time::Instant;

use crate::gpu::Recorder;
use crate::interface::{
    ErrorStats, PixelStats, PushConstants, BINDING_ERROR_OUTPUT, BINDING_ERROR_STATS,
    BINDING_OUTPUT, BINDING_PIXEL_STATS,
};
use crate::output::Image;
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{error_bound, Mode, RenderError, RenderOutput, RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::Resolve,
    name: "resolve",
    spirv: shaders::RESOLVE,
    section_clocks_spirv: None,
    workgroup_size: None,
    invocations: Invocations::Pixels,
    timed_spans: 0,
    buffers,
    capacity_buffers: no_capacity_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule,
};

fn buffers(sizing: &BufferSizing) -> Vec<PlannedBuffer> {
    let pixels = sizing.frame.pixel_count as u64;
    let rgba = 16;
    vec![
        (BINDING_OUTPUT, "resolved image", pixels * rgba),
        // Only a render that estimates its error needs it (16 bytes otherwise).
        (
            BINDING_ERROR_OUTPUT,
            "error estimate",
            if sizing.plan.error_estimate {
                pixels * rgba
            } else {
                16
            },
        ),
    ]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("per image written (and per error check)".into())
}

impl Renderer<'_> {
    /// The current estimate (DESIGN.md §3 step 5).
    pub fn resolve(&self) -> Result<RenderOutput, RenderError> {
        let start = Instant::now();
        let output = self.resolve_now();
        if let Some(profile) = self.profile.borrow_mut().as_mut() {
            profile.host_span("resolve", start, None);
        }
        output
    }

    fn resolve_now(&self) -> Result<RenderOutput, RenderError> {
        self.ctx.submit_and_wait("the resolve pass", |rec| {
            self.resolve_pass(rec, &self.push(0, 0));
        })?;
        let (w, h) = (self.settings.width, self.settings.height);
        let raw = self.ctx.download(self.buffers().get(BINDING_OUTPUT))?;
        let pixels: &[[f32; 4]] = bytemuck::cast_slice(&raw[..(w * h) as usize * 16]);
        let mut image = Image::new(w, h);
        for (dst, src) in image.pixels.iter_mut().zip(pixels) {
            *dst = [src[0], src[1], src[2]];
        }
        let radius = pixels.iter().map(|p| p[3]).collect();
        let stats_raw = self.ctx.download(self.buffers().get(BINDING_PIXEL_STATS))?;
        let points = self.frame.hit_point_count as usize;
        let stats: &[PixelStats] =
            bytemuck::cast_slice(&stats_raw[..points * std::mem::size_of::<PixelStats>()]);
        // C of a pixel: the photons found by its hit points.
        let photon_count = stats
            .chunks(self.frame.hit_points_per_pixel as usize)
            .map(|pixel| pixel.iter().map(PixelStats::photon_count).sum())
            .collect();
        let error = if self.settings.error_estimate {
            let raw = self
                .ctx
                .download(self.buffers().get(BINDING_ERROR_OUTPUT))?;
            let layers: &[[f32; 4]] = bytemuck::cast_slice(&raw[..(w * h) as usize * 16]);
            // SPPM and PM: one hit point per pixel, re-traced every pass (PPM's are traced once).
            let branches = if self.settings.mode == Mode::Ppm {
                None
            } else {
                let raw = self.ctx.download(self.buffers().get(BINDING_ERROR_STATS))?;
                let stats: &[ErrorStats] = bytemuck::cast_slice(
                    &raw[..(w * h) as usize * std::mem::size_of::<ErrorStats>()],
                );
                Some(
                    stats
                        .iter()
                        .map(error_bound::branch_evidence)
                        .collect::<Vec<_>>(),
                )
            };
            Some(error_bound::error_estimate(&error_bound::BoundInputs {
                layers,
                branches: branches.as_deref(),
                image: &image,
                passes: self.stats.iterations,
                t_factor: self.t_factor(),
                pooling: self.settings.variance_pooling,
                min_passes: self.settings.min_bounded_passes,
            }))
        } else {
            None
        };
        Ok(RenderOutput {
            image,
            radius,
            photon_count,
            error,
        })
    }

    /// The radiance (and error estimate) of every pixel into the output buffers.
    pub(super) fn resolve_pass(&self, rec: &mut Recorder, push: &PushConstants) {
        self.dispatch_pass(rec, PassId::Resolve, push, None, None);
    }
}
