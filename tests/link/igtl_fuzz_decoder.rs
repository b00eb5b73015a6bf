//! Seeded fuzz test: valid, mutated, truncated, random-header and garbage
//! frames fed through `Decoder` in random chunk sizes. Checks that nothing
//! panics and that memory stays within the documented bound.

use needlesteer::link::igtl::*;

/// SplitMix64: small, fast, deterministic.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
    fn usize(&mut self, n: usize) -> usize {
        self.below(n as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next_u64() as u8).collect()
    }
    fn f32(&mut self) -> f32 {
        if self.chance(2) {
            match self.below(4) {
                0 => f32::NAN,
                1 => f32::INFINITY,
                2 => f32::NEG_INFINITY,
                // Any bit pattern: subnormals, huge values, the odd NaN.
                _ => f32::from_bits(self.next_u64() as u32),
            }
        } else {
            (self.below(2_000_000) as f32 - 1_000_000.0) / 1000.0
        }
    }
    fn text(&mut self, max: usize) -> String {
        let n = self.usize(max + 1);
        (0..n)
            .map(|_| char::from(b' ' + self.below(95) as u8))
            .collect()
    }
}

fn random_content(rng: &mut Rng) -> Content {
    match rng.below(5) {
        0 => Content::Transform(Transform {
            matrix: std::array::from_fn(|_| rng.f32()),
        }),
        1 => Content::Position(Position {
            position: std::array::from_fn(|_| rng.f32()),
            quaternion: rng.chance(50).then(|| std::array::from_fn(|_| rng.f32())),
        }),
        2 => Content::String(IgtlString::new(rng.text(80))),
        3 => Content::Point(
            (0..rng.usize(4))
                .map(|_| PointElement {
                    name: rng.text(64),
                    group: rng.text(32),
                    rgba: [rng.next_u64() as u8, 1, 2, 3],
                    position: std::array::from_fn(|_| rng.f32()),
                    diameter: rng.f32(),
                    owner: rng.text(20),
                })
                .collect(),
        ),
        _ => Content::Status(Status {
            code: rng.below(20) as u16,
            subcode: rng.next_u64(),
            error_name: rng.text(20),
            message: rng.text(40),
        }),
    }
}

/// A valid frame, header version 1 or 2 (with random metadata).
fn valid_frame(rng: &mut Rng) -> Vec<u8> {
    let content = random_content(rng);
    let Ok(body) = encode_content(&content) else {
        // Non-finite values are refused by the encoder; send them raw instead.
        let raw = rng.bytes(48);
        return encode_raw("TRANSFORM", "raw", Timestamp::ZERO, &raw).unwrap();
    };
    let device = rng.text(20);
    if rng.chance(70) {
        return encode_raw(
            content.type_name(),
            &device,
            Timestamp(rng.next_u64()),
            &body,
        )
        .unwrap();
    }
    let mut meta_header = Vec::new();
    let mut meta = Vec::new();
    let count = rng.usize(3);
    meta_header.extend_from_slice(&(count as u16).to_be_bytes());
    for _ in 0..count {
        let (k, v) = (rng.text(8), rng.text(12));
        meta_header.extend_from_slice(&(k.len() as u16).to_be_bytes());
        meta_header.extend_from_slice(&3u16.to_be_bytes());
        meta_header.extend_from_slice(&(v.len() as u32).to_be_bytes());
        meta.extend_from_slice(k.as_bytes());
        meta.extend_from_slice(v.as_bytes());
    }
    let mut v2 = Vec::new();
    v2.extend_from_slice(&12u16.to_be_bytes());
    v2.extend_from_slice(&(meta_header.len() as u16).to_be_bytes());
    v2.extend_from_slice(&(meta.len() as u32).to_be_bytes());
    v2.extend_from_slice(&(rng.next_u64() as u32).to_be_bytes());
    v2.extend_from_slice(&body);
    v2.extend_from_slice(&meta_header);
    v2.extend_from_slice(&meta);
    let header = Header {
        version: 2,
        type_name: content.type_name().into(),
        device_name: device,
        timestamp: Timestamp(rng.next_u64()),
        body_size: v2.len() as u64,
        crc: crc64(&v2),
    };
    let mut out = Vec::new();
    header.write(&mut out);
    out.extend_from_slice(&v2);
    out
}

