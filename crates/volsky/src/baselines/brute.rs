//! Brute-force volumetric light: every pixel marches `quality.steps` equal
//! steps from the camera to the scene surface or out of the atmosphere.

use crate::frame::{FrameBindings, VolumeTargets};
use crate::gpu::{workgroups, Context, FramePipeline, Readback};

/// The per-workgroup fetch counts of one frame size, and their readback.
struct Counts {
    workgroups: (u32, u32),
    buffer: wgpu::Buffer,
    readback: Readback,
}

pub struct Brute {
    pipeline: FramePipeline,
    counts: Option<Counts>,
}

impl Brute {
    pub fn new(ctx: &Context) -> Self {
        Self { pipeline: FramePipeline::new(&ctx.device, "brute"), counts: None }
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
                buffer: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("brute workgroup_fetches"),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                readback: Readback::new_buffer(&ctx.device, "brute workgroup_fetches readback", size),
            });
        }
        let counts = self.counts.as_ref().expect("counts were just made");
        let frame_group = frame_bindings.group(
            ctx,
            "brute frame",
            &self.pipeline.pipeline.get_bind_group_layout(0),
            &self.pipeline.group0,
        );
        let group = crate::gpu::bind_group(
            &ctx.device,
            "brute",
            &self.pipeline.pipeline.get_bind_group_layout(1),
            &[
                (0, wgpu::BindingResource::TextureView(scene_distance)),
                (1, wgpu::BindingResource::TextureView(&volume.inscatter_view)),
                (2, wgpu::BindingResource::TextureView(&volume.transmittance_view)),
                (3, counts.buffer.as_entire_binding()),
            ],
        );
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("brute"), timestamp_writes });
            pass.set_pipeline(&self.pipeline.pipeline);
            pass.set_bind_group(0, &frame_group, &[]);
            pass.set_bind_group(1, &group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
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
