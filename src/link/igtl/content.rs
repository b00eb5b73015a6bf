//! The supported message contents and dispatch by type name.

use super::errors::ContentError;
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
