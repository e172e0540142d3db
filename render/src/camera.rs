//! An orbit camera that frames the content and auto-rotates as a pure function of time.

use glam::{Mat4, Vec3};

/// Orbit camera around `target` (right-handed, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Point looked at, world metres.
    pub target: Vec3,
    /// Distance from the target, metres.
    pub distance_m: f32,
    /// Azimuth about +z, radians (0 looks along +y).
    pub yaw_rad: f32,
    /// Elevation above the xy plane, radians.
    pub pitch_rad: f32,
    /// Vertical field of view, radians.
    pub fov_y_rad: f32,
    /// Auto-rotation rate, rad/s (0: still).
    pub spin_radps: f32,
}

/// An axis-aligned box that holds content.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Bounds {
    /// Bounds of points (None when there are none or none is finite).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Option<Self> {
        let mut b: Option<Self> = None;
        for p in points.into_iter().filter(|p| p.is_finite()) {
            b = Some(match b {
                None => Self { min: *p, max: *p },
                Some(b) => Self {
                    min: b.min.min(*p),
                    max: b.max.max(*p),
                },
            });
        }
        b
    }

    /// Union of two boxes.
    pub fn union(self, o: Self) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Centre.
    pub fn centre(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Radius of the bounding sphere.
    pub fn radius(&self) -> f32 {
        0.5 * (self.max - self.min).length()
    }
}

/// One auto-rotation turn every 12 s by default.
pub const DEFAULT_SPIN_RADPS: f32 = std::f32::consts::TAU / 12.0;

impl OrbitCamera {
    /// A camera that sees all of `bounds` from any azimuth, for an image of `aspect` (w / h).
    pub fn framing(bounds: &Bounds, aspect: f32) -> Self {
        let fov_y_rad = 40_f32.to_radians();
        let r = bounds.radius().max(1e-3);
        // The sphere must fit both the vertical and the horizontal field of view.
        let half_fov_x = ((fov_y_rad * 0.5).tan() * aspect.max(1e-3)).atan();
        let half = (fov_y_rad * 0.5).min(half_fov_x);
        Self {
            target: bounds.centre(),
            distance_m: 1.1 * r / half.sin(),
            yaw_rad: 35_f32.to_radians(),
            pitch_rad: 25_f32.to_radians(),
            fov_y_rad,
            spin_radps: DEFAULT_SPIN_RADPS,
        }
    }

    /// Azimuth at time `t_secs` of the auto-rotation.
    pub fn yaw_at(&self, t_secs: f32) -> f32 {
        self.yaw_rad + self.spin_radps * t_secs
    }

    /// Eye position at time `t_secs`.
    pub fn eye_at(&self, t_secs: f32) -> Vec3 {
        let yaw = self.yaw_at(t_secs);
        let (sp, cp) = self.pitch_rad.sin_cos();
        let dir = Vec3::new(yaw.sin() * cp, -yaw.cos() * cp, sp);
        self.target + dir * self.distance_m
    }

    /// View-projection matrix (wgpu clip space, depth 0..1) at time `t_secs`.
    pub fn view_proj(&self, aspect: f32, t_secs: f32) -> Mat4 {
        let eye = self.eye_at(t_secs);
        let view = Mat4::look_at_rh(eye, self.target, Vec3::Z);
        let near = (self.distance_m * 0.01).max(1e-4);
        let far = self.distance_m * 10.0;
        Mat4::perspective_rh(self.fov_y_rad, aspect, near, far) * view
    }

    /// Mouse orbit: drag in pixels.
    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        self.yaw_rad -= dx_px * 0.01;
        self.pitch_rad = (self.pitch_rad + dy_px * 0.01).clamp(-1.5, 1.5);
    }

    /// Mouse zoom: positive `steps` moves closer.
    pub fn zoom(&mut self, steps: f32) {
        self.distance_m = (self.distance_m * 0.9_f32.powf(steps)).max(1e-3);
    }

    /// Mouse pan: drag in pixels for an image `height_px` tall.
    pub fn pan(&mut self, dx_px: f32, dy_px: f32, height_px: f32, t_secs: f32) {
        let eye = self.eye_at(t_secs);
        let fwd = (self.target - eye).normalize_or_zero();
        let right = fwd.cross(Vec3::Z).normalize_or_zero();
        let up = right.cross(fwd);
        let m_per_px = 2.0 * self.distance_m * (self.fov_y_rad * 0.5).tan() / height_px.max(1.0);
        self.target += (-dx_px * right + dy_px * up) * m_per_px;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inside_frustum(m: Mat4, p: Vec3) -> bool {
        let c = m * p.extend(1.0);
        c.w > 0.0 && c.x.abs() <= c.w && c.y.abs() <= c.w && c.z >= 0.0 && c.z <= c.w
    }

    #[test]
    fn framing_keeps_every_point_in_view_at_every_time() {
        let pts: Vec<Vec3> = (0..200)
            .map(|i| {
                let t = i as f32 / 199.0;
                Vec3::new(0.25 * (t * 9.0).sin(), -0.15 + 0.3 * t, -0.2 + 0.4 * t * t)
            })
            .collect();
        let b = Bounds::of_points(&pts).expect("points");
        for aspect in [4.0 / 3.0, 16.0 / 9.0, 0.5, 1.0] {
            let cam = OrbitCamera::framing(&b, aspect);
            for k in 0..24 {
                let m = cam.view_proj(aspect, k as f32 * 0.5);
                for p in &pts {
                    assert!(
                        inside_frustum(m, *p),
                        "aspect {aspect} t {} point {p}",
                        k as f32 * 0.5
                    );
                }
            }
        }
    }

    #[test]
    fn rotation_is_a_pure_function_of_time() {
        let b = Bounds {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let cam = OrbitCamera::framing(&b, 1.0);
        assert_eq!(cam.view_proj(1.0, 3.25), cam.view_proj(1.0, 3.25));
        let period = std::f32::consts::TAU / cam.spin_radps;
        assert!((cam.eye_at(0.0) - cam.eye_at(period)).length() < 1e-4);
        assert!((cam.eye_at(0.0) - cam.eye_at(period / 2.0)).length() > 1.0);
    }
}
