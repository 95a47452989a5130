//! The orbit camera of common 3-D tools: the eye on a sphere about a target, turned by yaw
//! (about the world's up, +Y) and pitch; panning moves the target in the view plane, zooming
//! scales the distance.
//!
//! The eye is `target + distance * (cos(pitch) sin(yaw), sin(pitch), cos(pitch) cos(yaw))`, with
//! `|pitch| <= PITCH_LIMIT` so that the view never looks straight along the up axis.
use glam::DVec3;
use vitreous_render::Camera;

/// The largest pitch, radians (just under 90 degrees).
pub const PITCH_LIMIT: f64 = 1.55;

/// Radians per pixel of mouse travel when orbiting.
const TURN: f64 = 0.008;

/// An orbit about a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// The point looked at.
    pub target: DVec3,
    /// The eye's distance from the target, `> 0`.
    pub distance: f64,
    /// Radians about +Y.
    pub yaw: f64,
    /// Radians above the horizontal plane.
    pub pitch: f64,
    /// The vertical field of view, radians.
    pub yfov: f64,
}

impl Orbit {
    /// The orbit that reproduces `camera`, about the point on its line of sight nearest to
    /// `center` (the scene's centre), at least `min_distance` in front of the eye.
    pub fn from_camera(camera: &Camera, center: DVec3, min_distance: f64) -> Self {
        let distance = (center - camera.eye).dot(camera.forward).max(min_distance);
        let back = -camera.forward;
        Self {
            target: camera.eye + camera.forward * distance,
            distance,
            yaw: back.x.atan2(back.z),
            pitch: back.y.clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT),
            yfov: camera.yfov,
        }
    }

    /// The eye.
    pub fn eye(&self) -> DVec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * DVec3::new(cp * sy, sp, cp * cy)
    }

    /// The camera of this orbit.
    pub fn camera(&self) -> Camera {
        Camera::look_at(self.eye(), self.target, DVec3::Y, self.yfov)
    }

    /// Turns the view by a mouse drag of `(dx, dy)` pixels (dragging right turns the scene right).
    pub fn turn(&mut self, dx: f64, dy: f64) {
        self.yaw -= dx * TURN;
        self.pitch = (self.pitch + dy * TURN).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Moves the target by a drag of `(dx, dy)` pixels in a view `height` pixels high, so that the
    /// point under the cursor at the target's depth follows it.
    pub fn pan(&mut self, dx: f64, dy: f64, height: f64) {
        let cam = self.camera();
        let right = cam.forward.cross(cam.up);
        let per_px = 2.0 * self.distance * (0.5 * self.yfov).tan() / height.max(1.0);
        self.target += (-dx * right + dy * cam.up) * per_px;
    }

    /// Zooms by `steps` (positive: closer), each step 10 %, the distance kept within
    /// `[min, max]`.
    pub fn zoom(&mut self, steps: f64, min: f64, max: f64) {
        self.distance = (self.distance * 0.9f64.powf(steps)).clamp(min, max.max(min));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).length() <= tol
    }

    #[test]
    fn an_orbit_from_a_camera_gives_the_camera_back() {
        let cam = Camera::look_at(
            DVec3::new(3.0, 2.0, 5.0),
            DVec3::new(0.0, 0.5, 0.0),
            DVec3::Y,
            0.7,
        );
        let o = Orbit::from_camera(&cam, DVec3::new(0.2, 0.3, -0.1), 0.01);
        let back = o.camera();
        assert!(close(back.eye, cam.eye, 1e-9), "{:?} {:?}", back.eye, cam.eye);
        assert!(close(back.forward, cam.forward, 1e-9));
        assert!(close(back.up, cam.up, 1e-9));
        assert_eq!(back.yfov, cam.yfov);
    }

    #[test]
    fn turning_keeps_the_target_and_the_distance() {
        let mut o = Orbit {
            target: DVec3::new(1.0, 2.0, 3.0),
            distance: 4.0,
            yaw: 0.3,
            pitch: 0.2,
            yfov: 0.8,
        };
        let before = o.eye();
        o.turn(40.0, -25.0);
        assert!(((o.eye() - o.target).length() - 4.0).abs() < 1e-12);
        assert!(!close(o.eye(), before, 1e-3));
        // The camera looks at the target.
        let c = o.camera();
        assert!(close(c.forward, (o.target - c.eye).normalize(), 1e-12));
        // Pitch stops short of the pole.
        o.turn(0.0, 1e6);
        assert_eq!(o.pitch, PITCH_LIMIT);
        assert!(o.camera().forward.is_finite());
    }

    #[test]
    fn panning_follows_the_cursor_and_keeps_the_direction() {
        let mut o = Orbit {
            target: DVec3::ZERO,
            distance: 2.0,
            yaw: 0.0,
            pitch: 0.0,
            yfov: std::f64::consts::FRAC_PI_2,
        };
        let f = o.camera().forward;
        // Half the view's height at the target's depth is distance * tan(fov / 2) = 2.
        o.pan(0.0, 50.0, 100.0);
        assert!(
            close(o.target, DVec3::new(0.0, 2.0, 0.0), 1e-12),
            "{:?}",
            o.target
        );
        assert!(close(o.camera().forward, f, 1e-12));
        // Dragging right moves the scene right: the target moves left (-X seen from +Z).
        o.pan(50.0, 0.0, 100.0);
        assert!(o.target.x < -1.9, "{:?}", o.target);
    }

    #[test]
    fn zooming_scales_the_distance_within_bounds() {
        let mut o = Orbit {
            target: DVec3::ZERO,
            distance: 1.0,
            yaw: 0.0,
            pitch: 0.0,
            yfov: 1.0,
        };
        o.zoom(1.0, 0.1, 10.0);
        assert!((o.distance - 0.9).abs() < 1e-12);
        o.zoom(-1e3, 0.1, 10.0);
        assert_eq!(o.distance, 10.0);
        o.zoom(1e3, 0.1, 10.0);
        assert_eq!(o.distance, 0.1);
    }
}
