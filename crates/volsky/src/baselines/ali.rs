//! The ali2016 baseline (Ali, Kolivand and Sunar 2016, "Soft bilateral
//! filtering shadows using multiple image-based algorithms"): brute force's
//! equal-step march, at one ray per quality.subsample x quality.subsample
//! block of pixels (a quarter of the resolution per axis by default) and
//! with soft (filtered) shadows, then joint bilateral upsampling guided by
//! depth to full resolution. Passes: ali_march, through media
//! ali_continue for each further chunk of the march (as brute force's),
//! then ali_upsample.

use super::WorkgroupFetches;
use crate::gpu::pass::pass_group;
use crate::gpu::{workgroups, ComputePass, Context, Dispatch, FrameBindings, Timer};
use crate::resources::VolumeTargets;
use bytemuck::{Pod, Zeroable};

pass_group!(
    /// Group 1 of ali_march.wgsl.
    AliMarchGroup for "ali_march" {
        0 ali: buffer,
        1 scene_distance: view,
        2 low_inscatter: view,
        3 low_transmittance: view,
        4 workgroup_fetches: buffer,
    }
);

pass_group!(
    /// Group 1 of ali_continue.wgsl.
    AliContinueGroup for "ali_continue" {
        0 ali: buffer,
        1 scene_distance: view,
        2 inscatter_in: view,
        3 transmittance_in: view,
        4 low_inscatter: view,
        5 low_transmittance: view,
        6 workgroup_fetches: buffer,
    }
);

pass_group!(
    /// Group 1 of ali_upsample.wgsl.
    AliUpsampleGroup for "ali_upsample" {
        0 ali: buffer,
        1 scene_distance: view,
        2 low_inscatter: view,
        3 low_transmittance: view,
        4 inscatter: view,
        5 transmittance: view,
    }
);

/// Twin: WGSL `AliParams` (ali_march.wgsl, ali_upsample.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuAli {
    /// The low-resolution grid. units: texels
    pub size: [u32; 2],
    /// units: pixels per texel, per axis
    pub subsample: u32,
    pub _pad0: u32,
}

/// The low-resolution grid of an output size: one texel per block of
/// `subsample` x `subsample` pixels, the last blocks cut by the edge.
pub fn low_resolution(width: u32, height: u32, subsample: u32) -> (u32, u32) {
    (width.div_ceil(subsample), height.div_ceil(subsample))
}

/// What one frame size needs: two pairs of low-resolution targets
/// (in-scattering and transmittance), which chunks of a march through media
/// alternate between, and the per-workgroup fetch counts of its march.
struct Sized {
    key: (u32, u32, u32),
    pairs: [VolumeTargets; 2],
    fetches: WorkgroupFetches,
}

pub struct Ali {
    march: ComputePass,
    /// ali_continue from pair 0 to pair 1, and from 1 to 0.
    continue_to: [ComputePass; 2],
    upsample: ComputePass,
    uniform: wgpu::Buffer,
    sized: Option<Sized>,
}

impl Ali {
    pub fn new(ctx: &Context) -> Self {
        Self {
            march: ComputePass::new(ctx, "ali_march"),
            continue_to: [ComputePass::new(ctx, "ali_continue"), ComputePass::new(ctx, "ali_continue")],
            upsample: ComputePass::new(ctx, "ali_upsample"),
            uniform: ctx.uniform_buffer("ali", &GpuAli::zeroed()),
            sized: None,
        }
    }

