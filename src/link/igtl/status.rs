//! STATUS content: a device status report.

use super::errors::ContentError;
use super::errors::EncodeError;
use super::wire::put_field;
use super::wire::{Reader, fixed_text};

/// Width of the error-name field.
pub(super) const ERROR_NAME_SIZE: usize = 20;

/// STATUS content: `u16` code, `u64` subcode, `char[20]` error name, then a
/// NUL-terminated status message filling the rest of the content.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// Status code: 1 = OK, 2 = unknown error, 3 = panic, 4 = not found, ...
    pub code: u16,
    /// Device-specific sub code (a signed 64-bit value in the C library;
    /// reinterpret with `as i64` if needed).
    pub subcode: u64,
    /// Short error name such as `OK` or `Error` (at most 20 bytes).
    pub error_name: String,
    /// Free-text status message (text up to the first NUL).
    pub message: String,
}

impl Status {
    /// Status code "OK".
    pub const CODE_OK: u16 = 1;
    /// Size of the fixed part before the message.
    pub const FIXED_SIZE: usize = 30;

    /// Decodes STATUS content of at least 30 bytes.
    pub(super) fn decode(content: &[u8]) -> Result<Self, ContentError> {
        let wrong_size = ContentError::WrongSize {
            type_name: "STATUS",
            size: content.len(),
            allowed: "at least 30",
        };
        let mut r = Reader::new(content);
        let (Some(code), Some(subcode), Some(name)) = (r.u16(), r.u64(), r.take(ERROR_NAME_SIZE))
        else {
            return Err(wrong_size);
        };
        Ok(Status {
            code,
            subcode,
            error_name: fixed_text(name),
            message: fixed_text(r.rest()),
        })
    }

    /// Appends the content (message followed by one NUL), or names the field
    /// that does not fit.
    pub(super) fn encode(&self, out: &mut Vec<u8>) -> Result<(), EncodeError> {
        out.extend_from_slice(&self.code.to_be_bytes());
        out.extend_from_slice(&self.subcode.to_be_bytes());
        put_field(out, &self.error_name, ERROR_NAME_SIZE, "STATUS error name")?;
        if self.message.as_bytes().contains(&0) {
            return Err(EncodeError::ContainsNul {
                field: "STATUS message",
            });
        }
        out.extend_from_slice(self.message.as_bytes());
        out.push(0);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let s = Status {
            code: 13,
            subcode: 0x200,
            error_name: "NotReady".into(),
            message: "robot is homing".into(),
        };
        let mut out = Vec::new();
        s.encode(&mut out).unwrap();
        assert_eq!(out.len(), 30 + 15 + 1);
        assert_eq!(Status::decode(&out).unwrap(), s);
    }

    #[test]
    fn message_optional_and_terminator_optional() {
        let mut c = vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0];
        c.extend_from_slice(b"OK\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0");
        let s = Status::decode(&c).unwrap();
        assert_eq!(
            (s.code, s.error_name.as_str(), s.message.as_str()),
            (1, "OK", "")
        );
        c.extend_from_slice(b"no terminator");
        assert_eq!(Status::decode(&c).unwrap().message, "no terminator");
        assert!(matches!(
            Status::decode(&c[..29]),
            Err(ContentError::WrongSize { .. })
        ));
    }
}
