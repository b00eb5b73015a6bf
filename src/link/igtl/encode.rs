//! Messages and their encoding to wire bytes (header version 1).

use super::content::Content;
use super::crc64::crc64;
use super::errors::EncodeError;
use super::header::{Header, body_cap, is_name_byte};
use super::string::IgtlString;
use super::timestamp::Timestamp;
use super::{DEVICE_NAME_SIZE, HEADER_SIZE, TYPE_NAME_SIZE};

/// A decoded (or to-be-encoded) message of a supported type.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// Device name (at most 20 printable ASCII bytes).
    pub device_name: String,
    /// Time the data was generated; zero if unused.
    pub timestamp: Timestamp,
    /// The content; its variant decides the type name.
    pub content: Content,
}

/// Encodes a message as a version-1 header plus body, with the body CRC.
pub fn encode(msg: &Message) -> Result<Vec<u8>, EncodeError> {
    let body = encode_content(&msg.content)?;
    encode_raw(
        msg.content.type_name(),
        &msg.device_name,
        msg.timestamp,
        &body,
    )
}

/// Encodes the content bytes (the version-1 body) of `content`.
pub fn encode_content(content: &Content) -> Result<Vec<u8>, EncodeError> {
    let mut body = Vec::new();
    match content {
        Content::Transform(t) => {
            if !t.is_finite() {
                return Err(EncodeError::NonFinite {
                    type_name: "TRANSFORM",
                });
            }
            t.encode(&mut body);
        }
        Content::Position(p) => {
            if !p.is_finite() {
                return Err(EncodeError::NonFinite {
                    type_name: "POSITION",
                });
            }
            p.encode(&mut body);
        }
        Content::String(s) => {
            if s.text.len() > IgtlString::MAX_LEN {
                return Err(EncodeError::StringTooLong { len: s.text.len() });
            }
            if s.encoding == IgtlString::US_ASCII && !s.text.is_ascii() {
                return Err(EncodeError::NonAsciiString);
            }
            body.reserve(s.content_len());
            s.encode(&mut body);
        }
        Content::Point(points) => {
            body.reserve(points.len().saturating_mul(super::PointElement::SIZE));
            for p in points {
                p.encode(&mut body)?;
            }
        }
        Content::Status(s) => s.encode(&mut body)?,
        Content::Image(image) => {
            image.check().map_err(EncodeError::Image)?;
            image.encode(&mut body);
        }
    }
    Ok(body)
}

/// Frames an arbitrary body (e.g. for `GET_*` queries or types this codec
/// does not model) with a version-1 header and CRC. The type name must be
/// 1-12 printable ASCII bytes, the device name 0-20, and the body within
/// [`body_cap`] for the type.
pub fn encode_raw(
    type_name: &str,
    device_name: &str,
    timestamp: Timestamp,
    body: &[u8],
) -> Result<Vec<u8>, EncodeError> {
    check_header_name(type_name, TYPE_NAME_SIZE, "type name")?;
    if type_name.is_empty() {
        return Err(EncodeError::EmptyTypeName);
    }
    check_header_name(device_name, DEVICE_NAME_SIZE, "device name")?;
    let size = body.len() as u64;
    let cap = body_cap(type_name);
    if size > cap {
        return Err(EncodeError::BodyTooLarge {
            type_name: type_name.to_owned(),
            size,
            cap,
        });
    }
    let header = Header {
        version: 1,
        type_name: type_name.to_owned(),
        device_name: device_name.to_owned(),
        timestamp,
        body_size: size,
        crc: crc64(body),
    };
    let mut out = Vec::with_capacity(HEADER_SIZE + body.len());
    header.write(&mut out);
    out.extend_from_slice(body);
    Ok(out)
}