    /// Records the low-resolution march (in `chunks` dispatches through
    /// media: world::media::Media::brute_chunk_steps) and the upsampling
    /// into `volume`, each under its own timer.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene_distance: &wgpu::TextureView,
        volume: &VolumeTargets,
        subsample: u32,
        chunks: u32,
        timer: &mut Timer,
    ) {
        let (lw, lh) = low_resolution(volume.width, volume.height, subsample);
        let key = (lw, lh, subsample);
        if self.sized.as_ref().map(|s| s.key) != Some(key) {
            self.sized = Some(Sized {
                key,
                pairs: [VolumeTargets::new(ctx, lw, lh), VolumeTargets::new(ctx, lw, lh)],
                fetches: WorkgroupFetches::new(ctx, "ali", workgroups(lw, lh)),
            });
        }
        let s = self.sized.as_ref().expect("made above");
        let params = GpuAli { size: [lw, lh], subsample, _pad0: 0 };
        ctx.queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&params));
        let (x, y) = s.fetches.workgroups;
        // Chunk j writes pair j % 2; the upsampling reads the last chunk's.
        let timestamps = timer.compute("ali_march");
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("ali_march"),
            timestamp_writes: timestamps,
        });
        let first = &s.pairs[0];
        let group = AliMarchGroup {
            ali: &self.uniform,
            scene_distance,
            low_inscatter: &first.inscatter_view,
            low_transmittance: &first.transmittance_view,
            workgroup_fetches: &s.fetches.buffer,
        };
        self.march.record(ctx, &mut pass, frame_bindings, &group, Dispatch::Direct(x, y));
        for j in 1..chunks.max(1) {
            let (from, to) = (&s.pairs[(j as usize - 1) % 2], &s.pairs[j as usize % 2]);
            let group = AliContinueGroup {
                ali: &self.uniform,
                scene_distance,
                inscatter_in: &from.inscatter_view,
                transmittance_in: &from.transmittance_view,
                low_inscatter: &to.inscatter_view,
                low_transmittance: &to.transmittance_view,
                workgroup_fetches: &s.fetches.buffer,
            };
            self.continue_to[j as usize % 2].record(ctx, &mut pass, frame_bindings, &group, Dispatch::Direct(x, y));
        }
        drop(pass);
        let last = &s.pairs[(chunks.max(1) as usize - 1) % 2];
        let (px, py) = workgroups(volume.width, volume.height);
        self.upsample.encode(
            ctx,
            encoder,
            frame_bindings,
            &AliUpsampleGroup {
                ali: &self.uniform,
                scene_distance,
                low_inscatter: &last.inscatter_view,
                low_transmittance: &last.transmittance_view,
                inscatter: &volume.inscatter_view,
                transmittance: &volume.transmittance_view,
            },
            Dispatch::Direct(px, py),
            timer.compute("ali_upsample"),
        );
        s.fetches.copy(encoder);
    }

    /// Rays the last encoded frame marched (one per low-resolution texel).
    pub fn rays_marched(&self) -> u64 {
        let s = self.sized.as_ref().expect("a frame was encoded");
        s.key.0 as u64 * s.key.1 as u64
    }

    /// Shadow-map texels that the last encoded frame read (after its
    /// submission): 16 per soft lookup of a step inside the map.
    pub fn read_shadow_map_fetches(&self, ctx: &Context) -> crate::Result<u64> {
        self.sized.as_ref().expect("a frame was encoded").fetches.read(ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_groups_name_their_shaders_globals() {
        crate::gpu::pass::check_group::<AliMarchGroup>();
        crate::gpu::pass::check_group::<AliContinueGroup>();
        crate::gpu::pass::check_group::<AliUpsampleGroup>();
    }

    #[test]
    fn gpu_ali_matches_wgsl() {
        use crate::shaders::{assert_layout, field_offsets as fields};
        let rust = fields!(GpuAli; size, subsample, _pad0);
        assert_layout("ali_march", "AliParams", rust, std::mem::size_of::<GpuAli>());
        assert_layout("ali_upsample", "AliParams", rust, std::mem::size_of::<GpuAli>());
    }

    #[test]
    fn the_grid_covers_the_image() {
        assert_eq!(low_resolution(320, 180, 4), (80, 45));
        assert_eq!(low_resolution(1920, 1080, 4), (480, 270));
        assert_eq!(low_resolution(321, 181, 4), (81, 46));
        assert_eq!(low_resolution(64, 36, 1), (64, 36));
    }
}
