//! Time of day: the sun's place in the sky from the local solar time, the
//! latitude and the day of the year, so that a time slider (and its
//! animation) moves the sun as the day does.
//!
//! A low-precision solar position (about 1 degree): the declination
//! delta = -23.44 deg cos(2 pi (N + 10) / 365) and the hour angle
//! h = 15 deg (t - 12) in local solar time t. In the east-north-up frame the
//! sun's direction is
//!   east  = -cos(delta) sin(h),
//!   north =  sin(delta) cos(phi) - cos(delta) cos(h) sin(phi),
//!   up    =  sin(delta) sin(phi) + cos(delta) cos(h) cos(phi),
//! at latitude phi; elevation = asin(up), azimuth = atan2(east, north)
//! (clockwise from north, as `params::Sun` has it).

/// The clock that places the sun.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunClock {
    /// Local solar time. units: h (0 ..= 24)
    pub hours: f64,
    /// units: deg (-90 ..= 90), north positive
    pub latitude_deg: f64,
    /// 1 = 1 January ..= 365
    pub day_of_year: u32,
    /// Animation speed: clock hours per second of viewing (0 stops it).
    /// units: h s^-1
    pub hours_per_second: f64,
}

impl Default for SunClock {
    fn default() -> Self {
        // A mid-latitude late-June morning.
        Self { hours: 7.0, latitude_deg: 45.0, day_of_year: 172, hours_per_second: 0.0 }
    }
}

impl SunClock {
    /// (elevation, azimuth) of the sun. units: deg
    pub fn sun(&self) -> (f64, f64) {
        sun_position(self.latitude_deg, self.day_of_year, self.hours)
    }

    /// Moves the clock on by `dt` seconds of viewing, wrapping at midnight.
    /// Returns whether the time changed.
    pub fn advance(&mut self, dt: f64) -> bool {
        if self.hours_per_second == 0.0 || dt == 0.0 {
            return false;
        }
        self.hours = (self.hours + self.hours_per_second * dt).rem_euclid(24.0);
        true
    }
}

/// The sun's elevation and compass azimuth at `latitude_deg` on
/// `day_of_year` at local solar time `hours`. units: deg
pub fn sun_position(latitude_deg: f64, day_of_year: u32, hours: f64) -> (f64, f64) {
    let delta = (-23.44f64).to_radians() * (std::f64::consts::TAU * (day_of_year as f64 + 10.0) / 365.0).cos();
    let h = (15.0 * (hours - 12.0)).to_radians();
    let phi = latitude_deg.to_radians();
    let east = -delta.cos() * h.sin();
    let north = delta.sin() * phi.cos() - delta.cos() * h.cos() * phi.sin();
    let up = delta.sin() * phi.sin() + delta.cos() * h.cos() * phi.cos();
    let elevation = up.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = east.atan2(north).to_degrees().rem_euclid(360.0);
    (elevation, azimuth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_equinox_sun_at_the_equator() {
        // Day 80 (about 21 March): the declination is within 0.5 deg of 0.
        let (el, _) = sun_position(0.0, 80, 12.0);
        assert!(el > 89.0, "{el}");
        let (el, az) = sun_position(0.0, 80, 6.0);
        assert!(el.abs() < 0.6 && (az - 90.0).abs() < 0.6, "sunrise in the east: {el} {az}");
        let (el, az) = sun_position(0.0, 80, 18.0);
        assert!(el.abs() < 0.6 && (az - 270.0).abs() < 0.6, "sunset in the west: {el} {az}");
    }

    #[test]
    fn the_midsummer_noon_sun_at_45_north() {
        // Elevation 90 - 45 + 23.44 at noon, due south.
        let (el, az) = sun_position(45.0, 172, 12.0);
        assert!((el - 68.44).abs() < 0.1, "{el}");
        assert!((az - 180.0).abs() < 1e-6, "{az}");
        let (el, _) = sun_position(45.0, 172, 0.0);
        assert!((el + 21.56).abs() < 0.1, "midnight: {el}");
    }

    #[test]
    fn the_clock_wraps_at_midnight() {
        let mut c = SunClock { hours: 23.5, hours_per_second: 1.0, ..Default::default() };
        assert!(c.advance(1.0));
        assert!((c.hours - 0.5).abs() < 1e-12);
        c.hours_per_second = 0.0;
        assert!(!c.advance(1.0));
    }
}
