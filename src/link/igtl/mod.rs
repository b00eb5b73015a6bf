//! OpenIGTLink codec: message header, body layouts, encoder and a streaming
//! decoder with bounded memory.
//!
//! All numbers are big-endian. Every message is a 58-byte [`Header`]
//! followed by a body of `body_size` bytes whose CRC-64/ECMA-182 is in the
//! header. This module writes header version 1 and reads versions 1 and 2
//! (version 2 wraps the content in an extended header and metadata, see
//! [`split_body`]). Supported contents: TRANSFORM, POSITION, STRING, POINT,
//! STATUS and IMAGE ([`Content`]); other types are skipped.
//!
//! ```ignore
//! // `use` path depends on where this module lives; the same code runs as
//! // the unit test `tests::usage_example` below.
//! let msg = Message {
//!     device_name: "NeedleTipToReference".into(),
//!     timestamp: Timestamp::from_secs_f64(1_700_000_000.25),
//!     content: Content::Transform(Transform::IDENTITY),
//! };
//! let bytes = encode(&msg).unwrap();
//! let mut decoder = Decoder::new();
//! decoder.push(&bytes);
//! assert_eq!(decoder.next().unwrap(), Some(Decoded::Message(msg)));
//! assert_eq!(decoder.next().unwrap(), None);
//! ```
//!
//! Nothing here panics on network data: every read is checked.
//! The module refers to its parts only through `self::`/`super::` paths so
//! it can be moved anywhere in a crate.

#![forbid(unsafe_code)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic,
        clippy::unreachable,
        clippy::todo
    )
)]

mod body;
mod content;
mod crc64;
mod decoder;
mod encode;
mod errors;
mod header;
mod image;
mod point;
mod position;
mod status;
mod string;
mod timestamp;
mod transform;
mod wire;

pub use self::body::{
    BodyError, BodyParts, EXTENDED_HEADER_SIZE, ExtendedHeader, MetadataEntry, split_body,
};
pub use self::content::{Content, SUPPORTED_TYPES, is_supported_type};
pub use self::crc64::crc64;
pub use self::decoder::{DecodeStats, Decoded, Decoder, DropReason, FatalError, MalformedError};
pub use self::encode::{Message, encode, encode_content, encode_raw};
pub use self::errors::{ContentError, EncodeError};
pub use self::header::{Header, HeaderError, body_cap};
pub use self::image::{Coordinate, IMAGE_HEADER_SIZE, Image, ScalarType};
pub use self::point::PointElement;
pub use self::position::Position;
pub use self::status::Status;
pub use self::string::IgtlString;
pub use self::timestamp::Timestamp;
pub use self::transform::Transform;

/// Size of the message header in bytes.
pub const HEADER_SIZE: usize = 58;
/// Width of the type-name field in bytes.
pub const TYPE_NAME_SIZE: usize = 12;
/// Width of the device-name field in bytes.
pub const DEVICE_NAME_SIZE: usize = 20;
/// Standard OpenIGTLink TCP port.
pub const DEFAULT_PORT: u16 = 18944;
/// Body-size caps: 1 MiB for every type except IMAGE (64 MiB).
pub const MAX_BODY: u64 = 1 << 20;
/// Body-size cap for IMAGE messages (64 MiB).
pub const MAX_IMAGE_BODY: u64 = 64 << 20;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usage_example() {
        let msg = Message {
            device_name: "NeedleTipToReference".into(),
            timestamp: Timestamp::from_secs_f64(1_700_000_000.25),
            content: Content::Transform(Transform::IDENTITY),
        };
        let bytes = encode(&msg).unwrap();
        let mut decoder = Decoder::new();
        decoder.push(&bytes);
        assert_eq!(decoder.next().unwrap(), Some(Decoded::Message(msg)));
        assert_eq!(decoder.next().unwrap(), None);
    }

    #[test]
    fn constants() {
        assert_eq!(HEADER_SIZE, 58);
        assert_eq!(DEFAULT_PORT, 18944);
        assert_eq!(MAX_BODY, 1_048_576);
        assert_eq!(MAX_IMAGE_BODY, 67_108_864);
    }
}
