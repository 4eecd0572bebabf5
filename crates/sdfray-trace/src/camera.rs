//! Cameras: primary rays through pixel centres, pixel (0, 0) top-left,
//! right-handed with y up by default. A perspective camera is a pinhole with
//! a vertical field of view in degrees; an orthographic one casts parallel
//! rays along the view direction from an image plane through its position,
//! a given number of world units tall.

use glam::Vec3;
use sdfray_shape::unit_vector;

/// A camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees (perspective cameras).
    pub fov: f32,
    pub projection: Projection,
}

/// How pixels map to rays.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Projection {
    /// A pinhole at the position; the field of view is `fov`.
    #[default]
    Perspective,
    /// Parallel rays along the view direction, starting on the plane through
    /// the position; the image is `height` world units tall.
    Orthographic { height: f32 },
}

impl Projection {
    /// The name used in scene files (`projection = "..."`) and Python.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Projection::Perspective => "perspective",
            Projection::Orthographic { .. } => "orthographic",
        }
    }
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
            projection: Projection::Perspective,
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
    /// `tan(fov / 2)`; for orthographic cameras, half the image's height in
    /// world units.
    pub tan_half: f32,
    /// Parallel rays from the image plane (an orthographic camera).
    pub orthographic: bool,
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
        let orthographic = match self.projection {
            Projection::Perspective => {
                if !(self.fov > 0.0 && self.fov < 179.0) {
                    return Err(CameraError("fov must be in (0, 179) degrees"));
                }
                false
            }
            Projection::Orthographic { height } => {
                if !(height.is_finite() && height > 0.0 && height <= 1e15) {
                    return Err(CameraError(
                        "the orthographic height must be a finite number > 0 (at most 1e15)",
                    ));
                }
                true
            }
        };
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
        let tan_half = match self.projection {
            Projection::Perspective => (self.fov.to_radians() * 0.5).tan(),
            Projection::Orthographic { height } => 0.5 * height,
        };
        let (w, h) = (width as f32, height as f32);
        Ok(CameraFrame {
            position: self.position,
            forward,
            right,
            up: right.cross(forward),
            tan_half,
            orthographic,
            width,
            height,
            half_w: 0.5 * w,
            half_h: 0.5 * h,
            scale: 2.0 * tan_half / h,
        })
    }
}

impl CameraFrame {
    /// The half-pixel cone slope `tan(fov/2) / H` (techniques.md erratum E3);
    /// 0 for orthographic cameras, whose pixels do not grow with distance.
    #[must_use]
    pub fn pixel_radius(&self) -> f32 {
        if self.orthographic {
            0.0
        } else {
            self.tan_half / self.height as f32
        }
    }

    /// The width of a pixel's footprint at distance `t`: `2·tan(fov/2)·t / H`,
    /// or the pixel's world size for orthographic cameras.
    #[must_use]
    pub fn pixel_footprint(&self, t: f32) -> f32 {
        if self.orthographic {
            self.scale
        } else {
            2.0 * self.pixel_radius() * t
        }
    }

    /// The primary ray through the point `(px, py)` of the image plane, in
    /// pixels: origin and unit direction.
    #[must_use]
    pub fn ray_at(&self, px: f32, py: f32) -> (Vec3, Vec3) {
        if self.orthographic {
            let (sx, sy) = self.plane_at(px, py);
            (self.position + self.right * sx + self.up * sy, self.forward)
        } else {
            (self.position, self.direction_at(px, py))
        }
    }

    /// The primary ray of pixel `(x, y)`: origin and unit direction.
    #[must_use]
    pub fn pixel_ray(&self, x: u32, y: u32) -> (Vec3, Vec3) {
        self.ray_at(x as f32 + 0.5, y as f32 + 0.5)
    }

    /// The point at depth `z` (along `forward`) of the ray through the
    /// image-plane coordinates `(s_x, s_y)` ([`plane_at`](Self::plane_at)).
    #[must_use]
    pub fn point_at_depth(&self, sx: f32, sy: f32, z: f32) -> Vec3 {
        if self.orthographic {
            self.position + self.right * sx + self.up * sy + self.forward * z
        } else {
            self.position + (self.forward + self.right * sx + self.up * sy) * z
        }
    }

    /// Image-plane coordinates `(s_x, s_y)` of the point `(px, py)`, in
    /// pixels: for a perspective camera the ray through it has direction
    /// `forward + right·s_x + up·s_y` before normalization; for an
    /// orthographic one it starts at `position + right·s_x + up·s_y`
    /// ([`point_at_depth`](Self::point_at_depth) covers both).
    #[must_use]
    pub fn plane_at(&self, px: f32, py: f32) -> (f32, f32) {
        (
            (px - self.half_w) * self.scale,
            (self.half_h - py) * self.scale,
        )
    }

    /// Unit direction (of a perspective camera) through the point `(px, py)` of the image plane, in pixels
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
        self.pixel_ray(x, y).1
    }

    /// All primary rays, row by row: `(origins, directions)`.
    #[must_use]
    pub fn rays(&self) -> (Vec<Vec3>, Vec<Vec3>) {
        let n = self.width as usize * self.height as usize;
        let mut origins = Vec::with_capacity(n);
        let mut dirs = Vec::with_capacity(n);
        for y in 0..self.height {
            for x in 0..self.width {
                let (o, d) = self.pixel_ray(x, y);
                origins.push(o);
                dirs.push(d);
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
