//! The frames of the link: the rigid map from the tracker's reference frame to the insertion
//! frame (`link.reference_to_insertion`), for points and directions both ways. Units: mm.

use glam::DVec3;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::scenario::rigid_problem;

/// The rigid map from the tracker's reference frame to the insertion frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    reference_to_insertion: Isometry3<f64>,
}

impl Frames {
    /// From a row-major 4×4 rigid transform (refused unless rigid, see
    /// [`rigid_problem`]).
    pub fn from_row_major(m: &[f64; 16]) -> Result<Self, String> {
        rigid_problem(m)?;
        let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        Ok(Self {
            reference_to_insertion: Isometry3::from_parts(
                Translation3::new(m[3], m[7], m[11]),
                rotation,
            ),
        })
    }

    /// A point of the reference frame in the insertion frame, mm.
    pub fn to_insertion(&self, p: DVec3) -> DVec3 {
        let q = self.reference_to_insertion * Point3::new(p.x, p.y, p.z);
        DVec3::new(q.x, q.y, q.z)
    }

    /// A direction of the reference frame in the insertion frame.
    pub fn direction_to_insertion(&self, d: DVec3) -> DVec3 {
        let q = self.reference_to_insertion * Vector3::new(d.x, d.y, d.z);
        DVec3::new(q.x, q.y, q.z)
    }

    /// A point of the insertion frame in the reference frame, mm.
    pub fn to_reference(&self, p: DVec3) -> DVec3 {
        let q = self.reference_to_insertion.inverse() * Point3::new(p.x, p.y, p.z);
        DVec3::new(q.x, q.y, q.z)
    }

    /// The rotation part applied to a direction of the insertion frame, back in the reference frame.
    pub fn direction_to_reference(&self, d: DVec3) -> DVec3 {
        let q = self.reference_to_insertion.inverse() * Vector3::new(d.x, d.y, d.z);
        DVec3::new(q.x, q.y, q.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::IDENTITY_4X4;

    #[test]
    fn frames_map_points_and_directions_and_back() {
        // Reference → insertion: rotate 90° about x, then shift 10 mm along z.
        let m = [
            1.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, -1.0, 0.0, //
            0.0, 1.0, 0.0, 10.0, //
            0.0, 0.0, 0.0, 1.0,
        ];
        let f = Frames::from_row_major(&m).unwrap();
        let p = f.to_insertion(DVec3::new(1.0, 2.0, 3.0));
        assert!((p - DVec3::new(1.0, -3.0, 12.0)).length() < 1e-12, "{p}");
        assert!((f.to_reference(p) - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
        let d = f.direction_to_insertion(DVec3::Z);
        assert!((d - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12);
        let id = Frames::from_row_major(&IDENTITY_4X4).unwrap();
        assert_eq!(id.to_insertion(DVec3::ONE), DVec3::ONE);
    }

    #[test]
    fn a_non_rigid_matrix_is_refused() {
        let mut m = IDENTITY_4X4;
        m[0] = 2.0;
        assert!(Frames::from_row_major(&m).unwrap_err().contains("rotation"));
    }
}
