//! Composite: out = scene * T + L and the sun disk (composite.wgsl), the
//! frame's exposure, metered from its log-average luminance or fixed
//! (exposure.wgsl), then the tone curve and sRGB (tonemap.wgsl). Also the
//! image files (PNG, EXR) and image metrics (FLIP, PSNR).

pub mod image_io;
pub mod lamps;
pub mod metrics;

pub use crate::constants::EXPOSURE_WORKGROUP_SIZE;
use crate::gpu::pass::{pass_group, SwitchedPass};
use crate::gpu::FrameBindings;
use crate::gpu::{workgroups, ComputePass, Context, Dispatch, Timer};
use crate::resources::OutputTargets;
use crate::resources::VolumeTargets;
use crate::scene::SceneTargets;

pass_group!(
    /// Group 1 of composite.wgsl.
    CompositeGroup for "composite" {
        0 scene_color: view,
        1 scene_distance: view,
        2 inscatter: view,
        3 transmittance: view,
        4 hdr: view,
        5 log_luminance_sums: buffer,
        6 near: buffer,
        7 near_inscatter: view,
        8 near_transmittance: view,
        9 near_halos: view,
        10 lamp_counts: buffer,
        11 lamp_lists: buffer,
    }
);

pass_group!(
    /// Group 1 of exposure.wgsl.
    ExposureGroup for "exposure" {
        0 log_luminance_sums: buffer,
        1 exposure_result: buffer,
    }
);

pass_group!(
    /// Group 1 of tonemap.wgsl.
    TonemapGroup for "tonemap" {
        0 hdr: view,
        1 exposure_result: buffer,
        2 ldr: view,
    }
);

/// The composite, exposure and tone-map passes.
pub struct Composite {
    /// With and without the near level (NEAR_LEVEL, composite.wgsl).
    composite: SwitchedPass,
    exposure: ComputePass,
    tonemap: ComputePass,
    lamps: lamps::LampLists,
}

impl Composite {
    pub fn new(ctx: &Context) -> Self {
        Self {
            composite: SwitchedPass::new(ctx, "composite", &["NEAR_LEVEL"]),
            exposure: ComputePass::new(ctx, "exposure"),
            tonemap: ComputePass::new(ctx, "tonemap"),
            lamps: lamps::LampLists::new(ctx),
        }
    }

    /// Encodes the lamp lists (frames with `lights` lights) and the three
    /// passes; `timer` opens each one's timestamps.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene: &SceneTargets,
        volume: &VolumeTargets,
        output: &OutputTargets,
        near: crate::near::NearBindings<'_>,
        near_enabled: bool,
        lights: u32,
        timer: &mut Timer,
    ) {
        if lights > 0 {
            let size = (volume.width, volume.height);
            self.lamps.encode(ctx, encoder, frame_bindings, size, lights, timer.compute("lamp_lists"));
        }
        let (x, y) = workgroups(volume.width, volume.height);
        let composite = CompositeGroup {
            scene_color: &scene.color_view,
            scene_distance: &scene.distance_view,
            inscatter: &volume.inscatter_view,
            transmittance: &volume.transmittance_view,
            hdr: &output.hdr_view,
            log_luminance_sums: &output.log_luminance_sums,
            near: near.uniform,
            near_inscatter: near.inscatter,
            near_transmittance: near.transmittance,
            near_halos: near.halos,
            lamp_counts: &self.lamps.counts,
            lamp_lists: &self.lamps.lists,
        };
        let timer_writes = timer.compute("composite");
        let pass = self.composite.get(ctx, &[near_enabled]);
        pass.encode(ctx, encoder, frame_bindings, &composite, Dispatch::Direct(x, y), timer_writes);
        let exposure =
            ExposureGroup { log_luminance_sums: &output.log_luminance_sums, exposure_result: &output.exposure };
        let timer_writes = timer.compute("exposure");
        self.exposure.encode(ctx, encoder, frame_bindings, &exposure, Dispatch::Direct(1, 1), timer_writes);
        let tonemap = TonemapGroup { hdr: &output.hdr_view, exposure_result: &output.exposure, ldr: &output.ldr_view };
        let timer_writes = timer.compute("tonemap");
        self.tonemap.encode(ctx, encoder, frame_bindings, &tonemap, Dispatch::Direct(x, y), timer_writes);
        output.exposure_readback.copy_buffer(encoder, &output.exposure);
    }
}

#[cfg(test)]
mod tests {
    use crate::gpu::pass::check_group;

    #[test]
    fn groups_name_their_shaders_globals() {
        check_group::<super::CompositeGroup>();
        check_group::<super::ExposureGroup>();
        check_group::<super::TonemapGroup>();
    }
}
