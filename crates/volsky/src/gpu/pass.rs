//! Passes that keep their bind groups between frames, and the frame's
//! group-0 bindings that they share.

use super::{bind_group, Context, FramePipeline};

/// The group-0 resources every pass may bind (shaders/common/bindings.wgsl),
/// in binding order.
pub struct FrameBindings<'a> {
    pub atmosphere: &'a wgpu::Buffer,
    pub frame: &'a wgpu::Buffer,
    pub optical_depth_lut: &'a wgpu::TextureView,
    pub shadow_map: &'a wgpu::TextureView,
    pub terrain_heights: &'a wgpu::Buffer,
    pub multiple_scattering_lut: &'a wgpu::TextureView,
    pub sky_irradiance_lut: &'a wgpu::TextureView,
    pub media: &'a wgpu::Buffer,
    pub fog_spheroids: &'a wgpu::Buffer,
    pub fog_clusters: &'a wgpu::Buffer,
    pub fog_volumes: &'a wgpu::Buffer,
    pub lights: &'a wgpu::Buffer,
    pub fog_shadow: &'a wgpu::TextureView,
    pub fog_density: &'a wgpu::TextureView,
    pub spot_shadow_matrices: &'a wgpu::Buffer,
    pub spot_shadow_atlas: &'a wgpu::TextureView,
    pub table_reads: &'a wgpu::Buffer,
}

impl FrameBindings<'_> {
    /// The entries of these slots, in binding order: what a pipeline's
    /// derived group-0 layout holds.
    pub fn entries(&self, slots: &[u32]) -> Vec<(u32, wgpu::BindingResource<'_>)> {
        slots
            .iter()
            .map(|&b| {
                let resource = match b {
                    0 => self.atmosphere.as_entire_binding(),
                    1 => self.frame.as_entire_binding(),
                    2 => wgpu::BindingResource::TextureView(self.optical_depth_lut),
                    3 => wgpu::BindingResource::TextureView(self.shadow_map),
                    4 => self.terrain_heights.as_entire_binding(),
                    5 => wgpu::BindingResource::TextureView(self.multiple_scattering_lut),
                    6 => wgpu::BindingResource::TextureView(self.sky_irradiance_lut),
                    7 => self.media.as_entire_binding(),
                    8 => self.fog_spheroids.as_entire_binding(),
                    9 => self.fog_clusters.as_entire_binding(),
                    10 => self.fog_volumes.as_entire_binding(),
                    11 => self.lights.as_entire_binding(),
                    12 => wgpu::BindingResource::TextureView(self.fog_shadow),
                    13 => wgpu::BindingResource::TextureView(self.fog_density),
                    14 => self.spot_shadow_matrices.as_entire_binding(),
                    15 => wgpu::BindingResource::TextureView(self.spot_shadow_atlas),
                    16 => self.table_reads.as_entire_binding(),
                    _ => panic!("group 0 has no binding {b}"),
                };
                (b, resource)
            })
            .collect()
    }
}

/// A resource that a bind group names, by identity: wgpu's handles are
/// shared references that compare equal when they name the same resource.
#[derive(Clone, PartialEq, Eq)]
enum Named {
    Buffer(wgpu::Buffer, wgpu::BufferAddress, Option<wgpu::BufferSize>),
    View(wgpu::TextureView),
}

fn named(resource: &wgpu::BindingResource<'_>) -> Named {
    match resource {
        wgpu::BindingResource::Buffer(b) => Named::Buffer(b.buffer.clone(), b.offset, b.size),
        wgpu::BindingResource::TextureView(v) => Named::View((*v).clone()),
        _ => panic!("volsky binds buffers and texture views only"),
    }
}

/// Bind groups (or anything built from them) kept between frames, built
/// again only when the resources they name change: a new size, a new
/// shadow map, new terrain.
pub struct Cached<T> {
    key: Vec<(u32, Named)>,
    value: Option<T>,
}

impl<T> Default for Cached<T> {
    fn default() -> Self {
        Self { key: Vec::new(), value: None }
    }
}

