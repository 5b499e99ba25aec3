// The terrain heightfield as an indexed triangle mesh whose vertices are pulled
// from a storage buffer. Twin: world::terrain::Heightfield (vertex positions,
// normals, triangle_indices).

#import common::bindings

// Grid index of vertex `vertex_index` of the indexed mesh (vertex (i, j) at
// j * resolution + i; the triangles are in Heightfield::triangle_indices).
fn terrain_grid_index(vertex_index: u32) -> vec2<u32> {
    let n = frame.terrain_resolution;
    return vec2<u32>(vertex_index % n, vertex_index / n);
}

fn terrain_height(i: vec2<u32>) -> f32 {
    let n = frame.terrain_resolution;
    let c = min(i, vec2<u32>(n - 1u));
    return terrain_heights[c.y * n + c.x];
}

// Camera-relative position of grid vertex i (heights are world z, with the
// planet's curvature already applied).
fn terrain_position(i: vec2<u32>) -> vec3<f32> {
    let xy = frame.terrain_origin + vec2<f32>(i) * frame.terrain_cell_size;
    return vec3<f32>(xy, terrain_height(i) - frame.camera_position.z);
}

// Vertex normal by central differences (one-sided at the border).
fn terrain_normal(i: vec2<u32>) -> vec3<f32> {
    let n = frame.terrain_resolution;
    let x0 = select(i.x - 1u, 0u, i.x == 0u);
    let x1 = min(i.x + 1u, n - 1u);
    let y0 = select(i.y - 1u, 0u, i.y == 0u);
    let y1 = min(i.y + 1u, n - 1u);
    let dzdx = (terrain_height(vec2<u32>(x1, i.y)) - terrain_height(vec2<u32>(x0, i.y)))
        / (f32(x1 - x0) * frame.terrain_cell_size);
    let dzdy = (terrain_height(vec2<u32>(i.x, y1)) - terrain_height(vec2<u32>(i.x, y0)))
        / (f32(y1 - y0) * frame.terrain_cell_size);
    return normalize(vec3<f32>(-dzdx, -dzdy, 1.0));
}
