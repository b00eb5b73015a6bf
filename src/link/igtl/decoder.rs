//! Streaming decoder for an OpenIGTLink TCP byte stream.

use std::collections::VecDeque;

use thiserror::Error;

use super::HEADER_SIZE;
use super::body::{BodyError, split_body};
use super::content::{Content, is_supported_type};
use super::crc64::crc64;
use super::encode::Message;
use super::errors::ContentError;
use super::header::Header;

/// One result of the decoder.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// A valid message of a supported type.
    Message(Message),
    /// A complete frame that was skipped; the stream stays in sync.
    Dropped(DropReason),
}

/// Why a frame was dropped (not fatal: decoding goes on with the next frame).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DropReason {
    /// The body CRC does not match the header.
    #[error(
        "CRC mismatch in {type_name} from {device_name:?}: header has 0x{header_crc:016x}, \
         body gives 0x{computed_crc:016x}"
    )]
    CrcMismatch {
        /// Message type.
        type_name: String,
        /// Device name.
        device_name: String,
        /// CRC from the header.
        header_crc: u64,
        /// CRC computed over the received body.
        computed_crc: u64,
    },
    /// Sizes or content do not fit the message type.
    #[error("malformed {type_name} from {device_name:?}: {error}")]
    Malformed {
        /// Message type.
        type_name: String,
        /// Device name.
        device_name: String,
        /// What is wrong.
        error: MalformedError,
    },
    /// A NaN or infinity in TRANSFORM, POSITION or POINT content.
    #[error(
        "{type_name} from {device_name:?} holds a NaN or infinity (allowed: finite values only)"
    )]
    NonFinite {
        /// Message type.
        type_name: String,
        /// Device name.
        device_name: String,
    },
    /// A type this codec does not decode (e.g. NDARRAY, VIDEO, GET_*, STT_*,
    /// CAPABILITY); its body was discarded unread (CRC not checked).
    #[error("skipped {body_size}-byte body of unsupported type {type_name} from {device_name:?}")]
    UnknownType {
        /// Message type.
        type_name: String,
        /// Device name.
        device_name: String,
        /// Body size from the header.
        body_size: u64,
    },
}

/// What made a frame malformed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MalformedError {
    /// Inconsistent version-2 extended header or metadata sizes.
    #[error(transparent)]
    Body(#[from] BodyError),
    /// Content that does not fit its type.
    #[error(transparent)]
    Content(#[from] ContentError),
}

/// Counters kept by a [`Decoder`], updated as bytes are pushed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Valid messages decoded.
    pub messages: u64,
    /// Frames dropped for a CRC mismatch.
    pub crc_mismatch: u64,
    /// Frames dropped as malformed (wrong size for the type, bad v2 sizes).
    pub malformed: u64,
    /// Frames dropped for NaN or infinity in numeric content.
    pub non_finite: u64,
    /// Frames of unsupported types skipped.
    pub unknown_type: u64,
    /// Bytes consumed as headers and bodies (bytes pushed after a fatal
    /// error are discarded and not counted).
    pub bytes: u64,
}

/// A stream error after which the connection must be closed (or
/// reconnected with a fresh [`Decoder`]): the frame boundaries are lost.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FatalError {
    /// The header declares a body over the cap for its type; decided from
    /// the header alone, before any of the body is stored.
    #[error("body of {size} bytes for {type_name} exceeds the {cap}-byte cap")]
    BodyTooLarge {
        /// Message type.
        type_name: String,
        /// Declared body size.
        size: u64,
        /// Cap for the type ([`MAX_BODY`](super::MAX_BODY) or
        /// [`MAX_IMAGE_BODY`](super::MAX_IMAGE_BODY)).
        cap: u64,
    },
    /// The header is not a valid OpenIGTLink header (bad version, bad name
    /// bytes); the text says which field and what is allowed.
    #[error("garbled header, stream cannot be resynchronised: {0}")]
    GarbledHeader(String),
}