const TYPES: [&str; 12] = [
    "TRANSFORM",
    "POSITION",
    "STRING",
    "POINT",
    "STATUS",
    "IMAGE",
    "GET_IMAGE",
    "STT_TDATA",
    "CAPABILITY",
    "QTDATA",
    "NDARRAY",
    "BIND",
];

/// A header with random fields (mostly plausible) and a random-length body.
fn random_header_frame(rng: &mut Rng) -> Vec<u8> {
    let body_size = match rng.below(100) {
        0..=79 => rng.below(300),
        80..=94 => rng.below(5000),
        95..=97 => rng.below(MAX_BODY + 2),
        98 => rng.below(MAX_IMAGE_BODY + 2),
        _ => rng.next_u64(),
    };
    let header = Header {
        version: if rng.chance(90) {
            1 + rng.below(2) as u16
        } else {
            rng.next_u64() as u16
        },
        type_name: TYPES[rng.usize(TYPES.len())].into(),
        device_name: rng.text(20),
        timestamp: Timestamp(rng.next_u64()),
        body_size,
        crc: rng.next_u64(),
    };
    let mut out = Vec::new();
    header.write(&mut out);
    let len = if rng.chance(80) {
        body_size.min(4000) as usize
    } else {
        rng.usize(300)
    };
    out.extend(rng.bytes(len));
    out
}

/// A correctly framed (valid CRC) supported type with a random body, as
/// version 1 or 2: mostly malformed content or inconsistent v2 sizes.
fn random_body_frame(rng: &mut Rng) -> Vec<u8> {
    let len = rng.usize(200);
    let mut body = rng.bytes(len);
    if rng.chance(50) && body.len() >= 12 {
        // Plausible extended header with random section sizes.
        body[0..2].copy_from_slice(&12u16.to_be_bytes());
        body[2..4].copy_from_slice(&(rng.below(40) as u16).to_be_bytes());
        body[4..8].copy_from_slice(&(rng.below(40) as u32).to_be_bytes());
    }
    let header = Header {
        version: 1 + rng.below(2) as u16,
        type_name: TYPES[rng.usize(5)].into(),
        device_name: rng.text(20),
        timestamp: Timestamp(rng.next_u64()),
        body_size: body.len() as u64,
        crc: crc64(&body),
    };
    let mut out = Vec::new();
    header.write(&mut out);
    out.extend_from_slice(&body);
    out
}

fn random_frame(rng: &mut Rng) -> Vec<u8> {
    match rng.below(100) {
        0..=51 => valid_frame(rng),
        52..=59 => random_body_frame(rng),
        60..=74 => {
            let mut f = valid_frame(rng);
            for _ in 0..1 + rng.usize(4) {
                let i = rng.usize(f.len());
                f[i] ^= 1 << rng.below(8);
            }
            f
        }
        75..=78 => {
            let mut f = valid_frame(rng);
            f.truncate(rng.usize(f.len()));
            f
        }
        79..=94 => random_header_frame(rng),
        _ => {
            let n = rng.usize(200);
            rng.bytes(n)
        }
    }
}

fn add(total: &mut DecodeStats, s: &DecodeStats) {
    total.messages += s.messages;
    total.crc_mismatch += s.crc_mismatch;
    total.malformed += s.malformed;
    total.non_finite += s.non_finite;
    total.unknown_type += s.unknown_type;
    total.bytes += s.bytes;
}

