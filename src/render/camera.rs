//! An orbit camera in display space with view presets (side, top, along the needle).

use glam::{DVec3, Mat4, Quat, Vec2, Vec3};

use super::display::DisplaySpace;
use super::options::RenderOptions;
use crate::scene::SceneStatic;

/// The standard views.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ViewPreset {
    /// Side view of the y–z plane: depth to the right, deflection up (orthographic).
    Side,
    /// Top view of the x–z plane: depth to the right, lateral x up (orthographic).
    Top,
    /// From behind the entry point along the needle, slightly from above and aside (perspective).
    AlongNeedle,
}

/// An orbit camera. The orbit centre is kept in world mm so that changing the exaggeration
/// does not move it; angles in rad; `distance` in display units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Orbit centre, world mm.
    pub target: DVec3,
    /// Rotation about the vertical (y) axis, rad; 0 looks along +x (side view).
    pub yaw: f32,
    /// Elevation, rad, in [−π/2, π/2]; π/2 looks straight down (top view).
    pub pitch: f32,
    /// Distance from the eye to the orbit centre, display units.
    pub distance: f32,
    /// Vertical field of view, rad (for orthographic views it sets the visible height:
    /// 2·distance·tan(fov/2)).
    pub fov_y: f32,
    /// Orthographic instead of perspective projection.
    pub orthographic: bool,
    /// The exaggeration [`Camera::pan`] assumes to turn display offsets into world mm (set by
    /// the presets; keep it equal to `RenderOptions::exaggeration`).
    pub pan_exaggeration: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            target: DVec3::new(0.0, 0.0, 60.0),
            yaw: 0.0,
            pitch: 0.0,
            distance: 150.0,
            fov_y: 35f32.to_radians(),
            orthographic: true,
            pan_exaggeration: 10.0,
        }
    }
}

impl Camera {
    /// The camera of a preset view, framing the scene's block at the default 16:9 aspect.
    pub fn preset(preset: ViewPreset, scene: &SceneStatic) -> Camera {
        Self::preset_with(preset, scene, &RenderOptions::default())
    }

