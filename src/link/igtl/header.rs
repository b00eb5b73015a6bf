//! The fixed 58-byte OpenIGTLink message header.

use thiserror::Error;

use super::timestamp::Timestamp;
use super::wire::Reader;
use super::{DEVICE_NAME_SIZE, HEADER_SIZE, MAX_BODY, MAX_IMAGE_BODY, TYPE_NAME_SIZE};

/// A parsed message header. All integers are big-endian on the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Header version: 1 (plain body) or 2 (body with extended header and
    /// metadata, OpenIGTLink protocol 3).
    pub version: u16,
    /// Message type, e.g. `TRANSFORM` (at most 12 printable ASCII bytes).
    pub type_name: String,
    /// Device name (at most 20 printable ASCII bytes).
    pub device_name: String,
    /// Time the data was generated; zero if unused.
    pub timestamp: Timestamp,
    /// Number of body bytes following the header.
    pub body_size: u64,
    /// CRC-64/ECMA-182 of the whole body.
    pub crc: u64,
}

/// Why 58 header bytes are not a usable header. Any of these means the byte
/// stream cannot be resynchronised.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum HeaderError {
    /// Fewer than [`HEADER_SIZE`] bytes were given to [`Header::parse_slice`].
    #[error("header needs {HEADER_SIZE} bytes, got {len}")]
    TooShort {
        /// Number of bytes given.
        len: usize,
    },
    /// The version field is neither 1 nor 2.
    #[error("unsupported header version {version} (allowed: 1 or 2)")]
    UnsupportedVersion {
        /// The version found.
        version: u16,
    },
    /// A name field holds a byte that is neither printable ASCII nor NUL.
    #[error(
        "{field} field has byte 0x{byte:02x} at offset {offset} \
         (allowed: printable ASCII 0x20-0x7e, then NUL padding)"
    )]
    BadNameByte {
        /// `type name` or `device name`.
        field: &'static str,
        /// Offset of the byte within the field.
        offset: usize,
        /// The offending byte.
        byte: u8,
    },
    /// A name field has a non-NUL byte after its first NUL.
    #[error(
        "{field} field has byte 0x{byte:02x} at offset {offset} after its NUL terminator \
         (allowed: only NUL padding after the name)"
    )]
    DataAfterNul {
        /// `type name` or `device name`.
        field: &'static str,
        /// Offset of the byte within the field.
        offset: usize,
        /// The offending byte.
        byte: u8,
    },
    /// The type name is empty (all NUL).
    #[error("type name is empty (allowed: 1-{TYPE_NAME_SIZE} printable ASCII characters)")]
    EmptyTypeName,
}

impl Header {
    /// Parses and validates a header: the version must be 1 or 2 and both
    /// name fields printable ASCII followed only by NUL padding; the type
    /// name must not be empty. The body size is not checked here (see
    /// [`body_cap`]).
    pub fn parse(bytes: &[u8; HEADER_SIZE]) -> Result<Header, HeaderError> {
        Self::parse_slice(bytes)
    }

    /// Like [`Header::parse`], for the first [`HEADER_SIZE`] bytes of a
    /// slice (extra bytes are ignored).
    pub fn parse_slice(bytes: &[u8]) -> Result<Header, HeaderError> {
        let too_short = HeaderError::TooShort { len: bytes.len() };
        let mut r = Reader::new(bytes);
        let version = r.u16().ok_or(too_short.clone())?;
        let type_field = r.array::<TYPE_NAME_SIZE>().ok_or(too_short.clone())?;
        let device_field = r.array::<DEVICE_NAME_SIZE>().ok_or(too_short.clone())?;
        let timestamp = r.u64().ok_or(too_short.clone())?;
        let body_size = r.u64().ok_or(too_short.clone())?;
        let crc = r.u64().ok_or(too_short)?;

        if version != 1 && version != 2 {
            return Err(HeaderError::UnsupportedVersion { version });
        }
        let type_name = name_field(&type_field, "type name")?;
        if type_name.is_empty() {
            return Err(HeaderError::EmptyTypeName);
        }
        let device_name = name_field(&device_field, "device name")?;
        Ok(Header {
            version,
            type_name,
            device_name,
            timestamp: Timestamp(timestamp),
            body_size,
            crc,
        })
    }

    /// Appends the 58 wire bytes of this header. Names are NUL-padded; a
    /// name longer than its field is cut to the field width (use
    /// [`encode`](super::encode) / [`encode_raw`](super::encode_raw), which
    /// reject such names instead).
    pub fn write(&self, out: &mut Vec<u8>) {
        out.reserve(HEADER_SIZE);
        out.extend_from_slice(&self.version.to_be_bytes());
        put_truncated(out, &self.type_name, TYPE_NAME_SIZE);
        put_truncated(out, &self.device_name, DEVICE_NAME_SIZE);
        out.extend_from_slice(&self.timestamp.0.to_be_bytes());
        out.extend_from_slice(&self.body_size.to_be_bytes());
        out.extend_from_slice(&self.crc.to_be_bytes());
    }

    /// The largest body this message type may have (see [`body_cap`]).
    pub fn body_cap(&self) -> u64 {
        body_cap(&self.type_name)
    }
}

