//! Checked big-endian reading and writing, and fixed-width text fields.
//!
//! Every read returns `Option`, so malformed network data can never cause a
//! panic: callers turn `None` into a typed error.

use super::errors::EncodeError;

/// A cursor over a byte slice that never reads past its end.
#[derive(Debug, Clone)]
pub(super) struct Reader<'a> {
    rest: &'a [u8],
}

impl<'a> Reader<'a> {
    /// Starts reading at the beginning of `bytes`.
    pub(super) fn new(bytes: &'a [u8]) -> Self {
        Self { rest: bytes }
    }

    /// Bytes not yet read.
    pub(super) fn remaining(&self) -> usize {
        self.rest.len()
    }

    /// Everything not yet read, without consuming it.
    pub(super) fn rest(&self) -> &'a [u8] {
        self.rest
    }

    /// Takes the next `n` bytes, or `None` if fewer remain.
    pub(super) fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let (head, tail) = self.rest.split_at_checked(n)?;
        self.rest = tail;
        Some(head)
    }

    /// Takes the next `N` bytes as an array.
    pub(super) fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, tail) = self.rest.split_first_chunk::<N>()?;
        self.rest = tail;
        Some(*head)
    }

    /// Reads a big-endian `u16`.
    pub(super) fn u16(&mut self) -> Option<u16> {
        self.array().map(u16::from_be_bytes)
    }

    /// Reads a big-endian `u32`.
    pub(super) fn u32(&mut self) -> Option<u32> {
        self.array().map(u32::from_be_bytes)
    }

    /// Reads a big-endian `u64`.
    pub(super) fn u64(&mut self) -> Option<u64> {
        self.array().map(u64::from_be_bytes)
    }

    /// Reads a big-endian IEEE-754 `f32`.
    pub(super) fn f32(&mut self) -> Option<f32> {
        self.array().map(f32::from_be_bytes)
    }

    /// Reads `N` consecutive big-endian `f32`s.
    pub(super) fn f32s<const N: usize>(&mut self) -> Option<[f32; N]> {
        let mut out = [0.0f32; N];
        for slot in &mut out {
            *slot = self.f32()?;
        }
        Some(out)
    }
}

/// Appends big-endian `f32`s.
pub(super) fn put_f32s(out: &mut Vec<u8>, values: &[f32]) {
    for v in values {
        out.extend_from_slice(&v.to_be_bytes());
    }
}

/// Decodes a NUL-padded fixed-width text field: the bytes before the first
/// NUL (or the whole field), as UTF-8 with invalid sequences replaced.
pub(super) fn fixed_text(field: &[u8]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8_lossy(field.get(..end).unwrap_or(field)).into_owned()
}

/// Why a text value does not fit a fixed-width field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum FieldProblem {
    /// The value is longer than the field (carries the value's byte length).
    TooLong(usize),
    /// The value contains a NUL byte, which would truncate it on the wire.
    ContainsNul,
}

/// Appends `text` NUL-padded to exactly `width` bytes. A value of exactly
/// `width` bytes is written without a terminator, as the C library does.
pub(super) fn put_fixed_text(
    out: &mut Vec<u8>,
    text: &str,
    width: usize,
) -> Result<(), FieldProblem> {
    let bytes = text.as_bytes();
    if bytes.len() > width {
        return Err(FieldProblem::TooLong(bytes.len()));
    }
    if bytes.contains(&0) {
        return Err(FieldProblem::ContainsNul);
    }
    out.extend_from_slice(bytes);
    out.resize(out.len() + (width - bytes.len()), 0);
    Ok(())
}

/// Appends a NUL-padded fixed-width text field, naming `field` on error.
pub(super) fn put_field(
    out: &mut Vec<u8>,
    text: &str,
    width: usize,
    field: &'static str,
) -> Result<(), EncodeError> {
    put_fixed_text(out, text, width).map_err(|problem| match problem {
        FieldProblem::TooLong(len) => EncodeError::FieldTooLong {
            field,
            len,
            max: width,
        },
        FieldProblem::ContainsNul => EncodeError::ContainsNul { field },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reader_never_reads_past_end() {
        let mut r = Reader::new(&[0x12, 0x34, 0x56]);
        assert_eq!(r.u16(), Some(0x1234));
        assert_eq!(r.u16(), None);
        assert_eq!(r.remaining(), 1);
        assert_eq!(r.take(2), None);
        assert_eq!(r.take(1), Some(&[0x56][..]));
        assert_eq!(r.u64(), None);
        assert_eq!(r.f32s::<2>(), None);
    }

    #[test]
    fn fixed_text_stops_at_nul() {
        assert_eq!(fixed_text(b"abc\0\0"), "abc");
        assert_eq!(fixed_text(b"abcde"), "abcde");
        assert_eq!(fixed_text(b""), "");
    }

    #[test]
    fn put_fixed_text_pads_and_rejects() {
        let mut out = Vec::new();
        put_fixed_text(&mut out, "ab", 4).unwrap();
        assert_eq!(out, b"ab\0\0");
        put_fixed_text(&mut out, "wxyz", 4).unwrap();
        assert_eq!(out, b"ab\0\0wxyz");
        assert_eq!(
            put_fixed_text(&mut out, "toolong", 4),
            Err(FieldProblem::TooLong(7))
        );
        assert_eq!(
            put_fixed_text(&mut out, "a\0b", 4),
            Err(FieldProblem::ContainsNul)
        );
    }
}
