//! The viewer's camera: a free camera flown with WASD and the mouse, and a
//! flight mode (heading, pitch, bank, airspeed) with coordinated turns.
//! Both move a [`Pose`] in the scene's world frame (east, north, up; headings
//! clockwise from north, as in `params::Camera`).

use glam::DVec3;

/// Standard gravity, for the flight mode's turn rate. units: m s^-2
const G: f64 = 9.806_65;

/// Where the camera is and where it looks. units: m, deg
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: DVec3,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
}

impl Pose {
    /// The view direction: yaw clockwise from north (+y), pitch above the
    /// local horizontal.
    pub fn forward(&self) -> DVec3 {
        let (y, p) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        DVec3::new(y.sin() * p.cos(), y.cos() * p.cos(), p.sin())
    }

    /// Level right-hand direction (roll ignored: strafing stays level).
    pub fn right(&self) -> DVec3 {
        let y = self.yaw_deg.to_radians();
        DVec3::new(y.cos(), -y.sin(), 0.0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraMode {
    /// WASD moves along the view, Q/E down and up, the mouse turns.
    Free,
    /// W/S pitch, A/D bank, R/F airspeed; the bank turns the heading.
    Flight,
}

/// One frame's camera input, already mapped from keys and the mouse.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Controls {
    /// -1 (S) .. 1 (W)
    pub forward: f64,
    /// -1 (A) .. 1 (D)
    pub right: f64,
    /// -1 (Q) .. 1 (E)
    pub up: f64,
    /// -1 (F) .. 1 (R): the flight mode's throttle.
    pub throttle: f64,
    /// Mouse look, in pixels of drag (x right, y down).
    pub look: [f64; 2],
    /// Wheel notches (positive away from the user).
    pub wheel: f64,
    /// Shift: five times the speed.
    pub fast: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CameraController {
    pub mode: CameraMode,
    /// The free camera's speed. units: m s^-1
    pub speed_mps: f64,
    /// The flight mode's airspeed. units: m s^-1
    pub airspeed_mps: f64,
    /// Mouse-look sensitivity. units: deg per pixel
    pub look_deg_per_px: f64,
}

impl Default for CameraController {
    fn default() -> Self {
        Self { mode: CameraMode::Free, speed_mps: 200.0, airspeed_mps: 70.0, look_deg_per_px: 0.15 }
    }
}

/// The free camera's speed range. units: m s^-1
pub const SPEED_RANGE: (f64, f64) = (1.0, 100_000.0);
/// The flight mode's airspeed range. units: m s^-1
pub const AIRSPEED_RANGE: (f64, f64) = (20.0, 1_000.0);
/// The flight mode's rates: pitch and roll (deg s^-1), throttle (m s^-2).
const PITCH_RATE: f64 = 20.0;
const ROLL_RATE: f64 = 45.0;
const THROTTLE_ACCEL: f64 = 15.0;
/// The flight mode's bank limit. units: deg
pub const MAX_BANK_DEG: f64 = 75.0;

impl CameraController {
    /// Moves `pose` by `dt` seconds of `c`. Returns whether it moved.
    pub fn update(&mut self, pose: &mut Pose, c: &Controls, dt: f64) -> bool {
        let before = *pose;
        if c.wheel != 0.0 {
            let f = 1.2f64.powf(c.wheel);
            match self.mode {
                CameraMode::Free => self.speed_mps = (self.speed_mps * f).clamp(SPEED_RANGE.0, SPEED_RANGE.1),
                CameraMode::Flight => {
                    self.airspeed_mps = (self.airspeed_mps * f).clamp(AIRSPEED_RANGE.0, AIRSPEED_RANGE.1)
                }
            }
        }
        match self.mode {
            CameraMode::Free => {
                pose.yaw_deg += c.look[0] * self.look_deg_per_px;
                pose.pitch_deg = (pose.pitch_deg - c.look[1] * self.look_deg_per_px).clamp(-89.0, 89.0);
                let speed = self.speed_mps * if c.fast { 5.0 } else { 1.0 };
                let v = pose.forward() * c.forward + pose.right() * c.right + DVec3::Z * c.up;
                pose.position += v * speed * dt;
            }
            CameraMode::Flight => {
                pose.pitch_deg = (pose.pitch_deg - c.forward * PITCH_RATE * dt).clamp(-60.0, 60.0);
                pose.roll_deg = (pose.roll_deg + c.right * ROLL_RATE * dt).clamp(-MAX_BANK_DEG, MAX_BANK_DEG);
                self.airspeed_mps =
                    (self.airspeed_mps + c.throttle * THROTTLE_ACCEL * dt).clamp(AIRSPEED_RANGE.0, AIRSPEED_RANGE.1);
                // A coordinated turn: the heading turns at g tan(bank) / v.
                let turn = (G * pose.roll_deg.to_radians().tan() / self.airspeed_mps).to_degrees();
                pose.yaw_deg += turn * dt;
                pose.position += pose.forward() * self.airspeed_mps * dt;
            }
        }
        pose.yaw_deg = pose.yaw_deg.rem_euclid(360.0);
        *pose != before
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose() -> Pose {
        Pose { position: DVec3::new(0.0, 0.0, 1000.0), yaw_deg: 90.0, pitch_deg: 0.0, roll_deg: 0.0 }
    }

    #[test]
    fn the_free_camera_flies_along_its_view() {
        let mut p = pose();
        let mut c = CameraController::default();
        let moved = c.update(&mut p, &Controls { forward: 1.0, ..Default::default() }, 2.0);
        assert!(moved);
        // Heading 90 is east: 2 s at 200 m/s.
        assert!((p.position - DVec3::new(400.0, 0.0, 1000.0)).length() < 1e-9, "{:?}", p.position);
        assert!(!c.update(&mut p, &Controls::default(), 1.0), "no input, no motion");
    }

    #[test]
    fn the_wheel_scales_the_speed_within_its_range() {
        let mut c = CameraController::default();
        let mut p = pose();
        c.update(&mut p, &Controls { wheel: 1.0, ..Default::default() }, 0.0);
        assert!((c.speed_mps - 240.0).abs() < 1e-9);
        c.update(&mut p, &Controls { wheel: 1000.0, ..Default::default() }, 0.0);
        assert_eq!(c.speed_mps, SPEED_RANGE.1);
    }

    #[test]
    fn a_banked_aircraft_turns_at_the_coordinated_rate() {
        // 30 degrees of bank at 100 m/s: g tan(30) / 100 = 0.0566 rad/s.
        let mut c = CameraController { mode: CameraMode::Flight, airspeed_mps: 100.0, ..Default::default() };
        let mut p = Pose { roll_deg: 30.0, yaw_deg: 0.0, ..pose() };
        c.update(&mut p, &Controls::default(), 1.0);
        let expected = (G * 30f64.to_radians().tan() / 100.0).to_degrees();
        assert!((p.yaw_deg - expected).abs() < 1e-9, "{} vs {expected}", p.yaw_deg);
        assert!((p.position.length() - DVec3::new(0.0, 100.0, 1000.0).length()).abs() < 1.0);
    }
}
