//! Seeded procedural terrain: a ridged multifractal heightfield over a square
//! tile, bent to follow the planet's curvature and faded to sea level at its
//! border so that it meets the planet's sphere. The GPU draws it as a mesh
//! (shaders/common/terrain.wgsl); the CPU reference ray-casts the same
//! triangles, so both see one surface.

use crate::params::Terrain;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// Cells per side of a culling chunk of the terrain mesh.
pub const TERRAIN_CHUNK_CELLS: u32 = 32;

/// The terrain's index list and its chunks.
pub struct TerrainMesh {
    pub indices: Vec<u32>,
    pub chunks: Vec<TerrainChunk>,
}

/// A square of cells of the mesh: its stretch of the index list and its
/// world-space bounding box.
#[derive(Debug, Clone)]
pub struct TerrainChunk {
    pub indices: std::ops::Range<u32>,
    /// units: m
    pub min: DVec3,
    pub max: DVec3,
}

impl TerrainChunk {
    /// Whether any of the box might be inside the clip volume of
    /// `clip_from_camera` (camera-relative position -> clip space, depth 0 to
    /// w): false only when all eight corners lie outside one of its planes.
    pub fn may_be_visible(&self, clip_from_camera: &glam::DMat4, camera_position: DVec3) -> bool {
        let corners: [glam::DVec4; 8] = std::array::from_fn(|k| {
            let p = DVec3::new(
                if k & 1 == 0 { self.min.x } else { self.max.x },
                if k & 2 == 0 { self.min.y } else { self.max.y },
                if k & 4 == 0 { self.min.z } else { self.max.z },
            );
            *clip_from_camera * (p - camera_position).extend(1.0)
        });
        let planes: [fn(&glam::DVec4) -> f64; 6] =
            [|c| c.w + c.x, |c| c.w - c.x, |c| c.w + c.y, |c| c.w - c.y, |c| c.z, |c| c.w - c.z];
        !planes.iter().any(|plane| corners.iter().all(|c| plane(c) < 0.0))
    }
}

#[derive(Debug, Clone)]
pub struct Heightfield {
    /// Vertices per side.
    pub resolution: u32,
    /// Side of the tile. units: m
    pub size_m: f64,
    /// Grid spacing. units: m
    pub cell_m: f64,
    /// World z of vertex (i, j) at index j * resolution + i, including the
    /// curvature drop (x^2 + y^2) / (2 R). units: m
    pub z: Vec<f32>,
    /// Range of `z`. units: m
    pub z_min: f64,
    pub z_max: f64,
    /// Highest altitude above sea level before the curvature drop. units: m
    pub peak_m: f64,
}

