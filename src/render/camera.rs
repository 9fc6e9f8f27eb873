//! The fixed camera: a perspective pinhole on a sphere around the scene, aimed by two angles
//! and fitted to the points it must show.
//!
//! Conventions (world space, +Y up; with [`UpAxis::Z`] read them in the frame (X, Z, −Y)):
//! - the direction from the scene to the camera is
//!   `d = (sin az · cos el, sin el, cos az · cos el)`: azimuth 0, elevation 0 looks down −Z
//!   (the camera sits on +Z); positive azimuth moves the camera towards +X (counter-clockwise
//!   seen from above); positive elevation moves it up, so it looks down on the scene;
//! - image right is `r = (cos az, 0, −sin az)` and image up is `u = d × r`, which stays
//!   defined at elevation ±90° (there image up is ∓Z).
//!
//! Fitting: the target is the centre of the points' extent across the view, the distance is
//! the smallest that keeps every point inside the nominal field of view, and then the focal
//! length and a lens shift are tuned so the projected points are centred and fill the frame
//! up to the margin. The perspective strength is therefore that of the nominal field of view,
//! and the framing is tight whatever the view angles.

use super::{UpAxis, View};
use glam::DVec3;

/// A fitted pinhole camera producing screen coordinates in some pixel grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Camera {
    /// Camera position.
    eye: DVec3,
    /// Image right, image up and the direction from the scene towards the camera.
    right: DVec3,
    up: DVec3,
    back: DVec3,
    /// Focal length in pixels of the grid given to `fit`.
    focal_px: f64,
    /// Principal point (pixel coordinates of the optical axis).
    cx: f64,
    cy: f64,
    /// Smallest view depth of any fitted point (all of them are in front of the camera).
    pub(crate) near: f64,
}

/// A point projected to the screen: pixel coordinates (x right, y down) and view depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Projected {
    pub(crate) x: f64,
    pub(crate) y: f64,
    /// Distance from the camera plane along the view direction (> 0 in front).
    pub(crate) depth: f64,
}

