//! Splitting a message body into extended header, content and metadata.
//!
//! Header version 1: the whole body is the content.
//!
//! Header version 2 (OpenIGTLink protocol 3), as written by the C++ library
//! and by pyigtl:
//!
//! ```text
//! body = extended header | content | metadata header | metadata
//! extended header (12 bytes, big-endian):
//!     u16 ext_header_size   (12; larger values skip unknown extra fields)
//!     u16 metadata_header_size  (= 2 + 8 * index_count, or 0 for none)
//!     u32 metadata_size     (sum of all key and value sizes)
//!     u32 message_id
//! content  = body[ext_header_size .. body_size - metadata_header_size - metadata_size]
//! metadata header: u16 index_count, then per entry
//!     u16 key_size, u16 value_encoding (IANA MIBenum), u32 value_size
//! metadata: key 0, value 0, key 1, value 1, ...
//! ```
//!
//! The body CRC covers all four parts.

use thiserror::Error;

use super::wire::Reader;

/// Size of the version-2 extended header this codec understands.
pub const EXTENDED_HEADER_SIZE: usize = 12;
/// Size of one metadata header entry (key size, encoding, value size).
const METADATA_ENTRY_SIZE: usize = 8;
/// Size of the index count at the start of the metadata header.
const INDEX_COUNT_SIZE: usize = 2;

/// The version-2 extended header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExtendedHeader {
    /// Size of the extended header itself (at least 12).
    pub extended_header_size: u16,
    /// Size of the metadata header, including its 2-byte index count.
    pub metadata_header_size: u16,
    /// Total size of all metadata keys and values.
    pub metadata_size: u32,
    /// Sender-chosen message identifier.
    pub message_id: u32,
}

/// One metadata key/value pair.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MetadataEntry {
    /// The key (UTF-8, invalid sequences replaced).
    pub key: String,
    /// IANA MIBenum of the value's encoding (3 = US-ASCII, 106 = UTF-8).
    pub encoding: u16,
    /// The value decoded as UTF-8 with invalid sequences replaced.
    pub value: String,
}

/// A body split into its parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BodyParts<'a> {
    /// The extended header (version-2 bodies only).
    pub extended_header: Option<ExtendedHeader>,
    /// The type-specific content bytes.
    pub content: &'a [u8],
    /// Metadata entries in wire order (empty for version 1).
    pub metadata: Vec<MetadataEntry>,
}

/// Inconsistent sizes in a version-2 body.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BodyError {
    /// The body cannot even hold the extended header.
    #[error(
        "version-2 body of {body_size} bytes is shorter than the \
         {EXTENDED_HEADER_SIZE}-byte extended header"
    )]
    TooShortForExtendedHeader {
        /// Body size.
        body_size: usize,
    },
    /// The extended header declares a size below 12.
    #[error("extended header size {size} (allowed: {EXTENDED_HEADER_SIZE} or more)")]
    ExtendedHeaderTooSmall {
        /// Declared extended header size.
        size: u16,
    },
    /// Extended header, metadata header and metadata do not fit the body.
    #[error(
        "extended header ({extended_header_size}) + metadata header ({metadata_header_size}) \
         + metadata ({metadata_size}) bytes exceed the {body_size}-byte body"
    )]
    SectionsExceedBody {
        /// Declared extended header size.
        extended_header_size: u16,
        /// Declared metadata header size.
        metadata_header_size: u16,
        /// Declared metadata size.
        metadata_size: u32,
        /// Body size.
        body_size: usize,
    },
    /// The metadata header size disagrees with its index count.
    #[error(
        "metadata header of {size} bytes (allowed: 0, or 2 + 8 x index count = {expected} \
         for {index_count} entries)"
    )]
    MetadataHeaderSize {
        /// Declared metadata header size.
        size: u16,
        /// Index count read from the metadata header (0 if it could not be read).
        index_count: u16,
        /// Size implied by the index count.
        expected: usize,
    },
    /// The entries' key and value sizes do not add up to the metadata size.
    #[error("metadata of {declared} bytes, but its entries' keys and values total {entries}")]
    MetadataSize {
        /// Declared metadata size.
        declared: u32,
        /// Sum of the entries' key and value sizes.
        entries: u64,
    },
}

