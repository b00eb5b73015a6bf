//! POINT content: a list of named points (fiducials).

use super::errors::ContentError;
use super::errors::EncodeError;
use super::wire::put_field;
use super::wire::{Reader, fixed_text, put_f32s};

/// One 136-byte POINT element: `char[64]` name, `char[32]` group,
/// `u8[4]` RGBA, `f32` x, y, z (mm), `f32` diameter (mm), `char[20]` owner.
/// Text fields are NUL-padded; on decode they are read as UTF-8 with
/// invalid sequences replaced.
#[derive(Debug, Clone, PartialEq)]
pub struct PointElement {
    /// Point name (at most 64 bytes).
    pub name: String,
    /// Group name, e.g. `Fiducial` (at most 32 bytes).
    pub group: String,
    /// Colour as red, green, blue, alpha.
    pub rgba: [u8; 4],
    /// `[x, y, z]` in millimetres.
    pub position: [f32; 3],
    /// Diameter in millimetres.
    pub diameter: f32,
    /// Device name of the owner image (at most 20 bytes).
    pub owner: String,
}

/// Field widths, for encode errors.
pub(super) const NAME_SIZE: usize = 64;
/// Width of the group field.
pub(super) const GROUP_SIZE: usize = 32;
/// Width of the owner field.
pub(super) const OWNER_SIZE: usize = 20;

impl PointElement {
    /// Size of one element in bytes.
    pub const SIZE: usize = 136;

    /// Whether position and diameter are finite (no NaN or infinity).
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite()) && self.diameter.is_finite()
    }

    /// Decodes a POINT content: any multiple of 136 bytes (zero elements
    /// allowed).
    pub(super) fn decode_list(content: &[u8]) -> Result<Vec<Self>, ContentError> {
        let wrong_size = ContentError::WrongSize {
            type_name: "POINT",
            size: content.len(),
            allowed: "a multiple of 136",
        };
        if !content.len().is_multiple_of(Self::SIZE) {
            return Err(wrong_size);
        }
        let mut elements = Vec::with_capacity(content.len() / Self::SIZE);
        for chunk in content.chunks_exact(Self::SIZE) {
            let e = Self::decode_one(chunk).ok_or(wrong_size.clone())?;
            if !e.is_finite() {
                return Err(ContentError::NonFinite { type_name: "POINT" });
            }
            elements.push(e);
        }
        Ok(elements)
    }

    /// Decodes one element from 136 bytes.
    fn decode_one(chunk: &[u8]) -> Option<Self> {
        let mut r = Reader::new(chunk);
        let name = fixed_text(r.take(NAME_SIZE)?);
        let group = fixed_text(r.take(GROUP_SIZE)?);
        let rgba = r.array::<4>()?;
        let position = r.f32s::<3>()?;
        let diameter = r.f32()?;
        let owner = fixed_text(r.take(OWNER_SIZE)?);
        Some(PointElement {
            name,
            group,
            rgba,
            position,
            diameter,
            owner,
        })
    }

    /// Appends the 136 element bytes, or names the field that does not fit.
    pub(super) fn encode(&self, out: &mut Vec<u8>) -> Result<(), EncodeError> {
        if !self.is_finite() {
            return Err(EncodeError::NonFinite { type_name: "POINT" });
        }
        put_field(out, &self.name, NAME_SIZE, "POINT name")?;
        put_field(out, &self.group, GROUP_SIZE, "POINT group")?;
        out.extend_from_slice(&self.rgba);
        put_f32s(out, &self.position);
        put_f32s(out, &[self.diameter]);
        put_field(out, &self.owner, OWNER_SIZE, "POINT owner")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(i: u8) -> PointElement {
        PointElement {
            name: format!("Target-{i}"),
            group: "Fiducial".into(),
            rgba: [255, i, 0, 128],
            position: [f32::from(i), -2.5, 100.25],
            diameter: 3.0,
            owner: "CT".into(),
        }
    }

    #[test]
    fn round_trip_list() {
        let list: Vec<_> = (0..3).map(sample).collect();
        let mut out = Vec::new();
        for e in &list {
            e.encode(&mut out).unwrap();
        }
        assert_eq!(out.len(), 3 * PointElement::SIZE);
        assert_eq!(PointElement::decode_list(&out).unwrap(), list);
        assert_eq!(PointElement::decode_list(&[]).unwrap(), vec![]);
    }

    #[test]
    fn layout_offsets() {
        let mut out = Vec::new();
        sample(7).encode(&mut out).unwrap();
        assert_eq!(&out[..8], b"Target-7");
        assert_eq!(&out[64..72], b"Fiducial");
        assert_eq!(&out[96..100], &[255, 7, 0, 128]);
        assert_eq!(&out[100..104], &7.0f32.to_be_bytes());
        assert_eq!(&out[112..116], &3.0f32.to_be_bytes());
        assert_eq!(&out[116..118], b"CT");
    }

    #[test]
    fn bad_input_rejected() {
        assert!(matches!(
            PointElement::decode_list(&[0; 135]),
            Err(ContentError::WrongSize { .. })
        ));
        let mut out = Vec::new();
        sample(1).encode(&mut out).unwrap();
        out[112..116].copy_from_slice(&f32::NAN.to_be_bytes());
        assert!(matches!(
            PointElement::decode_list(&out),
            Err(ContentError::NonFinite { .. })
        ));
        let mut e = sample(1);
        e.diameter = f32::INFINITY;
        assert!(matches!(
            e.encode(&mut Vec::new()),
            Err(EncodeError::NonFinite { .. })
        ));
        let mut e = sample(1);
        e.owner = "x".repeat(21);
        assert_eq!(
            e.encode(&mut Vec::new()),
            Err(EncodeError::FieldTooLong {
                field: "POINT owner",
                len: 21,
                max: OWNER_SIZE
            })
        );
    }
}