impl Camera {
    /// Fits a camera for a `width × height` pixel grid to `points` (non-finite ones are
    /// ignored; with no finite point, a unit box at the origin is used).
    ///
    /// `fov_y_deg` is the nominal vertical field of view, `margin` the fraction of the half
    /// frame left empty on the tighter side.
    pub(crate) fn fit<'a>(
        points: impl Iterator<Item = &'a DVec3> + Clone,
        view: View,
        up_axis: UpAxis,
        fov_y_deg: f64,
        (width, height): (f64, f64),
        margin: f64,
    ) -> Camera {
        let (az, el) = (view.azimuth_deg.to_radians(), view.elevation_deg.to_radians());
        // The formulas are written for +Y up; for +Z up they hold in the frame (X, Z, -Y),
        // i.e. frame vector (x, y, z) is world (x, -z, y).
        let to_world = |v: DVec3| match up_axis {
            UpAxis::Y => v,
            UpAxis::Z => DVec3::new(v.x, -v.z, v.y),
        };
        let back = to_world(DVec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos()));
        let right = to_world(DVec3::new(az.cos(), 0.0, -az.sin()));
        let up = back.cross(right);

        let finite = points.filter(|p| p.is_finite());
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for p in finite.clone() {
            // Extent in camera axes: x = p·r, y = p·u, z = p·d.
            let c = DVec3::new(p.dot(right), p.dot(up), p.dot(back));
            lo = lo.min(c);
            hi = hi.max(c);
        }
        if !lo.is_finite() {
            lo = DVec3::splat(-0.5);
            hi = DVec3::splat(0.5);
        }
        let mid = (lo + hi) * 0.5;
        let target = right * mid.x + up * mid.y + back * mid.z;
        let radius = ((hi - lo) * 0.5).length();
        // A point-like scene (all points equal) still gets a camera of some size.
        let radius = if radius > 0.0 { radius } else { 1.0 };

        let tan_y = (fov_y_deg.to_radians() * 0.5).tan();
        let tan_x = tan_y * width / height;
        // Distance: every point inside the nominal frustum, and in front of the camera by at
        // least a small fraction of the scene size.
        let near_gap = radius * 0.05;
        let mut dist = (hi.z - mid.z) + near_gap;
        let mut count = 0usize;
        for p in finite.clone() {
            let q = *p - target;
            let (x, y, z) = (q.dot(right), q.dot(up), q.dot(back));
            dist = dist.max(x.abs() / tan_x + z).max(y.abs() / tan_y + z);
            count += 1;
        }
        if count == 0 {
            dist = radius / tan_y.min(tan_x) + radius;
        }
        let eye = target + back * dist;

        // Tight framing: project with unit focal length, then choose focal length and lens
        // shift so the projected extent is centred and fills the frame minus the margin.
        let (mut sx_lo, mut sx_hi, mut sy_lo, mut sy_hi) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        let mut near = f64::INFINITY;
        for p in finite {
            let q = *p - eye;
            let depth = -q.dot(back);
            let (sx, sy) = (q.dot(right) / depth, q.dot(up) / depth);
            sx_lo = sx_lo.min(sx);
            sx_hi = sx_hi.max(sx);
            sy_lo = sy_lo.min(sy);
            sy_hi = sy_hi.max(sy);
            near = near.min(depth);
        }
        let fill = 1.0 - margin;
        let half_x = (sx_hi - sx_lo) * 0.5;
        let half_y = (sy_hi - sy_lo) * 0.5;
        let fx = if half_x > 0.0 { width * 0.5 * fill / half_x } else { f64::INFINITY };
        let fy = if half_y > 0.0 { height * 0.5 * fill / half_y } else { f64::INFINITY };
        let mut focal_px = fx.min(fy);
        if !focal_px.is_finite() {
            // Degenerate extent (one point, or no point): fall back to the nominal FOV.
            focal_px = height * 0.5 / tan_y;
        }
        let (mx, my) = if count > 0 { ((sx_lo + sx_hi) * 0.5, (sy_lo + sy_hi) * 0.5) } else { (0.0, 0.0) };
        let near = if near.is_finite() { near } else { dist };
        Camera {
            eye,
            right,
            up,
            back,
            focal_px,
            cx: width * 0.5 - mx * focal_px,
            cy: height * 0.5 + my * focal_px,
            near,
        }
    }

    /// Projects a world point.
    #[inline]
    pub(crate) fn project(&self, p: DVec3) -> Projected {
        let q = p - self.eye;
        let depth = -q.dot(self.back);
        let inv = 1.0 / depth;
        Projected {
            x: self.cx + q.dot(self.right) * self.focal_px * inv,
            y: self.cy - q.dot(self.up) * self.focal_px * inv,
            depth,
        }
    }

    /// The same camera for a pixel grid `scale` times finer.
    pub(crate) fn scaled(&self, scale: f64) -> Camera {
        Camera { focal_px: self.focal_px * scale, cx: self.cx * scale, cy: self.cy * scale, ..*self }
    }

    /// World-space size of one pixel at view depth `depth`.
    #[inline]
    pub(crate) fn pixel_size_at(&self, depth: f64) -> f64 {
        depth / self.focal_px
    }

    /// Unit direction from `p` towards the camera.
    pub(crate) fn dir_to_eye(&self, p: DVec3) -> DVec3 {
        (self.eye - p).normalize_or_zero()
    }

    /// Image right, image up and the unit direction from the scene towards the camera.
    pub(crate) fn axes(&self) -> (DVec3, DVec3, DVec3) {
        (self.right, self.up, self.back)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_corners() -> Vec<DVec3> {
        (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect()
    }

    #[test]
    fn fitted_points_are_inside_the_frame_and_in_front() {
        let pts = cube_corners();
        for (az, el) in [(0.0, 0.0), (30.0, 20.0), (-135.0, 60.0), (90.0, 90.0), (10.0, -90.0)] {
            let cam = Camera::fit(
                pts.iter(),
                View { azimuth_deg: az, elevation_deg: el },
                UpAxis::Y,
                30.0,
                (200.0, 100.0),
                0.1,
            );
            for &p in &pts {
                let s = cam.project(p);
                assert!(s.depth >= cam.near && cam.near > 0.0, "view {az},{el}: depth {}", s.depth);
                assert!((0.0..=200.0).contains(&s.x) && (0.0..=100.0).contains(&s.y), "view {az},{el}: {s:?}");
            }
        }
    }

    #[test]
    fn axes_follow_the_documented_convention() {
        let pts = cube_corners();
        let cam = Camera::fit(
            pts.iter(),
            View { azimuth_deg: 0.0, elevation_deg: 0.0 },
            UpAxis::Y,
            30.0,
            (100.0, 100.0),
            0.1,
        );
        let (r, u, d) = cam.axes();
        assert!(r.abs_diff_eq(DVec3::X, 1e-12) && u.abs_diff_eq(DVec3::Y, 1e-12) && d.abs_diff_eq(DVec3::Z, 1e-12));
        let cam = Camera::fit(
            pts.iter(),
            View { azimuth_deg: 90.0, elevation_deg: 0.0 },
            UpAxis::Y,
            30.0,
            (100.0, 100.0),
            0.1,
        );
        let (r, _, d) = cam.axes();
        assert!(d.abs_diff_eq(DVec3::X, 1e-12) && r.abs_diff_eq(-DVec3::Z, 1e-12));
        let cam = Camera::fit(
            pts.iter(),
            View { azimuth_deg: 0.0, elevation_deg: 90.0 },
            UpAxis::Y,
            30.0,
            (100.0, 100.0),
            0.1,
        );
        let (_, u, d) = cam.axes();
        assert!(d.abs_diff_eq(DVec3::Y, 1e-12) && u.abs_diff_eq(-DVec3::Z, 1e-12));
        // +Z up: the front view looks along +Y from the -Y side, image up +Z; azimuth 90
        // puts the camera on +X.
        let cam = Camera::fit(pts.iter(), View::FRONT, UpAxis::Z, 30.0, (100.0, 100.0), 0.1);
        let (r, u, d) = cam.axes();
        assert!(r.abs_diff_eq(DVec3::X, 1e-12) && u.abs_diff_eq(DVec3::Z, 1e-12) && d.abs_diff_eq(-DVec3::Y, 1e-12));
        let cam = Camera::fit(
            pts.iter(),
            View { azimuth_deg: 90.0, elevation_deg: 0.0 },
            UpAxis::Z,
            30.0,
            (100.0, 100.0),
            0.1,
        );
        assert!(cam.axes().2.abs_diff_eq(DVec3::X, 1e-12));
    }

    #[test]
    fn no_finite_point_gives_a_usable_camera() {
        let pts = [DVec3::NAN, DVec3::INFINITY];
        let cam =
            Camera::fit(pts.iter(), View { azimuth_deg: 0.0, elevation_deg: 0.0 }, UpAxis::Y, 30.0, (64.0, 64.0), 0.1);
        let s = cam.project(DVec3::ZERO);
        assert!(s.depth > 0.0 && (s.x - 32.0).abs() < 1e-9 && (s.y - 32.0).abs() < 1e-9);
    }
}
