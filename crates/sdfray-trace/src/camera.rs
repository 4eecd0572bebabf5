//! Pinhole cameras: primary rays through pixel centres, pixel (0, 0) top-left,
//! vertical field of view in degrees, right-handed with y up by default.

use glam::Vec3;
use sdfray_shape::unit_vector;

/// A pinhole camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov: f32,
}

/// Why a camera is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("camera: {0}")]
pub struct CameraError(pub &'static str);

impl Default for Camera {
    fn default() -> Self {
        Camera {
            position: Vec3::new(0.0, 0.0, 4.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov: 45.0,
        }
    }
}

/// The camera's orthonormal frame, ready to make rays.
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame {
    pub position: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// `tan(fov / 2)`.
    pub tan_half: f32,
    pub width: u32,
    pub height: u32,
    /// Image-plane coordinates of pixel `(px, py)` are
    /// `((px − w/2)·scale, (h/2 − py)·scale)`: no division per ray, exactly 0
    /// at the centre and mirror-symmetric about it.
    half_w: f32,
    half_h: f32,
    scale: f32,
}

impl Camera {
    /// Checks the camera and builds its frame for an image of `width × height`.
    pub fn frame(&self, width: u32, height: u32) -> Result<CameraFrame, CameraError> {
        if !(self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite()) {
            return Err(CameraError("position, look_at and up must be finite"));
        }
        if !(self.fov > 0.0 && self.fov < 179.0) {
            return Err(CameraError("fov must be in (0, 179) degrees"));
        }
        if width == 0 || height == 0 {
            return Err(CameraError("image size must be at least 1x1"));
        }
        let view = self.look_at - self.position;
        if !view.is_finite() {
            return Err(CameraError(
                "look_at and position are too far apart (their difference overflows f32)",
            ));
        }
        let forward = unit_vector(view).ok_or(CameraError("look_at must differ from position"))?;
        let up = unit_vector(self.up).ok_or(CameraError("up must not be the zero vector"))?;
        let right = unit_vector(forward.cross(up))
            .ok_or(CameraError("up must not be parallel to the view direction"))?;
        let tan_half = (self.fov.to_radians() * 0.5).tan();
        let (w, h) = (width as f32, height as f32);
        Ok(CameraFrame {
            position: self.position,
            forward,
            right,
            up: right.cross(forward),
            tan_half,
            width,
            height,
            half_w: 0.5 * w,
            half_h: 0.5 * h,
            scale: 2.0 * tan_half / h,
        })
    }
}

impl CameraFrame {
    /// The half-pixel cone slope `tan(fov/2) / H` (techniques.md erratum E3).
    #[must_use]
    pub fn pixel_radius(&self) -> f32 {
        self.tan_half / self.height as f32
    }

    /// Image-plane coordinates `(s_x, s_y)` of the point `(px, py)`, in
    /// pixels: the ray through it has direction `forward + right·s_x + up·s_y`
    /// before normalization (so its point at depth `z` along `forward` is
    /// `position + z·(forward + right·s_x + up·s_y)`).
    #[must_use]
    pub fn plane_at(&self, px: f32, py: f32) -> (f32, f32) {
        (
            (px - self.half_w) * self.scale,
            (self.half_h - py) * self.scale,
        )
    }

    /// Unit direction through the point `(px, py)` of the image plane, in pixels
    /// (pixel centres are at `+0.5`).
    #[must_use]
    pub fn direction_at(&self, px: f32, py: f32) -> Vec3 {
        let sx = (px - self.half_w) * self.scale;
        let sy = (self.half_h - py) * self.scale;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }

    /// Unit direction of the primary ray of pixel `(x, y)`.
    #[must_use]
    pub fn pixel_direction(&self, x: u32, y: u32) -> Vec3 {
        self.direction_at(x as f32 + 0.5, y as f32 + 0.5)
    }

    /// All primary rays, row by row: `(origins, directions)`.
    #[must_use]
    pub fn rays(&self) -> (Vec<Vec3>, Vec<Vec3>) {
        let n = self.width as usize * self.height as usize;
        let origins = vec![self.position; n];
        let mut dirs = Vec::with_capacity(n);
        for y in 0..self.height {
            for x in 0..self.width {
                dirs.push(self.pixel_direction(x, y));
            }
        }
        (origins, dirs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(position: Vec3, look_at: Vec3) -> Camera {
        Camera {
            position,
            look_at,
            ..Camera::default()
        }
    }

    #[test]
    fn far_cameras_get_a_frame_and_bad_ones_the_right_reason() {
        // 1e38 away: the squared distance overflows, the direction does not.
        let frame = camera(Vec3::new(0.0, 0.0, 1e38), Vec3::ZERO)
            .frame(4, 4)
            .unwrap();
        assert_eq!(frame.forward, -Vec3::Z);
        let e = camera(Vec3::new(0.0, 0.0, 3e38), Vec3::new(0.0, 0.0, -3e38))
            .frame(4, 4)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "camera: look_at and position are too far apart (their difference overflows f32)"
        );
        let e = camera(Vec3::ONE, Vec3::ONE).frame(4, 4).unwrap_err();
        assert_eq!(e.to_string(), "camera: look_at must differ from position");
        let mut c = camera(Vec3::Z, Vec3::ZERO);
        c.up = Vec3::new(0.0, 1e38, 0.0);
        assert_eq!(c.frame(4, 4).unwrap().right, Vec3::X);
    }
}
