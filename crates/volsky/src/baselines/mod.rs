//! The paper's baselines: brute force (per-pixel ray march with a
//! shadow-map test at every step), which is also the GPU ground truth, and
//! ali2016 (a low-resolution march, upsampled). engelhardt2010 and chen2011
//! are the far level's passes with their own visibility
//! (far::FarVisibility::PerStep and Rectified).

pub mod ali;
pub mod brute;

use crate::gpu::{Context, Readback};

/// The shadow-map texels that a per-pixel march read, one count per
/// workgroup (common::fetch_count), and their readback.
pub struct WorkgroupFetches {
    /// The dispatch's workgroups along x and y.
    pub workgroups: (u32, u32),
    pub buffer: wgpu::Buffer,
    readback: Readback,
}

impl WorkgroupFetches {
    pub fn new(ctx: &Context, label: &str, workgroups: (u32, u32)) -> Self {
        let size = (workgroups.0 * workgroups.1 * 4) as u64;
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        Self {
            workgroups,
            buffer: ctx.create_buffer(&format!("{label} workgroup_fetches"), size, usage),
            readback: Readback::new_buffer(ctx, &format!("{label} workgroup_fetches readback"), size),
        }
    }

    /// Records the copy to the readback, after the march.
    pub fn copy(&self, encoder: &mut wgpu::CommandEncoder) {
        self.readback.copy_buffer(encoder, &self.buffer);
    }

    /// The frame's total (after its submission).
    pub fn read(&self, ctx: &Context) -> crate::Result<u64> {
        let bytes = ctx.read_buffer(&self.readback.buffer)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes).iter().map(|&c| c as u64).sum())
    }
}
