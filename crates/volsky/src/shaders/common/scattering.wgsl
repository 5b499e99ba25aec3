// The result of integrating scattering along a ray, and the exact integral
// over one homogeneous segment. Twins: reference::single_scattering.

struct Scattering {
    inscatter: vec3<f32>,      // W m^-2 sr^-1 nm^-1
    transmittance: vec3<f32>,
}

// (1 - exp(-sigma_t dt)) / sigma_t, the exact integral of the transmittance
// over a homogeneous segment, with its limit dt where sigma_t dt is tiny.
fn segment_integral(sigma_t: vec3<f32>, dt: f32) -> vec3<f32> {
    let x = sigma_t * dt;
    let series = dt * (1.0 - 0.5 * x);
    let exact = (1.0 - exp(-x)) / max(sigma_t, vec3<f32>(1e-30));
    return select(exact, series, x < vec3<f32>(1e-3));
}

// Scattering of a ray carried to `ratio` times its length as if the medium
// along it were homogeneous: T becomes T^ratio and L grows with the opacity
// 1 - T. Interpolation uses it to move a neighbour's result to the distance
// of the sample or pixel being filled in. Twin: reference::single_scattering.
fn carry_scattering(s: Scattering, ratio: f32) -> Scattering {
    var out: Scattering;
    out.transmittance = pow(max(s.transmittance, vec3<f32>(1e-6)), vec3<f32>(ratio));
    let opacity = 1.0 - s.transmittance;
    out.inscatter = select(s.inscatter, s.inscatter * (1.0 - out.transmittance) / opacity, opacity > vec3<f32>(1e-4));
    return out;
}
