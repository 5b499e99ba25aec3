//! Brute-force volumetric light: every pixel marches `quality.steps` equal
//! steps from the camera to the scene surface or out of the atmosphere.

use crate::gpu::pass::pass_group;
use crate::gpu::{workgroups, ComputePass, Context, Dispatch, FrameBindings, Readback};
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

/// The per-workgroup fetch counts of one frame size, and their readback.
struct Counts {
    workgroups: (u32, u32),
    buffer: wgpu::Buffer,
    readback: Readback,
}

pub struct Brute {
    pass: ComputePass,
    counts: Option<Counts>,
}

impl Brute {
    pub fn new(ctx: &Context) -> Self {
        Self { pass: ComputePass::new(ctx, "brute"), counts: None }
    }

    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene_distance: &wgpu::TextureView,
        volume: &VolumeTargets,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let (x, y) = workgroups(volume.width, volume.height);
        if self.counts.as_ref().map(|c| c.workgroups) != Some((x, y)) {
            let size = (x * y * 4) as u64;
            self.counts = Some(Counts {
                workgroups: (x, y),
                buffer: ctx.create_buffer(
                    "brute workgroup_fetches",
                    size,
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                ),
                readback: Readback::new_buffer(ctx, "brute workgroup_fetches readback", size),
            });
        }
        let counts = self.counts.as_ref().expect("counts were just made");
        let group = BruteGroup {
            scene_distance,
            inscatter: &volume.inscatter_view,
            transmittance: &volume.transmittance_view,
            workgroup_fetches: &counts.buffer,
        };
        self.pass.encode(ctx, encoder, frame_bindings, &group, Dispatch::Direct(x, y), timestamp_writes);
        counts.readback.copy_buffer(encoder, &counts.buffer);
    }

    /// Shadow-map texels that the last encoded frame read (after its
    /// submission): 4 per PCF lookup of a step inside the map.
    pub fn read_shadow_map_fetches(&self, ctx: &Context) -> crate::Result<u64> {
        let counts = self.counts.as_ref().expect("a frame was encoded");
        let bytes = ctx.read_buffer(&counts.readback.buffer)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes).iter().map(|&c| c as u64).sum())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_group_names_its_shaders_globals() {
        crate::gpu::pass::check_group::<super::BruteGroup>();
    }
}