/// Splits `body` according to the header `version` (1 or 2; anything other
/// than 2 is treated as 1). Version-2 sizes are validated; nothing here can
/// panic on any input.
pub fn split_body(version: u16, body: &[u8]) -> Result<BodyParts<'_>, BodyError> {
    if version != 2 {
        return Ok(BodyParts {
            extended_header: None,
            content: body,
            metadata: Vec::new(),
        });
    }
    let body_size = body.len();
    let mut r = Reader::new(body);
    let (Some(ext_size), Some(meta_header_size), Some(meta_size), Some(message_id)) =
        (r.u16(), r.u16(), r.u32(), r.u32())
    else {
        return Err(BodyError::TooShortForExtendedHeader { body_size });
    };
    let ext = ExtendedHeader {
        extended_header_size: ext_size,
        metadata_header_size: meta_header_size,
        metadata_size: meta_size,
        message_id,
    };
    if usize::from(ext_size) < EXTENDED_HEADER_SIZE {
        return Err(BodyError::ExtendedHeaderTooSmall { size: ext_size });
    }
    let exceeds = BodyError::SectionsExceedBody {
        extended_header_size: ext_size,
        metadata_header_size: meta_header_size,
        metadata_size: meta_size,
        body_size,
    };
    let trailer = u64::from(meta_header_size) + u64::from(meta_size);
    let used = u64::from(ext_size) + trailer;
    if used > body_size as u64 {
        return Err(exceeds);
    }
    // `used <= body_size`, so these conversions and subtractions are exact.
    let content_end = body_size - trailer as usize;
    let content = body
        .get(usize::from(ext_size)..content_end)
        .ok_or(exceeds.clone())?;
    let meta_header = body
        .get(content_end..content_end + usize::from(meta_header_size))
        .ok_or(exceeds.clone())?;
    let meta_body = body
        .get(content_end + usize::from(meta_header_size)..)
        .ok_or(exceeds)?;
    let metadata = parse_metadata(meta_header, meta_body, meta_header_size, meta_size)?;
    Ok(BodyParts {
        extended_header: Some(ext),
        content,
        metadata,
    })
}