impl<T> Cached<T> {
    /// The value for these bindings: the kept one if it was built from the
    /// same resources, else a new one from `build`.
    pub fn get(&mut self, bindings: &[&[(u32, wgpu::BindingResource<'_>)]], build: impl FnOnce() -> T) -> &T {
        let key: Vec<(u32, Named)> = bindings.iter().flat_map(|g| g.iter().map(|(b, r)| (*b, named(r)))).collect();
        if self.value.is_none() || self.key != key {
            self.value = Some(build());
            self.key = key;
        }
        self.value.as_ref().expect("just built")
    }
}

/// A bind group's resources by name: a struct per bind group, its fields in
/// `@binding` order and named as the shader's globals, declared with
/// `pass_group!`. Tests check each against its entry file with naga
/// (`gpu::pass::check_group`).
pub trait PassGroup {
    /// The entry file whose group 1 this is.
    const ENTRY: &'static str;
    /// (binding, WGSL global) of each field, in binding order.
    const NAMES: &'static [(u32, &'static str)];
    fn entries(&self) -> Vec<(u32, wgpu::BindingResource<'_>)>;
}

/// Declares a group-1 struct: `pass_group!(Name for "entry" { 0 far: buffer, 1 coords: view })`.
macro_rules! pass_group {
    ($(#[$meta:meta])* $name:ident for $entry:literal { $($binding:literal $field:ident: $kind:ident),* $(,)? }) => {
        $(#[$meta])*
        pub struct $name<'a> {
            $(pub $field: $crate::gpu::pass::pass_group!(@ty 'a $kind),)*
        }

        impl $crate::gpu::pass::PassGroup for $name<'_> {
            const ENTRY: &'static str = $entry;
            const NAMES: &'static [(u32, &'static str)] = &[$(($binding, stringify!($field))),*];
            fn entries(&self) -> Vec<(u32, wgpu::BindingResource<'_>)> {
                vec![$(($binding, $crate::gpu::pass::pass_group!(@resource $kind self.$field))),*]
            }
        }
    };
    (@ty $lt:lifetime buffer) => { &$lt wgpu::Buffer };
    (@ty $lt:lifetime view) => { &$lt wgpu::TextureView };
    (@resource buffer $e:expr) => { $e.as_entire_binding() };
    (@resource view $e:expr) => { wgpu::BindingResource::TextureView($e) };
}
pub(crate) use pass_group;

/// The group-1 globals of entry file `label` as (binding, name), in binding
/// order, read by naga: what a `pass_group!` struct for it must list.
pub fn group1_globals(label: &str) -> Vec<(u32, String)> {
    let src = crate::shaders::compose(label);
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(&src)));
    let mut globals: Vec<(u32, String)> = module
        .global_variables
        .iter()
        .filter_map(|(_, g)| {
            let b = g.binding.as_ref()?;
            (b.group == 1).then(|| (b.binding, g.name.clone().unwrap_or_default()))
        })
        .collect();
    globals.sort();
    globals
}

/// Panics unless `G` names exactly its entry file's group-1 globals.
pub fn check_group<G: PassGroup>() {
    let rust: Vec<(u32, String)> = G::NAMES.iter().map(|(b, n)| (*b, n.to_string())).collect();
    assert_eq!(rust, group1_globals(G::ENTRY), "{}'s group 1", G::ENTRY);
}

/// A pass whose shader keeps code behind boolean `override` constants: a
/// pipeline with all of them false, and one per combination of them made on
/// first use. Constants rather than uniforms for code that frames either
/// always or never run (the near level's, in the far level and the
/// composite; a baseline's visibility in the far level), so that frames
/// without it run a shader without its branches: lavapipe steps through
/// branches that no lane takes (with the fog's branch inside the far
/// march's loop, scenes without fog ran it 1.7 times slower).
pub struct SwitchedPass {
    label: &'static str,
    constants: &'static [&'static str],
    /// Indexed by the switches as bits (constant i is bit i); 0 is built
    /// at once.
    variants: Vec<Option<ComputePass>>,
}

