//! Property tests: encode/decode round trips under random chunking, v2
//! framing, header round trips, and arbitrary input.

use needlesteer::link::igtl::*;
use proptest::prelude::*;

fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        -1.0e6f32..1.0e6f32,
        Just(0.0f32),
        Just(-0.0f32),
        Just(f32::MAX),
        Just(f32::MIN_POSITIVE)
    ]
}

fn ascii(max: usize) -> impl Strategy<Value = String> {
    proptest::collection::vec(0x20u8..0x7f, 0..=max)
        .prop_map(|b| b.into_iter().map(char::from).collect())
}

/// Text without NUL whose UTF-8 encoding fits `max` bytes.
fn field_text(max: usize) -> impl Strategy<Value = String> {
    "[^\u{0}]{0,20}".prop_map(move |s: String| {
        let mut out = String::new();
        for c in s.chars() {
            if out.len() + c.len_utf8() > max {
                break;
            }
            out.push(c);
        }
        out
    })
}

fn content() -> impl Strategy<Value = Content> {
    prop_oneof![
        proptest::array::uniform12(finite())
            .prop_map(|matrix| Content::Transform(Transform { matrix })),
        (
            proptest::array::uniform3(finite()),
            proptest::option::of(proptest::array::uniform4(finite()))
        )
            .prop_map(|(position, quaternion)| Content::Position(Position {
                position,
                quaternion
            })),
        "\\PC{0,40}".prop_map(|s: String| Content::String(IgtlString::new(s))),
        proptest::collection::vec(
            (
                field_text(64),
                field_text(32),
                proptest::array::uniform4(any::<u8>()),
                proptest::array::uniform3(finite()),
                finite(),
                field_text(20),
            )
                .prop_map(|(name, group, rgba, position, diameter, owner)| {
                    PointElement {
                        name,
                        group,
                        rgba,
                        position,
                        diameter,
                        owner,
                    }
                }),
            0..4
        )
        .prop_map(Content::Point),
        (any::<u16>(), any::<u64>(), field_text(20), "[^\u{0}]{0,30}").prop_map(
            |(code, subcode, error_name, message)| Content::Status(Status {
                code,
                subcode,
                error_name,
                message
            })
        ),
    ]
}

fn message() -> impl Strategy<Value = Message> {
    (ascii(20), any::<u64>(), content()).prop_map(|(device_name, ts, content)| Message {
        device_name,
        timestamp: Timestamp(ts),
        content,
    })
}

/// Re-frames a version-1 frame as version 2 with metadata (pyigtl's layout).
fn as_v2(frame: &[u8], metadata: &[(String, String)], message_id: u32) -> Vec<u8> {
    let mut header = Header::parse_slice(frame).unwrap();
    let content = &frame[HEADER_SIZE..];
    let mut meta_header = (metadata.len() as u16).to_be_bytes().to_vec();
    let mut meta = Vec::new();
    for (k, v) in metadata {
        meta_header.extend_from_slice(&(k.len() as u16).to_be_bytes());
        meta_header.extend_from_slice(&106u16.to_be_bytes());
        meta_header.extend_from_slice(&(v.len() as u32).to_be_bytes());
        meta.extend_from_slice(k.as_bytes());
        meta.extend_from_slice(v.as_bytes());
    }
    let mut body = Vec::new();
    body.extend_from_slice(&12u16.to_be_bytes());
    body.extend_from_slice(&(meta_header.len() as u16).to_be_bytes());
    body.extend_from_slice(&(meta.len() as u32).to_be_bytes());
    body.extend_from_slice(&message_id.to_be_bytes());
    body.extend_from_slice(content);
    body.extend_from_slice(&meta_header);
    body.extend_from_slice(&meta);
    header.version = 2;
    header.body_size = body.len() as u64;
    header.crc = crc64(&body);
    let mut out = Vec::new();
    header.write(&mut out);
    out.extend_from_slice(&body);
    out
}

