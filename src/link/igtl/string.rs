//! STRING content: an encoded text string.

use super::errors::ContentError;
use super::wire::Reader;

/// STRING content: `u16` encoding (IANA MIBenum), `u16` length, then the
/// string bytes (no terminator).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IgtlString {
    /// IANA MIBenum of the text encoding ([`IgtlString::US_ASCII`] or
    /// [`IgtlString::UTF_8`] in practice).
    pub encoding: u16,
    /// The text. On decode, bytes are read as UTF-8 with invalid sequences
    /// replaced, whatever the declared encoding.
    pub text: String,
}

impl IgtlString {
    /// MIBenum for US-ASCII.
    pub const US_ASCII: u16 = 3;
    /// MIBenum for UTF-8.
    pub const UTF_8: u16 = 106;
    /// Longest string the 16-bit length field allows, in bytes.
    pub const MAX_LEN: usize = u16::MAX as usize;
    /// Size of the encoding and length fields before the text.
    const HEADER_LEN: usize = 4;

    /// A string tagged US-ASCII if it is pure ASCII, UTF-8 otherwise.
    pub fn new(text: impl Into<String>) -> Self {
        let text = text.into();
        let encoding = if text.is_ascii() {
            Self::US_ASCII
        } else {
            Self::UTF_8
        };
        IgtlString { encoding, text }
    }

    /// Decodes STRING content; the declared length must fit in the content
    /// (bytes after the string are ignored).
    pub(super) fn decode(content: &[u8]) -> Result<Self, ContentError> {
        let mut r = Reader::new(content);
        let (Some(encoding), Some(len)) = (r.u16(), r.u16()) else {
            return Err(ContentError::WrongSize {
                type_name: "STRING",
                size: content.len(),
                allowed: "at least 4",
            });
        };
        let declared = usize::from(len);
        let available = r.remaining();
        let bytes = r.take(declared).ok_or(ContentError::StringLength {
            declared,
            available,
        })?;
        Ok(IgtlString {
            encoding,
            text: String::from_utf8_lossy(bytes).into_owned(),
        })
    }

    /// Size of the encoded content.
    pub(super) fn content_len(&self) -> usize {
        Self::HEADER_LEN + self.text.len()
    }

    /// Appends the content; the caller has checked that the text fits
    /// [`IgtlString::MAX_LEN`].
    pub(super) fn encode(&self, out: &mut Vec<u8>) {
        let len = u16::try_from(self.text.len()).unwrap_or(u16::MAX);
        out.extend_from_slice(&self.encoding.to_be_bytes());
        out.extend_from_slice(&len.to_be_bytes());
        let bytes = self.text.as_bytes();
        out.extend_from_slice(bytes.get(..usize::from(len)).unwrap_or(bytes));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_and_encode() {
        let s = IgtlString::new("Hello");
        assert_eq!(s.encoding, IgtlString::US_ASCII);
        let mut out = Vec::new();
        s.encode(&mut out);
        assert_eq!(out, b"\x00\x03\x00\x05Hello");
        assert_eq!(IgtlString::decode(&out).unwrap(), s);
        assert_eq!(IgtlString::new("héllo").encoding, IgtlString::UTF_8);
    }

    #[test]
    fn length_must_fit() {
        assert!(matches!(
            IgtlString::decode(b"\x00\x03\x00\x06Hello"),
            Err(ContentError::StringLength {
                declared: 6,
                available: 5
            })
        ));
        assert!(matches!(
            IgtlString::decode(b"\x00\x03\x00"),
            Err(ContentError::WrongSize { .. })
        ));
        // Trailing bytes after the declared string are ignored.
        assert_eq!(
            IgtlString::decode(b"\x00\x03\x00\x02Hello").unwrap().text,
            "He"
        );
        // Invalid UTF-8 is replaced, not an error.
        assert_eq!(
            IgtlString::decode(b"\x00\x6a\x00\x01\xff").unwrap().text,
            "\u{fffd}"
        );
    }
}