/// Each "connection" carries 1-20 random frames in random chunk sizes. After
/// a fatal error the rest of the connection is still pushed (the failed
/// decoder must discard it), then a fresh decoder takes the next connection.
#[test]
fn fuzz_random_and_mutated_frames() {
    const FRAMES: usize = 200_000;
    let mut rng = Rng(0x5EED_1A7E_0001);
    let (mut frames, mut results, mut fatals, mut pushed) = (0usize, 0u64, 0u64, 0u64);
    let mut total = DecodeStats::default();
    let mut stream = Vec::new();
    while frames < FRAMES {
        stream.clear();
        let n = 1 + rng.usize(20);
        for _ in 0..n {
            stream.extend(random_frame(&mut rng));
        }
        frames += n;
        let mut decoder = Decoder::new();
        let mut failed = false;
        let mut rest = stream.as_slice();
        while !rest.is_empty() {
            let max = if rng.chance(5) { 65_536 } else { 1500 };
            let len = (1 + rng.usize(max)).min(rest.len());
            let (chunk, tail) = rest.split_at(len);
            rest = tail;
            decoder.push(chunk);
            pushed += len as u64;
            // IMAGE bodies are stored up to their own cap; every other type's up to MAX_BODY.
            assert!(
                decoder.buffered() <= HEADER_SIZE + MAX_IMAGE_BODY as usize,
                "{}",
                decoder.buffered()
            );
            assert!(decoder.buffer_capacity() <= MAX_IMAGE_BODY as usize);
            loop {
                match decoder.next() {
                    Ok(Some(_)) => results += 1,
                    Ok(None) => break,
                    Err(_) => {
                        if !failed {
                            fatals += 1;
                            failed = true;
                        }
                        assert_eq!(decoder.buffered(), 0);
                        assert_eq!(decoder.queued(), 0);
                        break;
                    }
                }
            }
        }
        add(&mut total, decoder.stats());
    }
    let counted = total.messages
        + total.crc_mismatch
        + total.malformed
        + total.non_finite
        + total.unknown_type;
    println!(
        "{frames} frames, {pushed} bytes pushed: {results} results, {fatals} fatal, {total:?}"
    );
    assert_eq!(counted, results, "every result is counted exactly once");
    assert!(total.bytes <= pushed);
    // Every kind of outcome was exercised.
    assert!(total.messages > 20_000, "{total:?}");
    assert!(
        total.crc_mismatch > 1_000 && total.malformed > 100 && total.non_finite > 50,
        "{total:?}"
    );
    assert!(
        total.unknown_type > 1_000 && fatals > 1_000,
        "{total:?} {fatals}"
    );
}

#[test]
fn huge_stream_after_oversize_header_allocates_nothing() {
    let mut header = Vec::new();
    Header {
        version: 1,
        type_name: "TRANSFORM".into(),
        device_name: "evil".into(),
        timestamp: Timestamp::ZERO,
        body_size: 70_000_000,
        crc: 0,
    }
    .write(&mut header);
    // One push of header + 96 MiB in a single slice, then more.
    let mut stream = header;
    stream.resize(HEADER_SIZE + (96 << 20), 0xAA);
    let mut d = Decoder::new();
    d.push(&stream);
    d.push(&stream);
    assert_eq!(d.buffered(), 0);
    assert_eq!(d.buffer_capacity(), 0);
    assert_eq!(d.queued(), 0);
    assert!(matches!(
        d.next(),
        Err(FatalError::BodyTooLarge {
            size: 70_000_000,
            cap: MAX_BODY,
            ..
        })
    ));
}

#[test]
fn large_valid_bodies_stay_within_bound() {
    // A POINT list just under the cap, fed in 64 KiB chunks.
    let points: Vec<_> = (0..(MAX_BODY as usize / PointElement::SIZE))
        .map(|i| PointElement {
            name: format!("p{i}"),
            group: String::new(),
            rgba: [0; 4],
            position: [i as f32, 0.0, 0.0],
            diameter: 1.0,
            owner: String::new(),
        })
        .collect();
    let n = points.len();
    let msg = Message {
        device_name: "big".into(),
        timestamp: Timestamp::ZERO,
        content: Content::Point(points),
    };
    let bytes = encode(&msg).unwrap();
    let mut d = Decoder::new();
    for chunk in bytes.chunks(65_536) {
        d.push(chunk);
        assert!(d.buffered() <= HEADER_SIZE + MAX_BODY as usize);
        assert!(d.buffer_capacity() <= MAX_BODY as usize);
    }
    match d.next().unwrap() {
        Some(Decoded::Message(m)) => {
            let Content::Point(p) = m.content else {
                panic!()
            };
            assert_eq!(p.len(), n);
        }
        other => panic!("{other:?}"),
    }
}
