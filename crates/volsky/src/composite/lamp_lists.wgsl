// Compute pass: the lamps' tile lists. One thread per screen tile of
// LAMP_TILE_PIXELS pixels a side lists the local lights whose image (a
// point spread over the pixels around it by the composite's
// lamp_radiance) reaches the tile's pixels, so that each pixel of the
// composite walks only those. Rust: composite::lamps::LampLists.

#import common::types
#import common::bindings
#import common::ray

@group(1) @binding(0) var<storage, read_write> lamp_counts: array<u32>;
@group(1) @binding(1) var<storage, read_write> lamp_lists: array<u32>;

@compute @workgroup_size(LAMP_LIST_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let tiles = lamp_tiles(frame);
    let index = id.x;
    if index >= tiles.x * tiles.y {
        return;
    }
    let capacity = arrayLength(&lamp_lists) / (tiles.x * tiles.y);
    let lo = vec2<f32>(vec2<u32>(index % tiles.x, index / tiles.x) * LAMP_TILE_PIXELS);
    let hi = lo + f32(LAMP_TILE_PIXELS);
    var count = 0u;
    for (var i = 0u; i < media.light_count; i += 1u) {
        let q = camera_pixel(frame, lights[i].position);
        // The tent filter reaches the pixels whose centres (x + 0.5) lie
        // within 1 of the image: x in (q - 1.5, q + 0.5).
        if count < capacity && q.z > 0.0 && all(q.xy + 0.5 > lo) && all(q.xy - 1.5 < hi) {
            lamp_lists[index * capacity + count] = i;
            count += 1u;
        }
    }
    lamp_counts[index] = count;
}
