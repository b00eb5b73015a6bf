//! POSITION content: a position and an optional orientation quaternion.

use super::errors::ContentError;
use super::wire::{Reader, put_f32s};

/// Allowed POSITION content sizes, for error messages.
const ALLOWED: &str = "12, 24 or 28";

/// How far `ox² + oy² + oz²` may exceed 1 (float rounding) in the
/// 3-component form before the quaternion counts as malformed.
const NORM_TOLERANCE: f32 = 1e-5;

/// POSITION content (alias QTRANS): `x, y, z` in millimetres and an
/// orientation quaternion `(ox, oy, oz, w)`, all big-endian `f32`.
///
/// The OpenIGTLink C library accepts three content sizes:
/// 12 bytes (position only), 24 bytes (position + `ox, oy, oz`, with `w`
/// implied as `sqrt(1 - ox² - oy² - oz²)`) and 28 bytes (position + full
/// quaternion). Encoding writes 12 bytes without a quaternion, 28 with one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// `[x, y, z]` in millimetres.
    pub position: [f32; 3],
    /// `[ox, oy, oz, w]`, or `None` for the position-only form.
    pub quaternion: Option<[f32; 4]>,
}

impl Position {
    /// Content size without a quaternion.
    pub const SIZE_POSITION_ONLY: usize = 12;
    /// Content size with a 3-component quaternion (`w` implied).
    pub const SIZE_QUATERNION3: usize = 24;
    /// Content size with a full quaternion.
    pub const SIZE_FULL: usize = 28;

    /// Whether every value is finite (no NaN or infinity).
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(self.quaternion.iter().flatten())
            .all(|v| v.is_finite())
    }

    /// Decodes 12, 24 or 28 content bytes.
    pub(super) fn decode(content: &[u8]) -> Result<Self, ContentError> {
        let wrong_size = ContentError::WrongSize {
            type_name: "POSITION",
            size: content.len(),
            allowed: ALLOWED,
        };
        let mut r = Reader::new(content);
        let p = match content.len() {
            Self::SIZE_POSITION_ONLY => Position {
                position: r.f32s::<3>().ok_or(wrong_size)?,
                quaternion: None,
            },
            Self::SIZE_QUATERNION3 => {
                let [x, y, z, ox, oy, oz] = r.f32s::<6>().ok_or(wrong_size)?;
                let q = Position {
                    position: [x, y, z],
                    quaternion: Some([ox, oy, oz, 0.0]),
                };
                if !q.is_finite() {
                    return Err(ContentError::NonFinite {
                        type_name: "POSITION",
                    });
                }
                let norm_sq = ox * ox + oy * oy + oz * oz;
                if norm_sq > 1.0 + NORM_TOLERANCE {
                    return Err(ContentError::QuaternionNorm { norm_sq });
                }
                let w = (1.0 - norm_sq).max(0.0).sqrt();
                Position {
                    position: [x, y, z],
                    quaternion: Some([ox, oy, oz, w]),
                }
            }
            Self::SIZE_FULL => {
                let [x, y, z, ox, oy, oz, w] = r.f32s::<7>().ok_or(wrong_size)?;
                Position {
                    position: [x, y, z],
                    quaternion: Some([ox, oy, oz, w]),
                }
            }
            _ => return Err(wrong_size),
        };
        if !p.is_finite() {
            return Err(ContentError::NonFinite {
                type_name: "POSITION",
            });
        }
        Ok(p)
    }

    /// Appends 12 (no quaternion) or 28 content bytes.
    pub(super) fn encode(&self, out: &mut Vec<u8>) {
        put_f32s(out, &self.position);
        if let Some(q) = &self.quaternion {
            put_f32s(out, q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(values: &[f32]) -> Vec<u8> {
        let mut out = Vec::new();
        put_f32s(&mut out, values);
        out
    }

    #[test]
    fn three_sizes() {
        let p = Position::decode(&bytes(&[1.0, 2.0, 3.0])).unwrap();
        assert_eq!(
            p,
            Position {
                position: [1.0, 2.0, 3.0],
                quaternion: None
            }
        );

        let p = Position::decode(&bytes(&[1.0, 2.0, 3.0, 0.0, 0.6, 0.0])).unwrap();
        let q = p.quaternion.unwrap();
        assert_eq!(&q[..3], &[0.0, 0.6, 0.0]);
        assert!((q[3] - 0.8).abs() < 1e-6);

        let p = Position::decode(&bytes(&[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0])).unwrap();
        assert_eq!(p.quaternion, Some([0.0, 0.0, 0.0, 1.0]));
    }

    #[test]
    fn other_sizes_rejected() {
        for n in [0usize, 4, 11, 13, 16, 20, 27, 29, 32] {
            assert!(
                matches!(
                    Position::decode(&vec![0; n]),
                    Err(ContentError::WrongSize { .. })
                ),
                "size {n}"
            );
        }
    }

    #[test]
    fn bad_values_rejected() {
        assert!(matches!(
            Position::decode(&bytes(&[1.0, f32::INFINITY, 3.0])),
            Err(ContentError::NonFinite { .. })
        ));
        assert!(matches!(
            Position::decode(&bytes(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN])),
            Err(ContentError::NonFinite { .. })
        ));
        assert!(matches!(
            Position::decode(&bytes(&[0.0, 0.0, 0.0, 0.9, 0.9, 0.0])),
            Err(ContentError::QuaternionNorm { .. })
        ));
    }

    #[test]
    fn round_trip() {
        for p in [
            Position {
                position: [1.0, -2.0, 3.5],
                quaternion: None,
            },
            Position {
                position: [1.0, -2.0, 3.5],
                quaternion: Some([0.5, 0.5, 0.5, 0.5]),
            },
        ] {
            let mut out = Vec::new();
            p.encode(&mut out);
            assert_eq!(Position::decode(&out).unwrap(), p);
        }
    }
}
