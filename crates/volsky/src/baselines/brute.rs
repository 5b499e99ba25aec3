//! Brute-force volumetric light: every pixel marches `quality.steps` equal
//! steps from the camera to the scene surface or out of the atmosphere,
//! through the air and the scene's fog and lights (in chunks where those
//! make a step long: constants::BRUTE_CHUNK_LOOP_BUDGET).

use super::WorkgroupFetches;
use crate::gpu::pass::pass_group;
use crate::gpu::{workgroups, ComputePass, Context, Dispatch, FrameBindings};
use crate::resources::VolumeTargets;

pass_group!(
    /// Group 1 of brute.wgsl.
    BruteGroup for "brute" {
        0 scene_distance: view,
        1 inscatter: view,
        2 transmittance: view,
        3 workgroup_fetches: buffer,
    }
);

pass_group!(
    /// Group 1 of brute_continue.wgsl.
    BruteContinueGroup for "brute_continue" {
        0 scene_distance: view,
        1 inscatter_in: view,
        2 transmittance_in: view,
        3 inscatter: view,
        4 transmittance: view,
        5 workgroup_fetches: buffer,
    }
);

pub struct Brute {
    pass: ComputePass,
    /// brute_continue from the volume targets to `state`, and back.
    to_state: ComputePass,
    to_volume: ComputePass,
    /// The second pair of targets that chunks of a march through media
    /// alternate with the volume targets; made when a frame needs it.
    state: Option<VolumeTargets>,
    counts: Option<WorkgroupFetches>,
}

impl Brute {
    pub fn new(ctx: &Context) -> Self {
        Self {
            pass: ComputePass::new(ctx, "brute"),
            to_state: ComputePass::new(ctx, "brute_continue"),
            to_volume: ComputePass::new(ctx, "brute_continue"),
            state: None,
            counts: None,
        }
    }

    /// Records the march: one dispatch, or through media `chunks` of
    /// frame.brute_chunk_steps steps (world::media::Media::brute_chunk_steps),
    /// alternating between the volume targets and `state` so that the last
    /// chunk writes the volume targets; all under one timer.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene_distance: &wgpu::TextureView,
        volume: &VolumeTargets,
        chunks: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let (x, y) = workgroups(volume.width, volume.height);
        if self.counts.as_ref().map(|c| c.workgroups) != Some((x, y)) {
            self.counts = Some(WorkgroupFetches::new(ctx, "brute", (x, y)));
        }
        if chunks > 1 && self.state.as_ref().map(|s| (s.width, s.height)) != Some((volume.width, volume.height)) {
            self.state = Some(VolumeTargets::new(ctx, volume.width, volume.height));
        }
        let counts = self.counts.as_ref().expect("counts were just made");
        // Chunk j writes the volume targets when chunks - 1 - j is even.
        let writes_volume = |j: u32| (chunks - 1 - j).is_multiple_of(2);
        let target = |j: u32| if writes_volume(j) { volume } else { self.state.as_ref().expect("made above") };
        let first = target(0);
        let group = BruteGroup {
            scene_distance,
            inscatter: &first.inscatter_view,
            transmittance: &first.transmittance_view,
            workgroup_fetches: &counts.buffer,
        };
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("brute"), timestamp_writes });
        self.pass.record(ctx, &mut pass, frame_bindings, &group, Dispatch::Direct(x, y));
        for j in 1..chunks {
            let (from, to) = (target(j - 1), target(j));
            let group = BruteContinueGroup {
                scene_distance,
                inscatter_in: &from.inscatter_view,
                transmittance_in: &from.transmittance_view,
                inscatter: &to.inscatter_view,
                transmittance: &to.transmittance_view,
                workgroup_fetches: &counts.buffer,
            };
            let next = if writes_volume(j) { &mut self.to_volume } else { &mut self.to_state };
            next.record(ctx, &mut pass, frame_bindings, &group, Dispatch::Direct(x, y));
        }
        drop(pass);
        counts.copy(encoder);
    }

    /// Shadow-map texels that the last encoded frame read (after its
    /// submission): 4 per PCF lookup of a step inside the map.
    pub fn read_shadow_map_fetches(&self, ctx: &Context) -> crate::Result<u64> {
        self.counts.as_ref().expect("a frame was encoded").read(ctx)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_group_names_its_shaders_globals() {
        crate::gpu::pass::check_group::<super::BruteGroup>();
        crate::gpu::pass::check_group::<super::BruteContinueGroup>();
    }
}
