//! Why content bytes do not form a valid message ([`ContentError`]) and why a message cannot
//! be encoded ([`EncodeError`]): shared by every message type, the dispatch and the encoder.

use thiserror::Error;

use super::TYPE_NAME_SIZE;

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

/// Why a message cannot be encoded.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EncodeError {
    /// A text value is longer than its fixed-width field.
    #[error("{field} of {len} bytes exceeds its {max}-byte field")]
    FieldTooLong {
        /// Which field.
        field: &'static str,
        /// Length of the value in bytes.
        len: usize,
        /// Width of the field.
        max: usize,
    },
    /// A text value contains a NUL byte, which would cut it short on the wire.
    #[error("{field} contains a NUL byte (allowed: text without NUL)")]
    ContainsNul {
        /// Which field.
        field: &'static str,
    },
    /// A header name contains bytes other than printable ASCII.
    #[error("{field} {value:?} is not printable ASCII (allowed: bytes 0x20-0x7e)")]
    NotPrintableAscii {
        /// `type name` or `device name`.
        field: &'static str,
        /// The rejected value.
        value: String,
    },
    /// The type name is empty.
    #[error("type name is empty (allowed: 1-{TYPE_NAME_SIZE} printable ASCII characters)")]
    EmptyTypeName,
    /// STRING text longer than its 16-bit length field allows (`IgtlString::MAX_LEN`).
    #[error("STRING of {len} bytes exceeds the {max}-byte limit", max = u16::MAX)]
    StringTooLong {
        /// Length of the text in bytes.
        len: usize,
    },
    /// STRING declared US-ASCII but holding other characters.
    #[error("STRING declared US-ASCII (MIBenum 3) holds non-ASCII text (use MIBenum 106, UTF-8)")]
    NonAsciiString,
    /// An IMAGE whose header and voxels disagree (or hold a NaN).
    #[error(transparent)]
    Image(super::ContentError),
    /// A NaN or infinity in numeric content (the decoder would drop it).
    #[error("{type_name} holds a NaN or infinity (allowed: finite values only)")]
    NonFinite {
        /// Message type.
        type_name: &'static str,
    },
    /// The body exceeds the receiver-side cap for its type.
    #[error("body of {size} bytes for {type_name} exceeds the {cap}-byte cap")]
    BodyTooLarge {
        /// Message type.
        type_name: String,
        /// Body size.
        size: u64,
        /// Cap for the type (see [`body_cap`](super::body_cap)).
        cap: u64,
    },
}