/// Where the decoder is within the current frame.
#[derive(Debug, Clone)]
enum State {
    /// Collecting header bytes into `header_buf`.
    Header,
    /// Collecting the body of a supported type into `body`.
    Body(Header),
    /// Discarding the body of an unsupported type.
    Skip {
        /// The frame's header.
        header: Header,
        /// Body bytes still to discard.
        remaining: u64,
    },
    /// A fatal error occurred; everything pushed is discarded.
    Failed,
}

/// Streaming decoder over a TCP byte stream.
///
/// Feed received bytes with [`push`](Decoder::push) (any chunk sizes) and
/// take results with [`next`](Decoder::next) until it returns `Ok(None)`.
///
/// # Memory bound
///
/// The decoder stores at most one incomplete frame, so
/// [`buffered`](Decoder::buffered) never exceeds
/// `HEADER_SIZE + MAX_BODY` (58 + 1 MiB), or `HEADER_SIZE + MAX_IMAGE_BODY`
/// (58 + 64 MiB) while an IMAGE arrives, whatever the chunk sizes:
///
/// * a body over its cap ([`MAX_BODY`](super::MAX_BODY), or
///   [`MAX_IMAGE_BODY`](super::MAX_IMAGE_BODY) for IMAGE) is rejected from
///   the header alone, before any of it is stored, and everything pushed
///   after a fatal error is discarded;
/// * bodies of unsupported types are discarded as they
///   arrive, never stored;
/// * the body buffer grows only as body bytes actually arrive, to at most
///   the declared body size.
///
/// Finished results wait in a queue until `next` takes them; each holds at
/// most one frame's worth of data, so a caller that drains `next` after
/// every `push` keeps that queue to the frames completed by one push.
#[derive(Debug, Clone)]
pub struct Decoder {
    /// Position within the current frame.
    state: State,
    /// Header bytes collected so far.
    header_buf: [u8; HEADER_SIZE],
    /// Number of valid bytes in `header_buf`.
    header_len: usize,
    /// Body bytes collected so far (supported types only).
    body: Vec<u8>,
    /// Results not yet taken by `next`.
    ready: VecDeque<Decoded>,
    /// The fatal error, once one has occurred.
    fatal: Option<FatalError>,
    /// Counters.
    stats: DecodeStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// A decoder at the start of a stream.
    pub fn new() -> Self {
        Decoder {
            state: State::Header,
            header_buf: [0; HEADER_SIZE],
            header_len: 0,
            body: Vec::new(),
            ready: VecDeque::new(),
            fatal: None,
            stats: DecodeStats::default(),
        }
    }

    /// Appends received bytes and decodes every frame they complete. Never
    /// panics and never stores more than one incomplete frame (see the
    /// type-level memory bound). After a fatal error the bytes are
    /// discarded.
    pub fn push(&mut self, bytes: &[u8]) {
        let mut rest = bytes;
        while !rest.is_empty() {
            // Every state consumes at least one byte of a non-empty slice.
            let used = self.step(rest).clamp(1, rest.len());
            rest = rest.get(used..).unwrap_or_default();
        }
    }

