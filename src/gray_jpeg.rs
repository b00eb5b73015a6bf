//! 8-bit gray images as JPEG: how the ultrasound frames are stored in the Rerun stream and in
//! the link journal (speckle is noise, so a lossless format buys nothing but size: a 256 × 256
//! frame is about 60 kB gzip-compressed raw, a fraction of that as JPEG).

/// JPEG quality of the stored ultrasound frames.
pub const QUALITY: u8 = 75;

/// `gray` (`width` per row, row-major) as a JPEG at `quality` (None if it cannot be encoded: a
/// side over 65535 pixels, or fewer pixels than `width` × `height`).
pub fn encode(gray: &[u8], width: u32, height: u32, quality: u8) -> Option<Vec<u8>> {
    let (w, h) = (u16::try_from(width).ok()?, u16::try_from(height).ok()?);
    if (gray.len() as u64) < u64::from(width) * u64::from(height) {
        return None;
    }
    let mut out = Vec::with_capacity(gray.len() / 4);
    jpeg_encoder::Encoder::new(&mut out, quality)
        .encode(gray, w, h, jpeg_encoder::ColorType::Luma)
        .ok()?;
    Some(out)
}

/// A gray JPEG's pixels, row-major, with its width and height; the error says what is wrong
/// (not a JPEG, not one gray channel of 8 bits).
pub fn decode(jpeg: &[u8]) -> Result<(Vec<u8>, u32, u32), String> {
    let mut decoder = jpeg_decoder::Decoder::new(jpeg);
    let pixels = decoder.decode().map_err(|e| format!("not a JPEG: {e}"))?;
    let info = decoder.info().ok_or("a JPEG without a header")?;
    if info.pixel_format != jpeg_decoder::PixelFormat::L8 {
        return Err(format!("a {:?} JPEG, not 8-bit gray", info.pixel_format));
    }
    Ok((pixels, u32::from(info.width), u32::from(info.height)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gray_frame_comes_back_close_and_the_same_size() {
        let (w, h) = (64_u32, 48_u32);
        let gray: Vec<u8> = (0..w * h)
            .map(|i| ((i % w) * 4 + (i / w) % 7) as u8)
            .collect();
        let jpeg = encode(&gray, w, h, QUALITY).expect("encoded");
        assert!(jpeg.len() < gray.len() / 2, "{} bytes", jpeg.len());
        let (back, bw, bh) = decode(&jpeg).expect("decoded");
        assert_eq!((bw, bh, back.len()), (w, h, gray.len()));
        let mean_abs: f64 = gray
            .iter()
            .zip(&back)
            .map(|(&a, &b)| f64::from(a.abs_diff(b)))
            .sum::<f64>()
            / gray.len() as f64;
        assert!(mean_abs < 3.0, "mean |difference| {mean_abs}");
    }

    #[test]
    fn what_is_not_a_gray_jpeg_is_refused_with_a_reason() {
        assert!(encode(&[0; 10], 4, 4, QUALITY).is_none(), "too few pixels");
        assert!(encode(&[0; 4], 70_000, 0, QUALITY).is_none(), "too wide");
        let err = decode(b"not a jpeg").unwrap_err();
        assert!(err.starts_with("not a JPEG"), "{err}");
    }
}