/// Body-size cap for a message type: [`MAX_IMAGE_BODY`] for `IMAGE`,
/// [`MAX_BODY`] for every other type.
pub fn body_cap(type_name: &str) -> u64 {
    if type_name == "IMAGE" {
        MAX_IMAGE_BODY
    } else {
        MAX_BODY
    }
}

/// Whether `byte` may appear in a header name before the NUL padding.
pub(super) fn is_name_byte(byte: u8) -> bool {
    (0x20..=0x7e).contains(&byte)
}

/// Validates a NUL-padded header name field and returns the name.
fn name_field(field: &[u8], name: &'static str) -> Result<String, HeaderError> {
    let mut text = String::with_capacity(field.len());
    let mut seen_nul = false;
    for (offset, &byte) in field.iter().enumerate() {
        if byte == 0 {
            seen_nul = true;
        } else if seen_nul {
            return Err(HeaderError::DataAfterNul {
                field: name,
                offset,
                byte,
            });
        } else if is_name_byte(byte) {
            text.push(char::from(byte));
        } else {
            return Err(HeaderError::BadNameByte {
                field: name,
                offset,
                byte,
            });
        }
    }
    Ok(text)
}

/// Appends `text` cut or NUL-padded to exactly `width` bytes.
fn put_truncated(out: &mut Vec<u8>, text: &str, width: usize) {
    let bytes = text.as_bytes();
    let used = bytes.get(..width).unwrap_or(bytes);
    out.extend_from_slice(used);
    out.resize(out.len() + (width - used.len()), 0);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Header {
        Header {
            version: 1,
            type_name: "TRANSFORM".into(),
            device_name: "NeedleTipToReference".into(),
            timestamp: Timestamp::new(1_700_000_000, 0x4000_0000),
            body_size: 48,
            crc: 0x0123_4567_89AB_CDEF,
        }
    }

    /// Golden bytes written out field by field from the specification.
    fn golden() -> Vec<u8> {
        let mut g = vec![0x00, 0x01];
        g.extend_from_slice(b"TRANSFORM\0\0\0");
        g.extend_from_slice(b"NeedleTipToReference");
        g.extend_from_slice(&[0x65, 0x53, 0xF1, 0x00, 0x40, 0x00, 0x00, 0x00]);
        g.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 48]);
        g.extend_from_slice(&[0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF]);
        g
    }

    #[test]
    fn write_matches_golden_bytes() {
        let mut out = Vec::new();
        sample().write(&mut out);
        assert_eq!(out.len(), HEADER_SIZE);
        assert_eq!(out, golden());
    }

    #[test]
    fn parse_golden_bytes() {
        let bytes: [u8; HEADER_SIZE] = golden().try_into().unwrap();
        assert_eq!(Header::parse(&bytes).unwrap(), sample());
    }

    #[test]
    fn parse_slice_too_short() {
        assert_eq!(
            Header::parse_slice(&golden()[..57]),
            Err(HeaderError::TooShort { len: 57 })
        );
    }

    #[test]
    fn rejects_bad_version() {
        let mut g = golden();
        g[1] = 3;
        let err = Header::parse_slice(&g).unwrap_err();
        assert_eq!(err, HeaderError::UnsupportedVersion { version: 3 });
        assert_eq!(
            err.to_string(),
            "unsupported header version 3 (allowed: 1 or 2)"
        );
        g[1] = 2;
        assert_eq!(Header::parse_slice(&g).unwrap().version, 2);
    }

    #[test]
    fn rejects_garbled_names() {
        let mut g = golden();
        g[2 + 3] = 0x07;
        assert!(matches!(
            Header::parse_slice(&g),
            Err(HeaderError::BadNameByte {
                field: "type name",
                offset: 3,
                byte: 7
            })
        ));
        let mut g = golden();
        g[2 + 11] = b'X';
        assert!(matches!(
            Header::parse_slice(&g),
            Err(HeaderError::DataAfterNul {
                field: "type name",
                offset: 11,
                ..
            })
        ));
        let mut g = golden();
        g[14 + 5] = 0xC3;
        assert!(matches!(
            Header::parse_slice(&g),
            Err(HeaderError::BadNameByte {
                field: "device name",
                offset: 5,
                byte: 0xC3
            })
        ));
        let mut g = golden();
        g[2..14].fill(0);
        assert_eq!(Header::parse_slice(&g), Err(HeaderError::EmptyTypeName));
    }

    #[test]
    fn empty_device_name_is_fine() {
        let mut g = golden();
        g[14..34].fill(0);
        assert_eq!(Header::parse_slice(&g).unwrap().device_name, "");
    }

    #[test]
    fn caps() {
        assert_eq!(body_cap("IMAGE"), MAX_IMAGE_BODY);
        assert_eq!(body_cap("TRANSFORM"), MAX_BODY);
        assert_eq!(body_cap("GET_IMAGE"), MAX_BODY);
    }

    #[test]
    fn write_truncates_long_names() {
        let mut h = sample();
        h.type_name = "ABCDEFGHIJKLMNOP".into();
        let mut out = Vec::new();
        h.write(&mut out);
        assert_eq!(out.len(), HEADER_SIZE);
        assert_eq!(&out[2..14], b"ABCDEFGHIJKL");
    }
}