    /// The next result: `Ok(Some(_))` for a message or a dropped frame,
    /// `Ok(None)` when more bytes are needed, and `Err` once the stream has
    /// failed (after all results decoded before the failure were returned;
    /// every later call returns the same error).
    #[allow(clippy::should_implement_trait)] // name fixed by the API; not an Iterator
    pub fn next(&mut self) -> Result<Option<Decoded>, FatalError> {
        if let Some(item) = self.ready.pop_front() {
            return Ok(Some(item));
        }
        match &self.fatal {
            Some(err) => Err(err.clone()),
            None => Ok(None),
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> &DecodeStats {
        &self.stats
    }

    /// Bytes of the current incomplete frame held in memory: header bytes
    /// collected, or `HEADER_SIZE` plus body bytes collected once the header
    /// is complete. At most `HEADER_SIZE + MAX_BODY` (`MAX_IMAGE_BODY` for an IMAGE).
    pub fn buffered(&self) -> usize {
        match self.state {
            State::Header => self.header_len,
            State::Body(_) => HEADER_SIZE + self.body.len(),
            State::Skip { .. } => HEADER_SIZE,
            State::Failed => 0,
        }
    }

    /// Bytes currently allocated for the body buffer (never more than the
    /// declared size of the body being collected).
    pub fn buffer_capacity(&self) -> usize {
        self.body.capacity()
    }

    /// Number of results waiting for [`next`](Decoder::next).
    pub fn queued(&self) -> usize {
        self.ready.len()
    }

    /// The fatal error, if the stream has failed.
    pub fn fatal_error(&self) -> Option<&FatalError> {
        self.fatal.as_ref()
    }

    /// Consumes a prefix of `bytes` for the current state; returns how many.
    fn step(&mut self, bytes: &[u8]) -> usize {
        match std::mem::replace(&mut self.state, State::Failed) {
            State::Failed => bytes.len(),
            State::Header => {
                let n = (HEADER_SIZE - self.header_len).min(bytes.len());
                let free = self.header_buf.iter_mut().skip(self.header_len);
                for (dst, src) in free.zip(bytes.iter().take(n)) {
                    *dst = *src;
                }
                self.header_len += n;
                self.stats.bytes += n as u64;
                if self.header_len == HEADER_SIZE {
                    self.header_len = 0;
                    self.start_frame();
                } else {
                    self.state = State::Header;
                }
                n
            }
            State::Body(header) => {
                let wanted = usize::try_from(header.body_size).unwrap_or(usize::MAX);
                let n = wanted.saturating_sub(self.body.len()).min(bytes.len());
                self.grow_body(n, wanted);
                self.body
                    .extend_from_slice(bytes.get(..n).unwrap_or_default());
                self.stats.bytes += n as u64;
                if self.body.len() >= wanted {
                    self.finish_frame(header);
                } else {
                    self.state = State::Body(header);
                }
                n
            }
            State::Skip { header, remaining } => {
                let n = usize::try_from(remaining)
                    .unwrap_or(usize::MAX)
                    .min(bytes.len());
                let remaining = remaining.saturating_sub(n as u64);
                self.stats.bytes += n as u64;
                if remaining == 0 {
                    self.skip_done(header);
                } else {
                    self.state = State::Skip { header, remaining };
                }
                n
            }
        }
    }

    /// Reserves room for `n` more body bytes, doubling capacity for
    /// amortised growth but never past the declared body size `total`.
    fn grow_body(&mut self, n: usize, total: usize) {
        let needed = self.body.len().saturating_add(n);
        if needed > self.body.capacity() {
            let target = needed.max(self.body.capacity().saturating_mul(2).min(total));
            self.body
                .reserve_exact(target.saturating_sub(self.body.len()));
        }
    }

    /// Handles a complete header in `header_buf`.
    fn start_frame(&mut self) {
        let header = match Header::parse(&self.header_buf) {
            Ok(h) => h,
            Err(e) => return self.fail(FatalError::GarbledHeader(e.to_string())),
        };
        let cap = header.body_cap();
        if header.body_size > cap {
            return self.fail(FatalError::BodyTooLarge {
                type_name: header.type_name,
                size: header.body_size,
                cap,
            });
        }
        if !is_supported_type(&header.type_name) {
            if header.body_size == 0 {
                self.skip_done(header);
            } else {
                let remaining = header.body_size;
                self.state = State::Skip { header, remaining };
            }
        } else if header.body_size == 0 {
            self.finish_frame(header);
        } else {
            self.state = State::Body(header);
        }
    }

    /// Records a fatal error; everything pushed afterwards is discarded.
    fn fail(&mut self, err: FatalError) {
        self.fatal = Some(err);
        self.state = State::Failed;
        self.body = Vec::new();
    }

    /// Finishes skipping an unsupported type.
    fn skip_done(&mut self, header: Header) {
        self.stats.unknown_type += 1;
        self.ready
            .push_back(Decoded::Dropped(DropReason::UnknownType {
                type_name: header.type_name,
                device_name: header.device_name,
                body_size: header.body_size,
            }));
        self.state = State::Header;
    }

    /// Decodes a complete frame of a supported type.
    fn finish_frame(&mut self, header: Header) {
        let body = std::mem::take(&mut self.body);
        let result = decode_frame(header, &body);
        match &result {
            Decoded::Message(_) => self.stats.messages += 1,
            Decoded::Dropped(DropReason::CrcMismatch { .. }) => self.stats.crc_mismatch += 1,
            Decoded::Dropped(DropReason::Malformed { .. }) => self.stats.malformed += 1,
            Decoded::Dropped(DropReason::NonFinite { .. }) => self.stats.non_finite += 1,
            Decoded::Dropped(DropReason::UnknownType { .. }) => self.stats.unknown_type += 1,
        }
        self.ready.push_back(result);
        self.state = State::Header;
    }
}

/// Checks the CRC, splits the body and decodes the content.
fn decode_frame(header: Header, body: &[u8]) -> Decoded {
    let Header {
        version,
        type_name,
        device_name,
        timestamp,
        body_size,
        crc,
    } = header;
    let computed_crc = crc64(body);
    if computed_crc != crc {
        return Decoded::Dropped(DropReason::CrcMismatch {
            type_name,
            device_name,
            header_crc: crc,
            computed_crc,
        });
    }
    let parts = match split_body(version, body) {
        Ok(parts) => parts,
        Err(e) => {
            return Decoded::Dropped(DropReason::Malformed {
                type_name,
                device_name,
                error: e.into(),
            });
        }
    };
    match Content::decode(&type_name, parts.content) {
        Some(Ok(content)) => Decoded::Message(Message {
            device_name,
            timestamp,
            content,
        }),
        Some(Err(ContentError::NonFinite { .. })) => Decoded::Dropped(DropReason::NonFinite {
            type_name,
            device_name,
        }),
        Some(Err(e)) => Decoded::Dropped(DropReason::Malformed {
            type_name,
            device_name,
            error: e.into(),
        }),
        None => Decoded::Dropped(DropReason::UnknownType {
            type_name,
            device_name,
            body_size,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{
        IgtlString, MAX_BODY, MAX_IMAGE_BODY, PointElement, Position, Status, Timestamp, Transform,
        encode, encode_raw,
    };
    use super::*;

    fn message(content: Content) -> Message {
        Message {
            device_name: "Probe".into(),
            timestamp: Timestamp::new(1_700_000_000, 0x8000_0000),
            content,
        }
    }

    fn all_contents() -> Vec<Content> {
        vec![
            Content::Transform(Transform::from_rotation_translation(
                [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                [10.0, -20.5, 30.25],
            )),
            Content::Position(Position {
                position: [1.0, 2.0, 3.0],
                quaternion: None,
            }),
            Content::Position(Position {
                position: [1.0, 2.0, 3.0],
                quaternion: Some([0.0, 0.0, 0.707_106_77, 0.707_106_77]),
            }),
            Content::String(IgtlString::new("hello needle")),
            Content::String(IgtlString::new("")),
            Content::Point(vec![PointElement {
                name: "Entry".into(),
                group: "Fiducial".into(),
                rgba: [255, 0, 0, 255],
                position: [1.5, 2.5, 3.5],
                diameter: 2.0,
                owner: "CT".into(),
            }]),
            Content::Point(vec![]),
            Content::Status(Status {
                code: Status::CODE_OK,
                subcode: 7,
                error_name: "OK".into(),
                message: "ready".into(),
            }),
        ]
    }

    fn drain(d: &mut Decoder) -> Vec<Decoded> {
        let mut out = Vec::new();
        while let Some(item) = d.next().unwrap() {
            out.push(item);
        }
        out
    }

    #[test]
    fn round_trip_every_content_type_byte_by_byte() {
        let msgs: Vec<_> = all_contents().into_iter().map(message).collect();
        let stream: Vec<u8> = msgs.iter().flat_map(|m| encode(m).unwrap()).collect();
        let mut d = Decoder::new();
        let mut got = Vec::new();
        for b in &stream {
            d.push(std::slice::from_ref(b));
            got.extend(drain(&mut d));
        }
        let expected: Vec<_> = msgs.into_iter().map(Decoded::Message).collect();
        assert_eq!(got, expected);
        assert_eq!(d.stats().messages, expected.len() as u64);
        assert_eq!(d.stats().bytes, stream.len() as u64);
        assert_eq!(d.buffered(), 0);
    }

    #[test]
    fn whole_stream_in_one_push() {
        let msgs: Vec<_> = all_contents().into_iter().map(message).collect();
        let stream: Vec<u8> = msgs.iter().flat_map(|m| encode(m).unwrap()).collect();
        let mut d = Decoder::new();
        d.push(&stream);
        assert_eq!(d.queued(), msgs.len());
        assert_eq!(drain(&mut d).len(), msgs.len());
    }

    #[test]
    fn crc_mismatch_is_dropped_and_stream_continues() {
        let mut bad = encode(&message(Content::Transform(Transform::IDENTITY))).unwrap();
        let last = bad.len() - 1;
        bad[last] ^= 0x01;
        let good = encode(&message(Content::String(IgtlString::new("after")))).unwrap();
        let mut d = Decoder::new();
        d.push(&bad);
        d.push(&good);
        let got = drain(&mut d);
        assert!(
            matches!(&got[0], Decoded::Dropped(DropReason::CrcMismatch { type_name, .. }) if type_name == "TRANSFORM")
        );
        assert!(matches!(&got[1], Decoded::Message(_)));
        assert_eq!(d.stats().crc_mismatch, 1);
        assert_eq!(d.stats().messages, 1);
    }

    #[test]
    fn malformed_and_non_finite_are_dropped() {
        let mut d = Decoder::new();
        d.push(&encode_raw("TRANSFORM", "a", Timestamp::ZERO, &[0; 47]).unwrap());
        d.push(&encode_raw("POSITION", "a", Timestamp::ZERO, &[0; 20]).unwrap());
        let mut nan = Vec::new();
        for v in [1.0f32, f32::NAN, 3.0] {
            nan.extend_from_slice(&v.to_be_bytes());
        }
        d.push(&encode_raw("POSITION", "a", Timestamp::ZERO, &nan).unwrap());
        d.push(&encode_raw("STRING", "a", Timestamp::ZERO, b"\x00\x03\x00\x09abc").unwrap());
        d.push(&encode_raw("STATUS", "a", Timestamp::ZERO, &[]).unwrap());
        let got = drain(&mut d);
        assert_eq!(got.len(), 5);
        let s = d.stats();
        assert_eq!((s.malformed, s.non_finite, s.messages), (4, 1, 0));
        let Decoded::Dropped(reason) = &got[0] else {
            panic!("{got:?}")
        };
        assert_eq!(
            reason.to_string(),
            "malformed TRANSFORM from \"a\": TRANSFORM content of 47 bytes (allowed: exactly 48 bytes)"
        );
    }

    #[test]
    fn unknown_types_are_skipped_without_buffering() {
        let mut d = Decoder::new();
        d.push(&encode_raw("GET_STATUS", "", Timestamp::ZERO, &[]).unwrap());
        let image = encode_raw("NDARRAY", "US", Timestamp::ZERO, &vec![7u8; 1 << 20]).unwrap();
        for chunk in image.chunks(4096) {
            d.push(chunk);
            assert!(d.buffered() <= HEADER_SIZE);
            assert_eq!(d.buffer_capacity(), 0);
        }
        d.push(&encode(&message(Content::Transform(Transform::IDENTITY))).unwrap());
        let got = drain(&mut d);
        assert!(matches!(
            &got[0],
            Decoded::Dropped(DropReason::UnknownType { body_size: 0, .. })
        ));
        assert!(
            matches!(&got[1], Decoded::Dropped(DropReason::UnknownType { type_name, .. }) if type_name == "NDARRAY")
        );
        assert!(matches!(&got[2], Decoded::Message(_)));
        assert_eq!(d.stats().unknown_type, 2);
    }

    fn header_bytes(type_name: &str, body_size: u64) -> Vec<u8> {
        let h = Header {
            version: 1,
            type_name: type_name.into(),
            device_name: "x".into(),
            timestamp: Timestamp::ZERO,
            body_size,
            crc: 0,
        };
        let mut out = Vec::new();
        h.write(&mut out);
        out
    }

    #[test]
    fn oversize_body_is_fatal_before_buffering() {
        let mut d = Decoder::new();
        d.push(&header_bytes("TRANSFORM", 70_000_000));
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..100 {
            d.push(&zeros);
            assert_eq!(d.buffered(), 0);
            assert_eq!(d.buffer_capacity(), 0);
        }
        let err = d.next().unwrap_err();
        assert_eq!(
            err.to_string(),
            "body of 70000000 bytes for TRANSFORM exceeds the 1048576-byte cap"
        );
        assert_eq!(d.next().unwrap_err(), err);
        assert_eq!(d.stats().bytes, HEADER_SIZE as u64);
    }

    #[test]
    fn caps_per_type() {
        let mut d = Decoder::new();
        d.push(&header_bytes("IMAGE", MAX_IMAGE_BODY + 1));
        assert!(matches!(
            d.next(),
            Err(FatalError::BodyTooLarge {
                cap: MAX_IMAGE_BODY,
                ..
            })
        ));
        let mut d = Decoder::new();
        d.push(&header_bytes("IMAGE", MAX_IMAGE_BODY));
        assert_eq!(d.next(), Ok(None));
        let mut d = Decoder::new();
        d.push(&header_bytes("GET_IMAGE", MAX_BODY + 1));
        assert!(matches!(
            d.next(),
            Err(FatalError::BodyTooLarge { cap: MAX_BODY, .. })
        ));
    }

    #[test]
    fn body_capacity_grows_only_with_data() {
        let mut d = Decoder::new();
        d.push(&header_bytes("POINT", 136 * 7000));
        assert_eq!(d.buffer_capacity(), 0);
        d.push(&[0; 1000]);
        assert!(d.buffer_capacity() >= 1000 && d.buffer_capacity() < 136 * 7000);
        for _ in 0..951 {
            d.push(&[0; 1000]);
            assert!(d.buffer_capacity() <= 136 * 7000);
        }
        assert!(d.buffered() <= HEADER_SIZE + 136 * 7000);
    }

    #[test]
    fn garbled_header_is_fatal_after_earlier_results() {
        let good = encode(&message(Content::String(IgtlString::new("x")))).unwrap();
        let mut garbage = good.clone();
        garbage[0] = 0xAB;
        let mut d = Decoder::new();
        d.push(&good);
        d.push(&garbage);
        d.push(&good);
        assert!(matches!(d.next(), Ok(Some(Decoded::Message(_)))));
        let err = d.next().unwrap_err();
        assert!(
            matches!(&err, FatalError::GarbledHeader(s) if s.contains("version 43777")),
            "{err}"
        );
        assert!(d.next().is_err());
        assert_eq!(d.stats().messages, 1);
    }
}
