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
    /// The height of the whole image, of which this frame may be a window
    /// ([`CameraFrame::window`]): the pixel cone's slope depends on it.
    image_height: u32,
}

impl Camera {
    /// The `frames` cameras of a turntable: this one turned about its
    /// `look_at` point and its `up` axis by `degrees` in all, the first
    /// frame being this camera. A full turn (±360°) stops one step short of
    /// the start so that the frames loop; any other angle ends on it. The
    /// rotation is computed in f64 as `sdfray.distributed.orbit` computes it
    /// (Rodrigues' formula).
    #[must_use]
    pub fn turntable(&self, frames: u32, degrees: f32) -> Vec<Camera> {
        let f64s = |v: Vec3| [f64::from(v.x), f64::from(v.y), f64::from(v.z)];
        let (centre, pos, up) = (f64s(self.look_at), f64s(self.position), f64s(self.up));
        let norm = up.iter().map(|u| u * u).sum::<f64>().sqrt();
        let k = up.map(|u| if norm > 0.0 { u / norm } else { 0.0 });
        let arm = [pos[0] - centre[0], pos[1] - centre[1], pos[2] - centre[2]];
        let total = f64::from(degrees);
        let n = f64::from(frames);
        let step = if total.abs() == 360.0 {
            total / n
        } else if frames > 1 {
            total / (n - 1.0)
        } else {
            0.0
        };
        let cross = [
            k[1] * arm[2] - k[2] * arm[1],
            k[2] * arm[0] - k[0] * arm[2],
            k[0] * arm[1] - k[1] * arm[0],
        ];
        let along = k[0] * arm[0] + k[1] * arm[1] + k[2] * arm[2];
        (0..frames)
            .map(|i| {
                if i == 0 {
                    return *self;
                }
                let a = (step * f64::from(i)).to_radians();
                let (sin, cos) = a.sin_cos();
                let at = |j: usize| {
                    (centre[j] + (arm[j] * cos + cross[j] * sin + k[j] * along * (1.0 - cos)))
                        as f32
                };
                Camera {
                    position: Vec3::new(at(0), at(1), at(2)),
                    ..*self
                }
            })
            .collect()
    }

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
            image_height: height,
        })
    }
}

impl CameraFrame {
    /// The `width × height` pixels of this frame's image whose top-left one
    /// is `(x, y)`, as a frame of their own: its pixel `(0, 0)` casts the ray
    /// of pixel `(x, y)` here, bit for bit (every pixel coordinate the frame
    /// computes with is a multiple of ½ below 2²⁴, so the shifted centre is
    /// exact), and its pixel cone is that of the whole image. Rendering
    /// windows that cover an image gives the image's rays; tracers that work
    /// on tiles give the same results where the windows are aligned to their
    /// tiles (see `sdfray_render::Window`).
    ///
    /// # Errors
    /// When the window is empty or reaches past the image.
    pub fn window(
        &self,
        x: u32,
        y: u32,
        width: u32,
        height: u32,
    ) -> Result<CameraFrame, CameraError> {
        if width == 0 || height == 0 {
            return Err(CameraError("a window must be at least 1x1 pixels"));
        }
        if u64::from(x) + u64::from(width) > u64::from(self.width)
            || u64::from(y) + u64::from(height) > u64::from(self.height)
        {
            return Err(CameraError("a window must lie inside the image"));
        }
        Ok(CameraFrame {
            width,
            height,
            half_w: self.half_w - x as f32,
            half_h: self.half_h - y as f32,
            ..*self
        })
    }

    /// The half-pixel cone slope `tan(fov/2) / H` (techniques.md erratum E3),
    /// `H` the height of the whole image (not of a window of it); 0 for
    /// orthographic cameras, whose pixels do not grow with distance.
    #[inline]
    #[must_use]
    pub fn pixel_radius(&self) -> f32 {
        if self.orthographic {
            0.0
        } else {
            self.tan_half / self.image_height as f32
        }
    }

    /// The width of a pixel's footprint at distance `t`: `2·tan(fov/2)·t / H`,
    /// or the pixel's world size for orthographic cameras.
    #[inline]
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
    #[inline]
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
    #[inline]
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
    #[inline]
    #[must_use]
    pub fn plane_at(&self, px: f32, py: f32) -> (f32, f32) {
        (
            (px - self.half_w) * self.scale,
            (self.half_h - py) * self.scale,
        )
    }

    /// Unit direction (of a perspective camera) through the point `(px, py)` of the image plane, in pixels
    /// (pixel centres are at `+0.5`).
    #[inline]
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
    fn a_turntable_circles_the_look_at_point() {
        let cam = camera(Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 1.0, 0.0));
        let frames = cam.turntable(4, 360.0);
        assert_eq!(frames[0], cam);
        let expected = [(4.0, 0.0), (0.0, -4.0)];
        for (f, (x, z)) in frames[1..3].iter().zip(expected) {
            assert!((f.position - Vec3::new(x, 1.0, z)).length() < 1e-5, "{f:?}");
            assert_eq!(f.look_at, cam.look_at);
        }
        // Not a full turn: the last frame ends on the angle.
        let half = cam.turntable(3, 180.0);
        assert!((half[2].position - Vec3::new(0.0, 1.0, -4.0)).length() < 1e-5);
        assert_eq!(cam.turntable(1, 90.0), vec![cam]);
    }

    #[test]
    fn a_window_casts_the_rays_of_its_pixels_in_the_whole_image() {
        for projection in [
            Projection::Perspective,
            Projection::Orthographic { height: 3.0 },
        ] {
            let cam = Camera {
                projection,
                ..camera(Vec3::new(0.3, 1.0, 4.0), Vec3::new(0.1, -0.2, 0.0))
            };
            let whole = cam.frame(37, 23).unwrap();
            let part = whole.window(16, 8, 21, 15).unwrap();
            assert_eq!((part.width, part.height), (21, 15));
            assert_eq!(
                part.pixel_radius().to_bits(),
                whole.pixel_radius().to_bits()
            );
            for y in 0..15 {
                for x in 0..21 {
                    let (a, b) = (part.pixel_ray(x, y), whole.pixel_ray(x + 16, y + 8));
                    assert_eq!(
                        a.0.to_array().map(f32::to_bits),
                        b.0.to_array().map(f32::to_bits)
                    );
                    assert_eq!(
                        a.1.to_array().map(f32::to_bits),
                        b.1.to_array().map(f32::to_bits)
                    );
                }
            }
            assert!(whole.window(16, 8, 22, 15).is_err());
            assert!(whole.window(0, 0, 0, 1).is_err());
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
