//! The pinhole camera: eye, target, up and a vertical field of view mapped
//! to primary-ray directions for film coordinates (row 0 at the top).

use glam::Vec3;

/// Why a camera description is unusable.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    #[error("camera eye and target coincide or are not finite")]
    DegenerateView,
    #[error("camera up vector {0} is zero or parallel to the view direction")]
    DegenerateUp(Vec3),
    #[error("camera fov {0}° must lie in (0, 180)")]
    BadFov(f32),
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
}

impl Camera {
    /// A camera at `eye` looking at `target` with vertical field of view
    /// `fov_degrees`.
    pub fn look_at(
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        fov_degrees: f32,
    ) -> Result<Self, CameraError> {
        let forward = (target - eye).normalize_or_zero();
        if forward == Vec3::ZERO || !forward.is_finite() || !eye.is_finite() {
            return Err(CameraError::DegenerateView);
        }
        let right = forward.cross(up).normalize_or_zero();
        if right == Vec3::ZERO || !right.is_finite() {
            return Err(CameraError::DegenerateUp(up));
        }
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(CameraError::BadFov(fov_degrees));
        }
        Ok(Self {
            eye,
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (0.5 * fov_degrees.to_radians()).tan(),
        })
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The unit direction through film point (`x`, `y`) in pixels of a
    /// `width`×`height` film, `y` growing downwards.
    #[inline]
    pub fn direction(&self, x: f32, y: f32, width: u32, height: u32) -> Vec3 {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * x / width as f32 - 1.0) * self.tan_half_fov * aspect;
        let sy = (1.0 - 2.0 * y / height as f32) * self.tan_half_fov;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_and_edges_follow_the_field_of_view() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 90.0).unwrap();
        let c = cam.direction(50.0, 50.0, 100, 100);
        assert!((c - -Vec3::Z).length() < 1e-6);
        // Top edge of a 90° vertical fov is 45° up.
        let top = cam.direction(50.0, 0.0, 100, 100);
        assert!((top.y - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5);
        // Right edge goes towards +X for a camera looking down -Z with +Y up.
        assert!(cam.direction(100.0, 50.0, 100, 100).x > 0.5);
    }

    #[test]
    fn degenerate_cameras_are_refused() {
        assert!(Camera::look_at(Vec3::ZERO, Vec3::ZERO, Vec3::Y, 40.0).is_err());
        assert!(Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, 40.0).is_err());
        assert!(Camera::look_at(Vec3::ZERO, Vec3::X, Vec3::Y, 180.0).is_err());
    }
}
