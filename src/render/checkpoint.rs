//! A render's state as a checkpoint, and a render resumed from one (the file format is
//! output/checkpoint.rs).
//!
//! Everything an iteration reads from the ones before it: the per-hit-point statistics, the
//! L_direct and error-estimation sums, PPM's fixed hit points, the running totals (the
//! iteration count seeds every random number and N_e the photon normalization) and the photon
//! buffers' capacity. A render resumed from the checkpoint of iteration i runs iteration i next
//! with the same inputs, so it gives the same bits as one that never stopped.

use std::time::Duration;

use crate::interface::*;
use crate::output::{BufferHeader, Checkpoint, CheckpointHeader, RenderTotals, ResumeRefusal};
use crate::scene::Scene;

use super::passes::lasting_bindings;
use super::photon_grid::PhotonCapacity;
use super::{photon_limits, Mode, RenderError, RenderSettings, Renderer};

/// Which scene a render draws: what a checkpoint must match besides the settings.
#[derive(Clone, Debug)]
pub struct SceneIdentity {
    /// The scene file as given.
    pub source: String,
    /// `Scene::content_hash`.
    pub content_hash: String,
}

impl SceneIdentity {
    pub fn of(scene: &Scene) -> SceneIdentity {
        SceneIdentity {
            source: scene.source.display().to_string(),
            content_hash: scene.content_hash.clone(),
        }
    }
}

/// Every setting the render state depends on, as (command-line name, value); a checkpoint is
/// resumed only under the same. Left out: what changes outputs only (confidence, variance
/// pooling, passes to count as bounded, grid levels: the same bits at any) and stop criteria.
pub fn state_settings(scene: &Scene, settings: &RenderSettings) -> Vec<(String, String)> {
    let s = settings;
    [
        ("--camera", scene.camera.name.clone()),
        ("--width", s.width.to_string()),
        ("--height", s.height.to_string()),
        ("--photons", s.photons_per_iteration.to_string()),
        ("--mode", format!("{:?}", s.mode).to_lowercase()),
        ("--alpha", s.effective_alpha().to_string()),
        (
            "--radius",
            s.initial_radius.map_or("none".into(), |r| r.to_string()),
        ),
        ("--radius-pixels", s.radius_pixels.to_string()),
        ("--seed", s.seed.to_string()),
        ("--max-depth", s.max_depth.to_string()),
        ("--direct", format!("{:?}", s.direct)),
        ("--kernel", format!("{:?}", s.kernel)),
        // On with --error, --target-error, --report or --bounded-png.
        (
            "--error",
            if s.error_estimate { "on" } else { "off" }.into(),
        ),
        (
            "--hit-points-per-pixel",
            s.hit_points_per_pixel().to_string(),
        ),
        ("--workgroup-size", s.workgroup_size.to_string()),
    ]
    .into_iter()
    .map(|(name, value)| (name.to_string(), value))
    .collect()
}

impl Renderer<'_> {
    /// The buffers that carry state from one iteration to the next.
    fn state_bindings(&self) -> Vec<u32> {
        let mut bindings = lasting_bindings();
        if self.settings.mode == Mode::Ppm {
            // Traced once, in iteration 0.
            bindings.push(BINDING_VISIBLE_POINTS);
        }
        bindings
    }

    /// The state after the iterations done so far (call it between submissions).
    pub fn checkpoint(&self) -> Result<Checkpoint, RenderError> {
        let st = &self.stats;
        let totals = RenderTotals {
            iterations: st.iterations,
            photons_emitted: st.photons_emitted,
            camera_rays: st.camera_rays,
            photon_rays: st.photon_rays,
            grid_entries: st.grid_entries,
            grid_entries_scanned: st.grid_entries_scanned,
            camera_paths_cut: st.camera_paths_cut,
            photon_paths_cut: st.photon_paths_cut,
            photon_flux_cut: st.photon_flux_cut,
            elapsed_seconds: st.elapsed.as_secs_f64(),
            photon_capacity: self.capacity.photons,
            grid_entry_capacity: self.capacity.entries,
            hash_cells: self.capacity.hash_cells,
        };
        let mut headers = Vec::new();
        let mut buffers = Vec::new();
        for binding in self.state_bindings() {
            let buffer = self.buffers().get(binding);
            let bytes = self.ctx.download(buffer)?;
            headers.push(BufferHeader {
                binding,
                name: buffer.name.clone(),
                bytes: bytes.len() as u64,
            });
            buffers.push(bytes);
        }
        Ok(Checkpoint {
            header: CheckpointHeader {
                scene: self.scene.source.clone(),
                scene_hash: self.scene.content_hash.clone(),
                device: self.ctx.info.name.clone(),
                settings: self.state_settings.clone(),
                totals,
                buffers: headers,
            },
            buffers,
        })
    }

    /// Continues from `checkpoint`: refused unless it is of this scene's content, with these
    /// settings, and holds the buffers this render has.
    pub fn resume(&mut self, checkpoint: &Checkpoint) -> Result<(), RenderError> {
        let header = &checkpoint.header;
        if let Some(why) = checkpoint.refusal(
            &self.scene.source,
            &self.scene.content_hash,
            &self.state_settings,
        ) {
            return Err(why.into());
        }
        let bindings = self.state_bindings();
        let listed: Vec<u32> = header.buffers.iter().map(|b| b.binding).collect();
        if listed != bindings {
            return Err(ResumeRefusal::Buffers {
                listed,
                kept: bindings,
            }
            .into());
        }
        for (saved, binding) in header.buffers.iter().zip(&bindings) {
            let live = self.buffers().get(*binding);
            if saved.bytes != live.size {
                return Err(ResumeRefusal::BufferSize {
                    name: saved.name.clone(),
                    saved: saved.bytes,
                    live: live.size,
                }
                .into());
            }
        }
        let t = &header.totals;
        let capacity = PhotonCapacity {
            photons: t.photon_capacity,
            entries: t.grid_entry_capacity,
            hash_cells: t.hash_cells,
        };
        if !capacity.fits(photon_limits(self.ctx, &self.settings)) {
            return Err(ResumeRefusal::PhotonBuffers {
                photons: capacity.photons,
                entries: capacity.entries,
                hash_cells: capacity.hash_cells,
            }
            .into());
        }
        if capacity != self.capacity {
            self.set_capacity(capacity)?;
        }
        for (bytes, binding) in checkpoint.buffers.iter().zip(&bindings) {
            self.ctx.upload(self.buffers().get(*binding), 0, bytes)?;
        }
        // The other devices of a split render start from the same state.
        for peer in &mut self.peers {
            peer.resume(checkpoint)?;
        }
        let st = &mut self.stats;
        st.iterations = t.iterations;
        st.photons_emitted = t.photons_emitted;
        st.camera_rays = t.camera_rays;
        st.photon_rays = t.photon_rays;
        st.grid_entries = t.grid_entries;
        st.grid_entries_scanned = t.grid_entries_scanned;
        st.camera_paths_cut = t.camera_paths_cut;
        st.photon_paths_cut = t.photon_paths_cut;
        st.photon_flux_cut = t.photon_flux_cut;
        st.elapsed = Duration::try_from_secs_f64(t.elapsed_seconds).map_err(|_| {
            RenderError::from(ResumeRefusal::RenderTime {
                seconds: t.elapsed_seconds,
            })
        })?;
        Ok(())
    }
}