/// Parses the metadata header and metadata sections.
fn parse_metadata(
    header: &[u8],
    body: &[u8],
    header_size: u16,
    declared: u32,
) -> Result<Vec<MetadataEntry>, BodyError> {
    if header.is_empty() {
        return if body.is_empty() {
            Ok(Vec::new())
        } else {
            Err(BodyError::MetadataHeaderSize {
                size: 0,
                index_count: 0,
                expected: INDEX_COUNT_SIZE,
            })
        };
    }
    let mut hr = Reader::new(header);
    let index_count = hr.u16().unwrap_or(0);
    let expected = INDEX_COUNT_SIZE + METADATA_ENTRY_SIZE * usize::from(index_count);
    if header.len() != expected {
        return Err(BodyError::MetadataHeaderSize {
            size: header_size,
            index_count,
            expected,
        });
    }
    let mut sizes = Vec::with_capacity(usize::from(index_count));
    let mut total: u64 = 0;
    while let (Some(key_size), Some(encoding), Some(value_size)) = (hr.u16(), hr.u16(), hr.u32()) {
        total += u64::from(key_size) + u64::from(value_size);
        sizes.push((key_size, encoding, value_size));
    }
    if total != u64::from(declared) {
        return Err(BodyError::MetadataSize {
            declared,
            entries: total,
        });
    }
    let mut br = Reader::new(body);
    let mut entries = Vec::with_capacity(sizes.len());
    for (key_size, encoding, value_size) in sizes {
        // The totals were checked above, so these reads always succeed.
        let mismatch = BodyError::MetadataSize {
            declared,
            entries: total,
        };
        let key = br.take(usize::from(key_size)).ok_or(mismatch.clone())?;
        let value = br.take(value_size as usize).ok_or(mismatch)?;
        entries.push(MetadataEntry {
            key: String::from_utf8_lossy(key).into_owned(),
            encoding,
            value: String::from_utf8_lossy(value).into_owned(),
        });
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Builds a version-2 body the way pyigtl's `MessageBase.pack` does.
    fn v2_body(content: &[u8], metadata: &[(&str, u16, &str)], message_id: u32) -> Vec<u8> {
        let mut meta_header = (metadata.len() as u16).to_be_bytes().to_vec();
        let mut meta_body = Vec::new();
        for (k, enc, v) in metadata {
            meta_header.extend_from_slice(&(k.len() as u16).to_be_bytes());
            meta_header.extend_from_slice(&enc.to_be_bytes());
            meta_header.extend_from_slice(&(v.len() as u32).to_be_bytes());
            meta_body.extend_from_slice(k.as_bytes());
            meta_body.extend_from_slice(v.as_bytes());
        }
        let mut body = Vec::new();
        body.extend_from_slice(&12u16.to_be_bytes());
        body.extend_from_slice(&(meta_header.len() as u16).to_be_bytes());
        body.extend_from_slice(&(meta_body.len() as u32).to_be_bytes());
        body.extend_from_slice(&message_id.to_be_bytes());
        body.extend_from_slice(content);
        body.extend_from_slice(&meta_header);
        body.extend_from_slice(&meta_body);
        body
    }

    #[test]
    fn version_1_is_all_content() {
        let parts = split_body(1, b"abc").unwrap();
        assert_eq!(parts.content, b"abc");
        assert!(parts.extended_header.is_none());
        assert!(parts.metadata.is_empty());
    }

    #[test]
    fn version_2_with_metadata() {
        let body = v2_body(b"CONTENT", &[("Status", 3, "OK"), ("Unit", 106, "mm")], 77);
        let parts = split_body(2, &body).unwrap();
        assert_eq!(parts.content, b"CONTENT");
        let ext = parts.extended_header.unwrap();
        assert_eq!(ext.extended_header_size, 12);
        assert_eq!(ext.metadata_header_size, 2 + 2 * 8);
        assert_eq!(ext.metadata_size, 6 + 2 + 4 + 2);
        assert_eq!(ext.message_id, 77);
        assert_eq!(
            parts.metadata,
            vec![
                MetadataEntry {
                    key: "Status".into(),
                    encoding: 3,
                    value: "OK".into()
                },
                MetadataEntry {
                    key: "Unit".into(),
                    encoding: 106,
                    value: "mm".into()
                },
            ]
        );
    }

    #[test]
    fn version_2_without_metadata() {
        // pyigtl writes a 2-byte metadata header (count 0) even with no metadata.
        let body = v2_body(b"xyz", &[], 0);
        assert_eq!(body.len(), 12 + 3 + 2);
        assert_eq!(split_body(2, &body).unwrap().content, b"xyz");
        // The C++ library may write no metadata header at all.
        let mut bare = body.clone();
        bare[2..4].copy_from_slice(&0u16.to_be_bytes());
        bare.truncate(15);
        assert_eq!(split_body(2, &bare).unwrap().content, b"xyz");
    }

    #[test]
    fn larger_extended_header_is_skipped() {
        let mut body = v2_body(b"data", &[], 1);
        body[0..2].copy_from_slice(&16u16.to_be_bytes());
        body.splice(12..12, [9, 9, 9, 9]);
        assert_eq!(split_body(2, &body).unwrap().content, b"data");
    }

    #[test]
    fn inconsistent_sizes_are_rejected() {
        assert!(matches!(
            split_body(2, &[0; 11]),
            Err(BodyError::TooShortForExtendedHeader { body_size: 11 })
        ));
        let good = v2_body(b"data", &[("k", 3, "v")], 1);

        let mut b = good.clone();
        b[0..2].copy_from_slice(&11u16.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::ExtendedHeaderTooSmall { size: 11 })
        ));

        let mut b = good.clone();
        b[0..2].copy_from_slice(&u16::MAX.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::SectionsExceedBody { .. })
        ));

        let mut b = good.clone();
        b[4..8].copy_from_slice(&u32::MAX.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::SectionsExceedBody { .. })
        ));

        // Metadata header size that disagrees with the index count.
        let mut b = good.clone();
        b[2..4].copy_from_slice(&9u16.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::MetadataHeaderSize { .. })
        ));

        // Entry sizes that do not add up to the metadata size.
        let mut b = good.clone();
        let entry_key_size = 12 + 4 + 2;
        b[entry_key_size..entry_key_size + 2].copy_from_slice(&2u16.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::MetadataSize { .. })
        ));

        // Metadata without a metadata header.
        let mut b = v2_body(b"data", &[], 1);
        b[2..4].copy_from_slice(&0u16.to_be_bytes());
        b[4..8].copy_from_slice(&2u32.to_be_bytes());
        assert!(matches!(
            split_body(2, &b),
            Err(BodyError::MetadataHeaderSize { size: 0, .. })
        ));
    }
}
