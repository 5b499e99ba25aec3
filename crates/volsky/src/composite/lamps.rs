//! The lamps' tile lists (lamp_lists.wgsl): per screen tile, the local
//! lights whose image reaches it, which the composite draws
//! (composite.wgsl's lamp_radiance).

use crate::constants::{LAMP_LIST_WORKGROUP_SIZE, LAMP_TILE_PIXELS};
use crate::gpu::pass::pass_group;
use crate::gpu::{ComputePass, Context, Dispatch, FrameBindings};

pass_group!(
    /// Group 1 of lamp_lists.wgsl.
    LampListsGroup for "lamp_lists" {
        0 lamp_counts: buffer,
        1 lamp_lists: buffer,
    }
);

/// Screen tiles of the lamp lists along x and y for an image.
pub fn lamp_tiles(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(LAMP_TILE_PIXELS), height.div_ceil(LAMP_TILE_PIXELS))
}

/// The lists' pass and buffers: made for (tiles, capacity) on first use
/// and when those change; a one-slot placeholder before (frames without
/// lights, whose composite reads none).
pub struct LampLists {
    pass: ComputePass,
    shape: (u32, u32),
    pub counts: wgpu::Buffer,
    pub lists: wgpu::Buffer,
}

const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE;

impl LampLists {
    pub fn new(ctx: &Context) -> Self {
        Self {
            pass: ComputePass::new(ctx, "lamp_lists"),
            shape: (1, 1),
            counts: ctx.create_buffer("lamp_counts", 4, STORAGE),
            lists: ctx.create_buffer("lamp_lists", 4, STORAGE),
        }
    }

    /// Lists the lamps of a frame of `width` x `height` with `lights`
    /// lights (at least 1: the composite skips the pass without lights).
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        (width, height): (u32, u32),
        lights: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let (x, y) = lamp_tiles(width, height);
        let shape = (x * y, lights);
        if shape != self.shape {
            self.counts = ctx.create_buffer("lamp_counts", shape.0 as u64 * 4, STORAGE);
            self.lists = ctx.create_buffer("lamp_lists", shape.0 as u64 * shape.1 as u64 * 4, STORAGE);
            self.shape = shape;
        }
        let group = LampListsGroup { lamp_counts: &self.counts, lamp_lists: &self.lists };
        let dispatch = Dispatch::Direct(shape.0.div_ceil(LAMP_LIST_WORKGROUP_SIZE), 1);
        self.pass.encode(ctx, encoder, frame_bindings, &group, dispatch, timestamp_writes);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_group_names_its_shaders_globals() {
        crate::gpu::pass::check_group::<super::LampListsGroup>();
    }
}