impl SwitchedPass {
    pub fn new(ctx: &Context, label: &'static str, constants: &'static [&'static str]) -> Self {
        let mut variants: Vec<Option<ComputePass>> = (0..1usize << constants.len()).map(|_| None).collect();
        variants[0] = Some(ComputePass::new(ctx, label));
        Self { label, constants, variants }
    }

    /// The pass with constant i set to `on[i]` (as many as the pass has).
    pub fn get(&mut self, ctx: &Context, on: &[bool]) -> &mut ComputePass {
        assert_eq!(on.len(), self.constants.len(), "{}: one switch per constant", self.label);
        let index = on.iter().enumerate().fold(0usize, |acc, (i, &b)| acc | (usize::from(b) << i));
        let (label, constants) = (self.label, self.constants);
        self.variants[index].get_or_insert_with(|| {
            let values: Vec<(&str, f64)> =
                constants.iter().zip(on).filter(|(_, &b)| b).map(|(&c, _)| (c, 1.0)).collect();
            ComputePass::with_constants(ctx, label, &values)
        })
    }
}

pub enum Dispatch<'a> {
    Direct(u32, u32),
    /// Workgroups along x, y and z (the froxel volume).
    Volume(u32, u32, u32),
    Indirect(&'a wgpu::Buffer),
}

/// One compute pass of the frame: the pipeline of its entry file, the
/// group-0 slots its shader uses, and its two bind groups, kept between
/// frames while they name the same resources (`Cached`).
pub struct ComputePass {
    label: &'static str,
    pipeline: FramePipeline,
    groups: Cached<(Option<wgpu::BindGroup>, wgpu::BindGroup)>,
}

impl ComputePass {
    pub fn new(ctx: &Context, label: &'static str) -> Self {
        Self::with_constants(ctx, label, &[])
    }

    /// With values for the shader's `override` constants.
    pub fn with_constants(ctx: &Context, label: &'static str, constants: &[(&str, f64)]) -> Self {
        Self { label, pipeline: FramePipeline::with_constants(ctx, label, constants), groups: Cached::default() }
    }

    /// Records the pass: group 0 from the frame's bindings (none where the
    /// shader uses none of them), group 1 from `group`.
    pub fn encode<G: PassGroup>(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        group: &G,
        dispatch: Dispatch<'_>,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let label = self.label;
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
        self.record(ctx, &mut pass, frame_bindings, group, dispatch);
    }

    /// Records the dispatch into a compute pass that the caller opened
    /// (several dispatches under one timer; WebGPU orders each dispatch's
    /// reads after the writes of the one before).
    pub fn record<G: PassGroup>(
        &mut self,
        ctx: &Context,
        pass: &mut wgpu::ComputePass<'_>,
        frame_bindings: &FrameBindings<'_>,
        group: &G,
        dispatch: Dispatch<'_>,
    ) {
        let (label, pipeline) = (self.label, &self.pipeline);
        debug_assert_eq!(label, G::ENTRY, "a group of another entry file");
        let entries = &group.entries();
        let frame_entries = frame_bindings.entries(&pipeline.group0);
        let (g0, g1) = self.groups.get(&[&frame_entries, entries], || {
            let layout = |i| pipeline.pipeline.get_bind_group_layout(i);
            let g0 = (!frame_entries.is_empty()).then(|| bind_group(ctx, label, &layout(0), &frame_entries));
            (g0, bind_group(ctx, label, &layout(1), entries))
        });
        pass.set_pipeline(&self.pipeline.pipeline);
        if let Some(g0) = g0 {
            pass.set_bind_group(0, g0, &[]);
        }
        pass.set_bind_group(1, g1, &[]);
        match dispatch {
            Dispatch::Direct(x, y) => pass.dispatch_workgroups(x, y, 1),
            Dispatch::Volume(x, y, z) => pass.dispatch_workgroups(x, y, z),
            Dispatch::Indirect(buffer) => pass.dispatch_workgroups_indirect(buffer, 0),
        }
    }
}
