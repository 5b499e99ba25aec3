//! `volsky probe`: one quantity of the atmosphere model, GPU beside CPU
//! (volsky::probe::compare computes both).

use clap::Subcommand;
use serde_json::json;
use volsky::params::{check_range, Atmosphere};
use volsky::probe::compare::{self, Comparison};
use volsky::{Context, Error};

#[derive(Subcommand)]
pub enum ProbeCommand {
    /// Transmittance from a point to the top of the atmosphere.
    Transmittance {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Cosine of the view zenith angle.
        #[arg(long, allow_negative_numbers = true)]
        mu: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Sky radiance of the default atmosphere (no sun disk), W m^-2 sr^-1 nm^-1.
    Sky {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Sun zenith angle, degrees (90 is on the horizon).
        #[arg(long, allow_negative_numbers = true)]
        sun_zenith_deg: f64,
        /// View zenith angle, degrees (0 looks straight up).
        #[arg(long, allow_negative_numbers = true)]
        view_zenith_deg: f64,
        /// View azimuth measured from the sun's azimuth, degrees.
        #[arg(long, allow_negative_numbers = true)]
        view_azimuth_deg: f64,
        /// Single scattering alone; without it, single plus multiple scattering.
        #[arg(long)]
        single_scattering: bool,
        /// Ray-march steps.
        #[arg(long, default_value_t = 256)]
        steps: u32,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// The fog and lights of a scene along a segment: transmittance, and the
    /// in-scattered radiance arriving at --from from the direction of --to
    /// (single scattering of the sun and every light, with the fog's
    /// self-shadowing and the fog between each light and each point, no
    /// ambient light, the sun and shadowed spots unshadowed by terrain), GPU beside CPU.
    Media {
        /// Scene: an embedded name or a scene file; its fog, lights, sun
        /// and atmosphere are used.
        #[arg(long)]
        scene: Option<String>,
        /// Start of the segment X,Y,Z in metres (world: east, north, up).
        #[arg(long, allow_hyphen_values = true)]
        from: String,
        /// End of the segment X,Y,Z in metres.
        #[arg(long, allow_hyphen_values = true)]
        to: String,
        /// Leave the air out, so that the fog can be checked alone.
        #[arg(long)]
        no_atmosphere: bool,
        /// Midpoint steps along the segment.
        #[arg(long, default_value_t = 1024)]
        steps: u32,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Irradiance on a horizontal surface from the sun and from the sky,
    /// W m^-2 nm^-1: the GPU's tables against the CPU twin's.
    Irradiance {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Sun zenith angle, degrees (90 is on the horizon).
        #[arg(long, allow_negative_numbers = true)]
        sun_zenith_deg: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

fn print(label: &str, c: &Comparison, units: &str, json_out: bool, extra: serde_json::Value) {
    if json_out {
        let mut v = json!({ "wavelengths_nm": [680, 550, 440], "units": units, "gpu": c.gpu, "cpu": c.cpu });
        if let (Some(obj), Some(extra)) = (v.as_object_mut(), extra.as_object()) {
            obj.extend(extra.clone());
        }
        println!("{v}");
    } else {
        println!("{label} ({units}) at 680/550/440 nm");
        println!("  gpu: {:.6e} {:.6e} {:.6e}", c.gpu[0], c.gpu[1], c.gpu[2]);
        println!("  cpu: {:.6e} {:.6e} {:.6e}", c.cpu[0], c.cpu[1], c.cpu[2]);
    }
}

pub fn run(cmd: ProbeCommand) -> Result<(), Error> {
    let atm = Atmosphere::default();
    let thickness = atm.top_radius_m - atm.bottom_radius_m;
    match cmd {
        ProbeCommand::Transmittance { altitude_m, mu, json } => {
            check_range("--altitude-m", altitude_m, 0.0, thickness)?;
            check_range("--mu", mu, -1.0, 1.0)?;
            let c = compare::transmittance(&Context::new()?, &atm, altitude_m, mu)?;
            print("transmittance to the top of the atmosphere", &c, "1", json, json!({}));
        }
        ProbeCommand::Sky {
            altitude_m,
            sun_zenith_deg,
            view_zenith_deg,
            view_azimuth_deg,
            single_scattering,
            steps,
            json,
        } => {
            let atm = Atmosphere { multiple_scattering: !single_scattering, ..atm };
            check_range("--altitude-m", altitude_m, 0.0, 1.0e6)?;
            check_range("--sun-zenith-deg", sun_zenith_deg, 0.0, 180.0)?;
            check_range("--view-zenith-deg", view_zenith_deg, 0.0, 180.0)?;
            check_range("--view-azimuth-deg", view_azimuth_deg, -360.0, 360.0)?;
            check_range("--steps", steps as f64, 1.0, 100_000.0)?;
            let ray = compare::SkyRay { altitude_m, sun_zenith_deg, view_zenith_deg, view_azimuth_deg, steps };
            let c = compare::sky(&Context::new()?, &atm, ray)?;
            let scattering = if single_scattering { "single" } else { "single+multiple" };
            print("sky radiance", &c, "W m^-2 sr^-1 nm^-1", json, json!({ "scattering": scattering, "steps": steps }));
        }
        ProbeCommand::Media { scene, from, to, no_atmosphere, steps, json } => {
            let scene = match scene {
                Some(name) => volsky::Scene::named_or_file(&name)?,
                None => volsky::Scene::default_scene(),
            };
            scene.validate()?;
            let from = glam::DVec3::from(crate::render::parse_position("--from", &from)?);
            let to = glam::DVec3::from(crate::render::parse_position("--to", &to)?);
            let d = (to - from).length();
            if !(0.01..=1.0e6).contains(&d) {
                return Err(volsky::ParamError {
                    field: "--to".into(),
                    value: format!("{to} ({d:.3} m from --from)"),
                    allowed: "a point 0.01 ..= 1e6 m from --from".into(),
                }
                .into());
            }
            check_range("--steps", steps as f64, 1.0, 100_000.0)?;
            let r = scene.atmosphere.bottom_radius_m;
            for (flag, p) in [("--from", from), ("--to", to)] {
                let altitude = (p + glam::DVec3::new(0.0, 0.0, r)).length() - r;
                if !(0.0..=thickness).contains(&altitude) {
                    return Err(volsky::ParamError {
                        field: flag.into(),
                        value: format!("{p} (altitude {altitude:.1} m)"),
                        allowed: format!("points 0 ..= {thickness} m above the planet's sphere"),
                    }
                    .into());
                }
            }
            let c = compare::media(&Context::new()?, &scene, from, to, !no_atmosphere, steps)?;
            if json {
                println!(
                    "{}",
                    json!({
                        "wavelengths_nm": [680, 550, 440],
                        "steps": steps,
                        "atmosphere": !no_atmosphere,
                        "transmittance": { "units": "1", "gpu": c.transmittance.gpu, "cpu": c.transmittance.cpu },
                        "in_scattering": {
                            "units": "W m^-2 sr^-1 nm^-1",
                            "gpu": c.in_scattering.gpu,
                            "cpu": c.in_scattering.cpu,
                        },
                    })
                );
            } else {
                print("transmittance", &c.transmittance, "1", false, json!({}));
                print("in-scattering", &c.in_scattering, "W m^-2 sr^-1 nm^-1", false, json!({}));
            }
        }
        ProbeCommand::Irradiance { altitude_m, sun_zenith_deg, json } => {
            check_range("--altitude-m", altitude_m, 0.0, thickness)?;
            check_range("--sun-zenith-deg", sun_zenith_deg, 0.0, 180.0)?;
            let e = compare::irradiance(&Context::new()?, &atm, altitude_m, sun_zenith_deg)?;
            let units = "W m^-2 nm^-1";
            if json {
                println!(
                    "{}",
                    json!({ "wavelengths_nm": [680, 550, 440], "units": units, "direct": e.direct, "sky": e.sky })
                );
            } else {
                print("direct irradiance (horizontal)", &e.direct, units, false, json!({}));
                print("sky irradiance (horizontal)", &e.sky, units, false, json!({}));
            }
        }
    }
    Ok(())
}
