//! Brute-force volumetric light: every pixel marches `quality.steps` equal
//! steps from the camera to the scene surface or out of the atmosphere.

use crate::frame::{FrameBindings, VolumeTargets};
use crate::gpu::{compute_pipeline, workgroups, Context};

pub struct Brute {
    pipeline: wgpu::ComputePipeline,
}

impl Brute {
    pub fn new(ctx: &Context) -> Self {
        Self { pipeline: compute_pipeline(&ctx.device, "brute") }
    }

    pub fn encode(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene_distance: &wgpu::TextureView,
        volume: &VolumeTargets,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let frame_group =
            frame_bindings.group(ctx, "brute frame", &self.pipeline.get_bind_group_layout(0), &[0, 1, 2, 3]);
        let group = crate::gpu::bind_group(
            &ctx.device,
            "brute",
            &self.pipeline.get_bind_group_layout(1),
            &[
                (0, wgpu::BindingResource::TextureView(scene_distance)),
                (1, wgpu::BindingResource::TextureView(&volume.inscatter_view)),
                (2, wgpu::BindingResource::TextureView(&volume.transmittance_view)),
            ],
        );
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("brute"), timestamp_writes });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &frame_group, &[]);
        pass.set_bind_group(1, &group, &[]);
        let (x, y) = workgroups(volume.width, volume.height);
        pass.dispatch_workgroups(x, y, 1);
    }
}
