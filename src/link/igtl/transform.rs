//! TRANSFORM content: a 3x4 affine transform.

use super::errors::ContentError;
use super::wire::{Reader, put_f32s};

/// TRANSFORM content: 12 big-endian `f32` in wire order
/// `R11 R21 R31 R12 R22 R32 R13 R23 R33 TX TY TZ` — the rotation part
/// column by column, then the translation in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The 12 values in wire order (see the type documentation).
    pub matrix: [f32; 12],
}

impl Transform {
    /// Size of TRANSFORM content in bytes.
    pub const CONTENT_SIZE: usize = 48;

    /// The identity transform.
    pub const IDENTITY: Transform = Transform {
        matrix: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    };

    /// Builds a transform from a column-major 3x3 rotation
    /// (`R11 R21 R31 R12 ...`) and a translation in millimetres.
    pub fn from_rotation_translation(rot_col_major: [f32; 9], t: [f32; 3]) -> Self {
        let [r11, r21, r31, r12, r22, r32, r13, r23, r33] = rot_col_major;
        let [tx, ty, tz] = t;
        Transform {
            matrix: [r11, r21, r31, r12, r22, r32, r13, r23, r33, tx, ty, tz],
        }
    }

    /// The 3x3 rotation part, column-major (`R11 R21 R31 R12 ...`).
    pub fn rotation_column_major(&self) -> [f32; 9] {
        let [r11, r21, r31, r12, r22, r32, r13, r23, r33, _, _, _] = self.matrix;
        [r11, r21, r31, r12, r22, r32, r13, r23, r33]
    }

    /// The translation `[TX, TY, TZ]` in millimetres.
    pub fn translation(&self) -> [f32; 3] {
        let [.., tx, ty, tz] = self.matrix;
        [tx, ty, tz]
    }

    /// The full homogeneous 4x4 matrix, row-major (`rows[r][c]`), with the
    /// last row `0 0 0 1`.
    pub fn to_rows(&self) -> [[f32; 4]; 4] {
        let [r11, r21, r31, r12, r22, r32, r13, r23, r33, tx, ty, tz] = self.matrix;
        [
            [r11, r12, r13, tx],
            [r21, r22, r23, ty],
            [r31, r32, r33, tz],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    /// Whether every value is finite (no NaN or infinity).
    pub fn is_finite(&self) -> bool {
        self.matrix.iter().all(|v| v.is_finite())
    }

    /// Decodes exactly 48 content bytes.
    pub(super) fn decode(content: &[u8]) -> Result<Self, ContentError> {
        if content.len() != Self::CONTENT_SIZE {
            return Err(ContentError::WrongSize {
                type_name: "TRANSFORM",
                size: content.len(),
                allowed: "exactly 48",
            });
        }
        let matrix = Reader::new(content)
            .f32s::<12>()
            .ok_or(ContentError::WrongSize {
                type_name: "TRANSFORM",
                size: content.len(),
                allowed: "exactly 48",
            })?;
        let t = Transform { matrix };
        if !t.is_finite() {
            return Err(ContentError::NonFinite {
                type_name: "TRANSFORM",
            });
        }
        Ok(t)
    }

    /// Appends the 48 content bytes.
    pub(super) fn encode(&self, out: &mut Vec<u8>) {
        put_f32s(out, &self.matrix);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers_agree() {
        let rot = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        let t = Transform::from_rotation_translation(rot, [10.0, 11.0, 12.0]);
        assert_eq!(t.rotation_column_major(), rot);
        assert_eq!(t.translation(), [10.0, 11.0, 12.0]);
        let rows = t.to_rows();
        assert_eq!(rows[0], [1.0, 4.0, 7.0, 10.0]);
        assert_eq!(rows[2], [3.0, 6.0, 9.0, 12.0]);
        assert_eq!(rows[3], [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn round_trip_and_sizes() {
        let t = Transform::from_rotation_translation(
            [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [1.5, -2.25, 300.0],
        );
        let mut out = Vec::new();
        t.encode(&mut out);
        assert_eq!(out.len(), 48);
        assert_eq!(&out[36..40], &1.5f32.to_be_bytes());
        assert_eq!(Transform::decode(&out).unwrap(), t);
        assert!(matches!(
            Transform::decode(&out[..47]),
            Err(ContentError::WrongSize { size: 47, .. })
        ));
        out.push(0);
        assert!(matches!(
            Transform::decode(&out),
            Err(ContentError::WrongSize { size: 49, .. })
        ));
    }

    #[test]
    fn non_finite_rejected() {
        let mut t = Transform::IDENTITY;
        t.matrix[10] = f32::NAN;
        let mut out = Vec::new();
        t.encode(&mut out);
        assert!(matches!(
            Transform::decode(&out),
            Err(ContentError::NonFinite { .. })
        ));
    }
}