/// Checks a header name: printable ASCII, at most `max` bytes.
fn check_header_name(value: &str, max: usize, field: &'static str) -> Result<(), EncodeError> {
    if value.len() > max {
        return Err(EncodeError::FieldTooLong {
            field,
            len: value.len(),
            max,
        });
    }
    if !value.bytes().all(is_name_byte) {
        return Err(EncodeError::NotPrintableAscii {
            field,
            value: value.to_owned(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{PointElement, Position, Status, Transform};
    use super::*;

    fn msg(content: Content) -> Message {
        Message {
            device_name: "Dev".into(),
            timestamp: Timestamp::new(1, 2),
            content,
        }
    }

    #[test]
    fn header_fields_and_crc() {
        let bytes = encode(&msg(Content::Transform(Transform::IDENTITY))).unwrap();
        assert_eq!(bytes.len(), HEADER_SIZE + 48);
        let h = Header::parse_slice(&bytes).unwrap();
        assert_eq!(h.version, 1);
        assert_eq!(h.type_name, "TRANSFORM");
        assert_eq!(h.device_name, "Dev");
        assert_eq!(h.timestamp, Timestamp::new(1, 2));
        assert_eq!(h.body_size, 48);
        assert_eq!(h.crc, crc64(&bytes[HEADER_SIZE..]));
    }

    #[test]
    fn name_errors() {
        let mut m = msg(Content::Transform(Transform::IDENTITY));
        m.device_name = "x".repeat(21);
        let err = encode(&m).unwrap_err();
        assert_eq!(
            err,
            EncodeError::FieldTooLong {
                field: "device name",
                len: 21,
                max: 20
            }
        );
        assert_eq!(
            err.to_string(),
            "device name of 21 bytes exceeds its 20-byte field"
        );
        m.device_name = "x".repeat(20);
        assert!(encode(&m).is_ok());
        m.device_name = "tab\there".into();
        assert!(matches!(
            encode(&m),
            Err(EncodeError::NotPrintableAscii { .. })
        ));
        m.device_name = "Nadel\u{e9}".into();
        assert!(matches!(
            encode(&m),
            Err(EncodeError::NotPrintableAscii { .. })
        ));
        assert!(matches!(
            encode_raw("TRÄNSFORM", "d", Timestamp::ZERO, &[]),
            Err(EncodeError::NotPrintableAscii {
                field: "type name",
                ..
            })
        ));
        assert_eq!(
            encode_raw("", "d", Timestamp::ZERO, &[]),
            Err(EncodeError::EmptyTypeName)
        );
        assert!(matches!(
            encode_raw("CAPABILITIES", "d", Timestamp::ZERO, &[]),
            Ok(v) if v.len() == HEADER_SIZE
        ));
        assert!(matches!(
            encode_raw("CAPABILITIES!", "d", Timestamp::ZERO, &[]),
            Err(EncodeError::FieldTooLong {
                field: "type name",
                len: 13,
                max: 12
            })
        ));
    }

    #[test]
    fn content_errors() {
        let long = IgtlString {
            encoding: IgtlString::UTF_8,
            text: "a".repeat(65_536),
        };
        assert_eq!(
            encode(&msg(Content::String(long))),
            Err(EncodeError::StringTooLong { len: 65_536 })
        );
        let max = IgtlString {
            encoding: IgtlString::UTF_8,
            text: "a".repeat(65_535),
        };
        assert!(encode(&msg(Content::String(max))).is_ok());
        let bad = IgtlString {
            encoding: IgtlString::US_ASCII,
            text: "é".into(),
        };
        assert_eq!(
            encode(&msg(Content::String(bad))),
            Err(EncodeError::NonAsciiString)
        );
        let nan = Position {
            position: [0.0, f32::NAN, 0.0],
            quaternion: None,
        };
        assert_eq!(
            encode(&msg(Content::Position(nan))),
            Err(EncodeError::NonFinite {
                type_name: "POSITION"
            })
        );
        let mut t = Transform::IDENTITY;
        t.matrix[0] = f32::NEG_INFINITY;
        assert!(matches!(
            encode(&msg(Content::Transform(t))),
            Err(EncodeError::NonFinite { .. })
        ));
        let s = Status {
            code: 1,
            subcode: 0,
            error_name: "OK".into(),
            message: "a\0b".into(),
        };
        assert_eq!(
            encode(&msg(Content::Status(s))),
            Err(EncodeError::ContainsNul {
                field: "STATUS message"
            })
        );
        let p = PointElement {
            name: "n".repeat(65),
            group: String::new(),
            rgba: [0; 4],
            position: [0.0; 3],
            diameter: 0.0,
            owner: String::new(),
        };
        assert!(matches!(
            encode(&msg(Content::Point(vec![p]))),
            Err(EncodeError::FieldTooLong {
                field: "POINT name",
                len: 65,
                max: 64
            })
        ));
    }

    #[test]
    fn body_cap_enforced() {
        let e = encode_raw("NDARRAY", "d", Timestamp::ZERO, &vec![0; (1 << 20) + 1]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "body of 1048577 bytes for NDARRAY exceeds the 1048576-byte cap"
        );
        assert!(encode_raw("IMAGE", "d", Timestamp::ZERO, &vec![0; (1 << 20) + 1]).is_ok());
    }
}
