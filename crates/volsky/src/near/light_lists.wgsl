// Compute pass: the light lists of the near level's light clusters and of
// its halo tiles. One thread per cluster tests every light's range sphere
// against the cluster's box (common::froxel) and lists the lights that
// reach it, so that each froxel lights only those; one thread per screen
// tile (the clusters' x, y) lists the lights whose halo (the sphere of
// light_halo_radius, within the range) reaches the tile's column of
// froxels, for near_halos (none without halos, halo_froxels 0).
// Rust: near::Near (twins of the tests: near::froxel).

#import common::types
#import common::bindings
#import common::froxel

@group(1) @binding(0) var<uniform> near: NearParams;
@group(1) @binding(1) var<storage, read_write> light_list_counts: array<u32>;
@group(1) @binding(2) var<storage, read_write> light_lists: array<u32>;
@group(1) @binding(3) var<storage, read_write> halo_list_counts: array<u32>;
@group(1) @binding(4) var<storage, read_write> halo_lists: array<u32>;

@compute @workgroup_size(LIGHT_LIST_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = near.clusters;
    let index = id.x;
    if index < n.x * n.y * n.z {
        let c = vec3<u32>(index % n.x, (index / n.x) % n.y, index / (n.x * n.y));
        let box = get_cluster_bounds(near, frame, c);
        var count = 0u;
        for (var i = 0u; i < media.light_count; i += 1u) {
            if count < near.light_capacity && sphere_touches_box(lights[i].position, lights[i].range, box) {
                light_lists[index * near.light_capacity + count] = i;
                count += 1u;
            }
        }
        light_list_counts[index] = count;
    }
    if index < n.x * n.y {
        let t = vec2<u32>(index % n.x, index / n.x);
        var count = 0u;
        for (var i = 0u; i < media.light_count; i += 1u) {
            let light = lights[i];
            let radius = min(light_halo_radius(near, light.position), light.range);
            if count < near.light_capacity && radius > 0.0
                && sphere_touches_column(near, frame, t, light.position, radius) {
                halo_lists[index * near.light_capacity + count] = i;
                count += 1u;
            }
        }
        halo_list_counts[index] = count;
    }
}
