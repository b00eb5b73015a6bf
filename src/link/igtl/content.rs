//! The supported message contents and dispatch by type name.

use thiserror::Error;

use super::image::Image;
use super::point::PointElement;
use super::position::Position;
use super::status::Status;
use super::string::IgtlString;
use super::transform::Transform;

/// Decoded content of a supported message type.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// `TRANSFORM`: affine transform.
    Transform(Transform),
    /// `POSITION`: position and optional orientation quaternion.
    Position(Position),
    /// `STRING`: text.
    String(IgtlString),
    /// `POINT`: list of points (possibly empty).
    Point(Vec<PointElement>),
    /// `STATUS`: device status.
    Status(Status),
    /// `IMAGE`: a 2D or 3D image with its voxel-to-world matrix.
    Image(Image),
}

/// Type names this codec decodes; every other type is skipped.
pub const SUPPORTED_TYPES: [&str; 6] = [
    "TRANSFORM",
    "POSITION",
    "STRING",
    "POINT",
    "STATUS",
    "IMAGE",
];

/// Whether `type_name` is one of [`SUPPORTED_TYPES`].
pub fn is_supported_type(type_name: &str) -> bool {
    SUPPORTED_TYPES.contains(&type_name)
}

impl Content {
    /// The OpenIGTLink type name written in the header for this content.
    pub fn type_name(&self) -> &'static str {
        match self {
            Content::Transform(_) => "TRANSFORM",
            Content::Position(_) => "POSITION",
            Content::String(_) => "STRING",
            Content::Point(_) => "POINT",
            Content::Status(_) => "STATUS",
            Content::Image(_) => "IMAGE",
        }
    }

    /// Decodes content bytes for `type_name`; `None` if the type is not
    /// supported.
    pub fn decode(type_name: &str, content: &[u8]) -> Option<Result<Content, ContentError>> {
        let decoded = match type_name {
            "TRANSFORM" => Transform::decode(content).map(Content::Transform),
            "POSITION" => Position::decode(content).map(Content::Position),
            "STRING" => IgtlString::decode(content).map(Content::String),
            "POINT" => PointElement::decode_list(content).map(Content::Point),
            "STATUS" => Status::decode(content).map(Content::Status),
            "IMAGE" => Image::decode(content).map(Content::Image),
            _ => return None,
        };
        Some(decoded)
    }
}

/// Why content bytes do not form a valid message of their type.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContentError {
    /// The content has a size the type does not allow.
    #[error("{type_name} content of {size} bytes (allowed: {allowed} bytes)")]
    WrongSize {
        /// Message type.
        type_name: &'static str,
        /// Content size found.
        size: usize,
        /// The sizes the type allows.
        allowed: &'static str,
    },
    /// A STRING's declared length runs past the end of the content.
    #[error("STRING declares {declared} bytes but only {available} follow its 4-byte header")]
    StringLength {
        /// Declared length.
        declared: usize,
        /// Bytes actually present after the header.
        available: usize,
    },
    /// A 3-component POSITION quaternion whose vector part is longer than 1.
    #[error("POSITION 3-component quaternion has ox²+oy²+oz² = {norm_sq} (allowed: at most 1)")]
    QuaternionNorm {
        /// `ox² + oy² + oz²`.
        norm_sq: f32,
    },
    /// An IMAGE header field out of its range.
    #[error("IMAGE {field} {value} (allowed: {allowed})")]
    ImageField {
        /// The field.
        field: &'static str,
        /// The value found.
        value: u64,
        /// What the field allows.
        allowed: &'static str,
    },
    /// An IMAGE that carries only part of itself (a subvolume).
    #[error(
        "IMAGE subvolume at {offset:?} of size {size:?} (allowed: the whole image, offset \
         [0, 0, 0] and size {image:?})"
    )]
    ImageSubvolume {
        /// Subvolume offset.
        offset: [u16; 3],
        /// Subvolume size.
        size: [u16; 3],
        /// Image size.
        image: [u16; 3],
    },
    /// IMAGE voxels that do not fill the declared size.
    #[error(
        "IMAGE holds {size} voxel bytes (allowed: exactly {expected} for its size, components \
         and scalar type)"
    )]
    ImageData {
        /// Voxel bytes found.
        size: usize,
        /// Voxel bytes the header implies.
        expected: usize,
    },
    /// A NaN or infinity in numeric content.
    #[error("{type_name} content holds a NaN or infinity (allowed: finite values only)")]
    NonFinite {
        /// Message type.
        type_name: &'static str,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatch() {
        assert!(Content::decode("NDARRAY", &[]).is_none());
        assert!(matches!(
            Content::decode("IMAGE", &[]),
            Some(Err(ContentError::WrongSize { .. }))
        ));
        assert!(Content::decode("transform", &[0; 48]).is_none());
        assert!(matches!(
            Content::decode("TRANSFORM", &[0; 48]),
            Some(Ok(Content::Transform(_)))
        ));
        assert!(
            matches!(Content::decode("POINT", &[]), Some(Ok(Content::Point(v))) if v.is_empty())
        );
        assert!(matches!(
            Content::decode("STATUS", &[0; 3]),
            Some(Err(ContentError::WrongSize { .. }))
        ));
        for t in SUPPORTED_TYPES {
            assert!(is_supported_type(t));
        }
        assert!(!is_supported_type("GET_STATUS"));
    }

    #[test]
    fn error_messages_name_the_range() {
        let e = ContentError::WrongSize {
            type_name: "TRANSFORM",
            size: 47,
            allowed: "exactly 48",
        };
        assert_eq!(
            e.to_string(),
            "TRANSFORM content of 47 bytes (allowed: exactly 48 bytes)"
        );
    }
}