/// Pushes `stream` split at `cuts` (positions taken modulo the length) and
/// collects every result.
fn decode_chunked(stream: &[u8], cuts: &[usize]) -> (Vec<Decoded>, Decoder) {
    let mut points: Vec<usize> = cuts.iter().map(|c| c % (stream.len() + 1)).collect();
    points.push(0);
    points.push(stream.len());
    points.sort_unstable();
    let mut d = Decoder::new();
    let mut out = Vec::new();
    for w in points.windows(2) {
        d.push(&stream[w[0]..w[1]]);
        assert!(d.buffered() <= HEADER_SIZE + MAX_BODY as usize);
        while let Ok(Some(item)) = d.next() {
            out.push(item);
        }
    }
    (out, d)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn round_trip_under_random_chunking(
        msgs in proptest::collection::vec(message(), 1..6),
        cuts in proptest::collection::vec(any::<usize>(), 0..20),
    ) {
        let stream: Vec<u8> = msgs.iter().flat_map(|m| encode(m).unwrap()).collect();
        let (got, d) = decode_chunked(&stream, &cuts);
        let expected: Vec<Decoded> = msgs.into_iter().map(Decoded::Message).collect();
        prop_assert_eq!(got, expected);
        prop_assert_eq!(d.buffered(), 0);
        prop_assert_eq!(d.stats().bytes, stream.len() as u64);
    }

    #[test]
    fn v2_framing_decodes_like_v1(
        msg in message(),
        metadata in proptest::collection::vec((ascii(10), "\\PC{0,10}"), 0..4),
        message_id in any::<u32>(),
        cuts in proptest::collection::vec(any::<usize>(), 0..8),
    ) {
        let v2 = as_v2(&encode(&msg).unwrap(), &metadata, message_id);
        let parts = split_body(2, &v2[HEADER_SIZE..]).unwrap();
        prop_assert_eq!(parts.extended_header.unwrap().message_id, message_id);
        let got: Vec<_> = parts.metadata.into_iter().map(|e| (e.key, e.value)).collect();
        prop_assert_eq!(got, metadata);
        let (decoded, _) = decode_chunked(&v2, &cuts);
        prop_assert_eq!(decoded, vec![Decoded::Message(msg)]);
    }

    #[test]
    fn header_round_trip(
        version in 1u16..=2,
        type_name in ascii(12).prop_filter("non-empty", |s| !s.is_empty()),
        device_name in ascii(20),
        ts in any::<u64>(), body_size in any::<u64>(), crc in any::<u64>(),
    ) {
        let h = Header { version, type_name, device_name, timestamp: Timestamp(ts), body_size, crc };
        let mut out = Vec::new();
        h.write(&mut out);
        prop_assert_eq!(out.len(), HEADER_SIZE);
        prop_assert_eq!(Header::parse_slice(&out).unwrap(), h);
    }

    #[test]
    fn timestamp_secs_round_trip(secs in 0.0f64..4.0e9) {
        let t = Timestamp::from_secs_f64(secs);
        prop_assert!((t.as_secs_f64() - secs).abs() < 1e-6);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        cuts in proptest::collection::vec(any::<usize>(), 0..10),
    ) {
        let _ = decode_chunked(&bytes, &cuts);
        let _ = Header::parse_slice(&bytes);
        let _ = split_body(2, &bytes);
        for t in SUPPORTED_TYPES {
            let _ = Content::decode(t, &bytes);
        }
    }

    #[test]
    fn arbitrary_bytes_after_valid_header_prefix(
        version in 1u16..=2,
        type_idx in 0usize..SUPPORTED_TYPES.len(),
        body in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        // Correct CRC, random content: never a panic, always exactly one result.
        let header = Header {
            version,
            type_name: SUPPORTED_TYPES[type_idx].into(),
            device_name: "fuzz".into(),
            timestamp: Timestamp::ZERO,
            body_size: body.len() as u64,
            crc: crc64(&body),
        };
        let mut frame = Vec::new();
        header.write(&mut frame);
        frame.extend_from_slice(&body);
        let (out, d) = decode_chunked(&frame, &[]);
        prop_assert_eq!(out.len(), 1);
        prop_assert_eq!(d.stats().crc_mismatch, 0);
    }
}