fn hash(x: i64, y: i64, seed: u32) -> u32 {
    let mut h =
        (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^ (h >> 15)
}

fn gradient(x: i64, y: i64, seed: u32) -> DVec2 {
    let a = hash(x, y, seed) as f64 / u32::MAX as f64 * std::f64::consts::TAU;
    DVec2::new(a.cos(), a.sin())
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// 2D gradient (Perlin-style) noise, roughly in [-0.7, 0.7].
fn gradient_noise(p: DVec2, seed: u32) -> f64 {
    let i = p.floor();
    let f = p - i;
    let (ix, iy) = (i.x as i64, i.y as i64);
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let corner = |dx: i64, dy: i64| gradient(ix + dx, iy + dy, seed).dot(f - DVec2::new(dx as f64, dy as f64));
    let (u, v) = (fade(f.x), fade(f.y));
    let (c00, c10, c01, c11) = (corner(0, 0), corner(1, 0), corner(0, 1), corner(1, 1));
    let a = c00 + u * (c10 - c00);
    let b = c01 + u * (c11 - c01);
    a + v * (b - a)
}

/// Ridged multifractal (Musgrave): sharp crests from 1 - |noise|, each octave
/// weighted by the one before so valleys stay smooth.
fn ridged(p: DVec2, seed: u32) -> f64 {
    let mut sum = 0.0;
    let mut amplitude = 1.0;
    let mut frequency = 1.0;
    let mut weight = 1.0;
    let mut norm = 0.0;
    for octave in 0..8 {
        let n = 1.0 - gradient_noise(p * frequency, seed.wrapping_add(octave * 1013)).abs() * 1.4;
        let n = n.clamp(0.0, 1.0);
        let s = n * n * weight;
        weight = (s * 2.0).clamp(0.0, 1.0);
        sum += s * amplitude;
        norm += amplitude;
        amplitude *= 0.5;
        frequency *= 2.03;
    }
    sum / norm
}

impl Heightfield {
    pub fn generate(t: &Terrain, bottom_radius_m: f64) -> Self {
        let n = t.resolution as usize;
        let cell = t.size_m / (n - 1) as f64;
        let half = 0.5 * t.size_m;
        // Features about 12 km across at the base frequency, whatever the tile size.
        let feature_m = 12_000.0;
        let mut raw = vec![0.0f64; n * n];
        // Row by row on every core: each texel is its own, so the field is
        // the same as a serial loop's, bit for bit.
        raw.par_chunks_mut(n).enumerate().for_each(|(j, row)| {
            for (i, texel) in row.iter_mut().enumerate() {
                let x = -half + i as f64 * cell;
                let y = -half + j as f64 * cell;
                let p = DVec2::new(x, y) / feature_m;
                // Ridges, gathered into ranges by a low-frequency mask so that
                // broad valleys separate them.
                let mask = smoothstep(-0.35, 0.45, gradient_noise(p * 0.4 + 17.0, t.seed ^ 0x5bd1));
                let h = ridged(p, t.seed).powf(1.5) * (0.2 + 0.8 * mask);
                // Fade to sea level over the outer 25 % of the tile.
                let edge = (half - x.abs().max(y.abs())) / (0.25 * half);
                let e = smoothstep(0.0, 1.0, edge);
                *texel = h.max(0.0) * e;
            }
        });
        let lo = raw.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = raw.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut z = vec![0.0f32; n * n];
        for j in 0..n {
            for i in 0..n {
                let x = -half + i as f64 * cell;
                let y = -half + j as f64 * cell;
                // A power curve keeps valley floors low and peaks sharp.
                let height = ((raw[j * n + i] - lo) / (hi - lo).max(1e-12)).powf(1.3) * t.max_height_m;
                z[j * n + i] = (height - (x * x + y * y) / (2.0 * bottom_radius_m)) as f32;
            }
        }
        let z_min = z.iter().cloned().fold(f32::INFINITY, f32::min) as f64;
        let z_max = z.iter().cloned().fold(f32::NEG_INFINITY, f32::max) as f64;
        Self {
            resolution: t.resolution,
            size_m: t.size_m,
            cell_m: cell,
            z,
            z_min,
            z_max,
            peak_m: if hi > lo { t.max_height_m } else { 0.0 },
        }
    }

    fn half(&self) -> f64 {
        0.5 * self.size_m
    }

    fn z_at(&self, i: u32, j: u32) -> f64 {
        let n = self.resolution;
        self.z[(j.min(n - 1) * n + i.min(n - 1)) as usize] as f64
    }

    /// World position of vertex (i, j). Twin: WGSL terrain_position (which is camera-relative).
    pub fn vertex_position(&self, i: u32, j: u32) -> DVec3 {
        DVec3::new(-self.half() + i as f64 * self.cell_m, -self.half() + j as f64 * self.cell_m, self.z_at(i, j))
    }

    /// Twin: WGSL terrain_normal.
    pub fn vertex_normal(&self, i: u32, j: u32) -> DVec3 {
        let n = self.resolution;
        let (x0, x1) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let (y0, y1) = (j.saturating_sub(1), (j + 1).min(n - 1));
        let dzdx = (self.z_at(x1, j) - self.z_at(x0, j)) / ((x1 - x0) as f64 * self.cell_m);
        let dzdy = (self.z_at(i, y1) - self.z_at(i, y0)) / ((y1 - y0) as f64 * self.cell_m);
        DVec3::new(-dzdx, -dzdy, 1.0).normalize()
    }

    /// The GPU mesh: two counter-clockwise triangles per cell (seen from
    /// above), split along the (0,0)-(1,1) diagonal, vertex (i, j) at index
    /// j * resolution + i, grouped in square chunks of TERRAIN_CHUNK_CELLS
    /// cells a side so that the renderer can skip the chunks a view cannot
    /// see. Row by row inside a chunk, so that the rasterizer's vertex cache
    /// reuses the vertices shared by neighbouring cells (the vertex shader
    /// runs about once per vertex instead of six times per cell).
    pub fn mesh(&self) -> TerrainMesh {
        let n = self.resolution;
        let cells = n - 1;
        let mut indices = Vec::with_capacity((cells * cells * 6) as usize);
        let mut chunks = Vec::new();
        for cj in (0..cells).step_by(TERRAIN_CHUNK_CELLS as usize) {
            for ci in (0..cells).step_by(TERRAIN_CHUNK_CELLS as usize) {
                let start = indices.len() as u32;
                let (i_end, j_end) = ((ci + TERRAIN_CHUNK_CELLS).min(cells), (cj + TERRAIN_CHUNK_CELLS).min(cells));
                let (mut z_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for j in cj..j_end {
                    for i in ci..i_end {
                        let v = |di: u32, dj: u32| (j + dj) * n + i + di;
                        indices.extend_from_slice(&[v(0, 0), v(1, 0), v(1, 1), v(0, 0), v(1, 1), v(0, 1)]);
                    }
                }
                for j in cj..=j_end {
                    for i in ci..=i_end {
                        let z = self.z_at(i, j);
                        (z_lo, z_hi) = (z_lo.min(z), z_hi.max(z));
                    }
                }
                let lo = self.vertex_position(ci, cj);
                let hi = self.vertex_position(i_end, j_end);
                chunks.push(TerrainChunk {
                    indices: start..indices.len() as u32,
                    min: DVec3::new(lo.x, lo.y, z_lo),
                    max: DVec3::new(hi.x, hi.y, z_hi),
                });
            }
        }
        TerrainMesh { indices, chunks }
    }

    /// Surface z and interpolated vertex normal at world (x, y), on the same
    /// two triangles per cell as the GPU mesh (split along the (0,0)-(1,1)
    /// diagonal). None outside the tile.
    pub fn surface_at(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
        let gx = (x + self.half()) / self.cell_m;
        let gy = (y + self.half()) / self.cell_m;
        let cells = (self.resolution - 1) as f64;
        if !(0.0..=cells).contains(&gx) || !(0.0..=cells).contains(&gy) {
            return None;
        }
        let i = (gx.floor() as u32).min(self.resolution - 2);
        let j = (gy.floor() as u32).min(self.resolution - 2);
        let (fx, fy) = (gx - i as f64, gy - j as f64);
        // Barycentric weights of the corners (00, 10, 11, 01).
        let w = if fx > fy { [1.0 - fx, fx - fy, fy, 0.0] } else { [1.0 - fy, 0.0, fx, fy - fx] };
        let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
        let mut z = 0.0;
        let mut normal = DVec3::ZERO;
        for (wk, (ci, cj)) in w.iter().zip(corners) {
            if *wk != 0.0 {
                z += wk * self.z_at(ci, cj);
                normal += *wk * self.vertex_normal(ci, cj);
            }
        }
        Some((z, normal.normalize()))
    }

    /// First hit of the ray origin + t dir (world frame) with the terrain for
    /// t in (t_min, t_max): march in quarter-cell steps inside the tile's box,
    /// then bisect the sign change. Returns t.
    pub fn intersect_ray(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
        let h = self.half();
        let lo = DVec3::new(-h, -h, self.z_min);
        let hi = DVec3::new(h, h, self.z_max);
        // Slab test against the tile's bounding box.
        let inv = dir.recip();
        let t0 = (lo - origin) * inv;
        let t1 = (hi - origin) * inv;
        let t_enter = t0.min(t1).max_element().max(t_min);
        let t_exit = t0.max(t1).min_element().min(t_max);
        if t_enter.partial_cmp(&t_exit) != Some(std::cmp::Ordering::Less) {
            return None;
        }
        let above = |t: f64| -> Option<f64> {
            let p = origin + dir * t;
            self.surface_at(p.x, p.y).map(|(z, _)| p.z - z)
        };
        let step = 0.25 * self.cell_m;
        let mut t_prev = t_enter;
        let mut f_prev = above(t_prev);
        let mut t = t_enter;
        while t < t_exit {
            t = (t + step).min(t_exit);
            let f = above(t);
            if let (Some(a), Some(b)) = (f_prev, f) {
                if a > 0.0 && b <= 0.0 {
                    let (mut ta, mut tb) = (t_prev, t);
                    for _ in 0..40 {
                        let tm = 0.5 * (ta + tb);
                        if above(tm).is_some_and(|v| v > 0.0) {
                            ta = tm;
                        } else {
                            tb = tm;
                        }
                    }
                    return Some(0.5 * (ta + tb));
                }
            }
            t_prev = t;
            f_prev = f;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_terrain_is_big_and_tall_enough_for_god_rays() {
        let t = Terrain::default();
        let hf = Heightfield::generate(&t, 6_360_000.0);
        assert!(hf.size_m >= 40_000.0);
        assert!(hf.peak_m >= 2_000.0, "peak {}", hf.peak_m);
        // The border sits on the sphere: only the curvature drop remains.
        let corner = hf.vertex_position(0, 0);
        let drop = (corner.x * corner.x + corner.y * corner.y) / (2.0 * 6_360_000.0);
        assert!((corner.z + drop).abs() < 0.01, "{}", corner.z);
    }

    #[test]
    fn same_seed_same_terrain_other_seed_other_terrain() {
        let t = Terrain { resolution: 64, ..Terrain::default() };
        let a = Heightfield::generate(&t, 6.36e6);
        let b = Heightfield::generate(&t, 6.36e6);
        let c = Heightfield::generate(&Terrain { seed: 8, ..t }, 6.36e6);
        assert_eq!(a.z, b.z);
        assert_ne!(a.z, c.z);
    }

    #[test]
    fn ray_cast_hits_the_interpolated_surface() {
        let t = Terrain { resolution: 128, ..Terrain::default() };
        let hf = Heightfield::generate(&t, 6.36e6);
        let origin = DVec3::new(1234.0, -2345.0, 5000.0);
        let dir = DVec3::new(0.3, 0.2, -1.0).normalize();
        let hit = hf.intersect_ray(origin, dir, 0.0, 1e6).expect("a downward ray hits");
        let p = origin + dir * hit;
        let (z, n) = hf.surface_at(p.x, p.y).unwrap();
        assert!((p.z - z).abs() < 1e-3);
        assert!(n.z > 0.0);
        // An upward ray from above the peaks misses.
        assert!(hf.intersect_ray(origin, DVec3::Z, 0.0, 1e6).is_none());
    }
    /// The GPU's index list covers every cell with two counter-clockwise
    /// triangles (seen from above) whose planes are the surface that
    /// surface_at (and so the CPU reference) interpolates, and its chunks
    /// split the list into boxes that hold their triangles.
    #[test]
    fn mesh_indices_are_the_cpu_triangulation() {
        let t = Terrain { resolution: 71, ..Terrain::default() };
        let hf = Heightfield::generate(&t, 6.36e6);
        let n = hf.resolution;
        let mesh = hf.mesh();
        let indices = &mesh.indices;
        assert_eq!(indices.len() as u32, (n - 1) * (n - 1) * 6);
        assert_eq!(mesh.chunks.len(), 9, "70 cells a side in chunks of {TERRAIN_CHUNK_CELLS}");
        let mut next = 0;
        for chunk in &mesh.chunks {
            assert_eq!(chunk.indices.start, next, "chunks follow one another");
            next = chunk.indices.end;
            for &v in &indices[chunk.indices.start as usize..chunk.indices.end as usize] {
                let p = hf.vertex_position(v % n, v / n);
                assert!(p.cmpge(chunk.min - 1e-9).all() && p.cmple(chunk.max + 1e-9).all(), "{p} outside {chunk:?}");
            }
        }
        assert_eq!(next as usize, indices.len());
        let mut uses = vec![0u32; (n * n) as usize];
        for tri in indices.chunks(3) {
            let p: Vec<DVec3> = tri
                .iter()
                .map(|&v| {
                    uses[v as usize] += 1;
                    hf.vertex_position(v % n, v / n)
                })
                .collect();
            let normal = (p[1] - p[0]).cross(p[2] - p[0]);
            assert!(normal.z > 0.0, "triangle {tri:?} is clockwise seen from above");
            // Inside the triangle, off its edges: the barycentric mix of its corners.
            let c = p[0] * 0.5 + p[1] * 0.3 + p[2] * 0.2;
            let (z, _) = hf.surface_at(c.x, c.y).expect("inside the tile");
            assert!((z - c.z).abs() < 1e-6 * hf.size_m, "triangle {tri:?}: {z} vs {}", c.z);
        }
        // Interior vertices are shared by six triangles, as in a regular grid.
        assert_eq!(uses[(n + 1) as usize], 6);
        assert!(uses.iter().all(|&u| u >= 1));
    }
}