    /// The camera of a preset view for the given options' exaggeration.
    pub fn preset_with(preset: ViewPreset, scene: &SceneStatic, options: &RenderOptions) -> Camera {
        let ds = DisplaySpace::new(scene, options.effective_exaggeration());
        let fov_y = 35f32.to_radians();
        let tan = (fov_y * 0.5).tan();
        let mid = DVec3::new(0.0, 0.0, ds.depth as f64 * 0.5);
        match preset {
            ViewPreset::Side | ViewPreset::Top => {
                // Visible half height so that the block fits at 16:9 with a margin.
                let half_h = (ds.half).max(ds.depth * 0.5 / 1.7) * 1.15;
                Camera {
                    target: mid,
                    yaw: 0.0,
                    pitch: if preset == ViewPreset::Top {
                        std::f32::consts::FRAC_PI_2
                    } else {
                        0.0
                    },
                    distance: half_h / tan,
                    fov_y,
                    orthographic: true,
                    pan_exaggeration: options.effective_exaggeration(),
                }
            }
            ViewPreset::AlongNeedle => Camera {
                target: mid,
                yaw: -65f32.to_radians(),
                pitch: 22f32.to_radians(),
                distance: ds.depth * 1.25,
                fov_y,
                orthographic: false,
                pan_exaggeration: options.effective_exaggeration(),
            },
        }
    }

    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw) * Quat::from_rotation_z(-self.pitch)
    }

    /// Unit vector from the orbit centre to the eye (display space).
    pub fn back(&self) -> Vec3 {
        self.rotation() * Vec3::NEG_X
    }

    /// Screen-up unit vector (display space).
    pub fn up(&self) -> Vec3 {
        self.rotation() * Vec3::Y
    }

    /// Screen-right unit vector (display space).
    pub fn right(&self) -> Vec3 {
        self.rotation() * Vec3::Z
    }

    /// Orbit by `d_yaw` and `d_pitch` rad; pitch stays within ±π/2.
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        if d_yaw.is_finite() {
            self.yaw = (self.yaw + d_yaw).rem_euclid(std::f32::consts::TAU);
        }
        if d_pitch.is_finite() {
            let lim = std::f32::consts::FRAC_PI_2;
            self.pitch = (self.pitch + d_pitch).clamp(-lim, lim);
        }
    }

    /// Pan by `dx`, `dy` in units of the visible height (a mouse drag of `p` pixels in a view
    /// `h` pixels high is `p / h`); positive dx drags the scene right, dy up.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let e = if self.pan_exaggeration.is_finite() {
            self.pan_exaggeration.clamp(0.1, 1000.0)
        } else {
            10.0
        } as f64;
        let h = 2.0 * self.distance * (self.fov_y * 0.5).tan();
        let d = (self.right() * -dx + self.up() * -dy) * h;
        self.target += DVec3::new(d.x as f64 / e, d.y as f64 / e, d.z as f64);
    }

    /// Zoom by `factor` (> 1 zooms in); the distance stays within 0.5–20 000 units.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(0.5, 20_000.0);
        }
    }

    /// Eye position, display space.
    pub fn eye(&self, options: &RenderOptions) -> Vec3 {
        self.display_target(options) + self.back() * self.distance
    }

    fn display_target(&self, options: &RenderOptions) -> Vec3 {
        let e = options.effective_exaggeration() as f64;
        (self.target * DVec3::new(e, e, 1.0)).as_vec3()
    }

    /// Display space → clip space (what the shaders use).
    pub fn display_view_proj(&self, aspect: f32, options: &RenderOptions) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let target = self.display_target(options);
        let eye = target + self.back() * self.distance;
        let view = Mat4::look_at_rh(eye, target, self.up());
        // Near/far from the scene size: the block is at most a few hundred units.
        let reach = self.distance + 2000.0;
        let proj = if self.orthographic {
            let h = self.distance * (self.fov_y * 0.5).tan();
            Mat4::orthographic_rh(-h * aspect, h * aspect, -h, h, 0.0, reach + self.distance)
        } else {
            let near = (self.distance * 0.01).max(0.05);
            Mat4::perspective_rh(self.fov_y, aspect, near, reach)
        };
        proj * view
    }

    /// World mm → clip space, including the exaggeration.
    pub fn view_proj(&self, aspect: f32, options: &RenderOptions) -> Mat4 {
        let e = options.effective_exaggeration();
        self.display_view_proj(aspect, options) * Mat4::from_scale(Vec3::new(e, e, 1.0))
    }

    /// How far a world point at `world_mm` moves (mm) when it is dragged by `delta_px` (x
    /// right, y down) in an image `height_px` high, within the plane through it parallel to
    /// the screen: the inverse of [`project`](Self::project) for a drag. Zero for a zero
    /// height or a point behind a perspective eye.
    pub fn drag_to_world(
        &self,
        world_mm: DVec3,
        delta_px: Vec2,
        height_px: f32,
        options: &RenderOptions,
    ) -> DVec3 {
        if !(height_px > 0.0 && delta_px.is_finite()) {
            return DVec3::ZERO;
        }
        let e = options.effective_exaggeration() as f64;
        let scale = DVec3::new(e, e, 1.0);
        let half_tan = (self.fov_y * 0.5).tan();
        let visible = if self.orthographic {
            2.0 * self.distance * half_tan
        } else {
            let p = (world_mm * scale).as_vec3();
            let ahead = (p - self.eye(options)).dot(-self.back());
            if ahead <= 0.0 {
                return DVec3::ZERO;
            }
            2.0 * ahead * half_tan
        };
        let per_px = visible / height_px;
        let d = (self.right() * delta_px.x - self.up() * delta_px.y) * per_px;
        d.as_dvec3() / scale
    }

    /// Pixel coordinates (x right, y down, origin top-left) of a world point in an image of
    /// `size` px; `None` behind the camera, outside the view volume or for a zero size.
    pub fn project(
        &self,
        world_mm: DVec3,
        size: [u32; 2],
        options: &RenderOptions,
    ) -> Option<Vec2> {
        if size[0] == 0 || size[1] == 0 {
            return None;
        }
        let vp = self.view_proj(size[0] as f32 / size[1] as f32, options);
        let c = vp * world_mm.as_vec3().extend(1.0);
        if c.w <= 1e-6 {
            return None;
        }
        let ndc = c.truncate() / c.w;
        if !(-1.0..=1.0).contains(&ndc.z) {
            return None;
        }
        Some(Vec2::new(
            (ndc.x * 0.5 + 0.5) * size[0] as f32,
            (0.5 - ndc.y * 0.5) * size[1] as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drag_moves_the_point_under_the_cursor_by_the_drag() {
        let scene = SceneStatic::from_scenario(
            &crate::scenario::load("avoid-obstacles")
                .expect("bundled")
                .scenario,
        );
        let options = RenderOptions::default();
        let size = [1200, 700];
        let p = DVec3::new(0.0, 1.4, 55.0);
        let delta = Vec2::new(37.0, -21.0);
        for preset in [ViewPreset::Side, ViewPreset::Top, ViewPreset::AlongNeedle] {
            let mut cam = Camera::preset_with(preset, &scene, &options);
            cam.orbit(0.3, 0.2);
            let at = cam.project(p, size, &options).expect("in view");
            let moved = p + cam.drag_to_world(p, delta, size[1] as f32, &options);
            let now = cam.project(moved, size, &options).expect("in view");
            assert!(
                (now - at - delta).length() < 0.05,
                "{preset:?}: {at} -> {now}, wanted {delta}"
            );
        }
        let side = Camera::preset_with(ViewPreset::Side, &scene, &options);
        let d = side.drag_to_world(p, delta, size[1] as f32, &options);
        assert!(
            d.x.abs() < 1e-9,
            "a side-view drag stays in the y–z plane: {d}"
        );
    }
}
