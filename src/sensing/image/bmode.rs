//! Image formation of a transverse B-mode frame: fully developed speckle (complex Gaussian
//! scatterers through a separable Gaussian point-spread function, seeded per pixel so a window
//! of the image is bit-identical to the same window of the whole image), attenuation with axial
//! depth, and the needle's cross-section as a bright echo from its top surface with a
//! reverberation tail away from the probe. Amplitudes are relative to the mean tissue echo.

use crate::scenario::UltrasoundSpec;

/// Outer radius of an 18 G needle, mm (1.27 mm outer diameter).
pub const NEEDLE_RADIUS: f64 = 0.635;

/// The receiver's electronic noise floor, relative to the mean tissue echo at the probe face:
/// after time-gain compensation it is what grows with depth.
pub const NOISE_FLOOR: f64 = 0.03;

/// Mean of a Rayleigh envelope of unit power (√π / 2).
const RAYLEIGH_MEAN: f64 = 0.886_226_925_452_758;

/// A rectangle of pixels: columns `col0..col0 + width`, rows `row0..row0 + height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First column.
    pub col0: u32,
    /// First row.
    pub row0: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Window {
    /// The whole image of `p`.
    pub fn full(p: &UltrasoundSpec) -> Self {
        Self {
            col0: 0,
            row0: 0,
            width: p.width,
            height: p.height,
        }
    }

    /// The window of half size `half` mm around (x, y), clipped to the image (None if it
    /// misses the image entirely).
    pub fn around(p: &UltrasoundSpec, x: f64, y: f64, half: f64) -> Option<Self> {
        let (c, r, h) = (p.col_of(x), p.row_of(y), half / p.pixel);
        let clip = |a: f64, n: u32| a.clamp(0.0, n as f64) as u32;
        let (c0, c1) = (
            clip((c - h).floor(), p.width),
            clip((c + h).ceil() + 1.0, p.width),
        );
        let (r0, r1) = (
            clip((r - h).floor(), p.height),
            clip((r + h).ceil() + 1.0, p.height),
        );
        (c1 > c0 && r1 > r0).then_some(Self {
            col0: c0,
            row0: r0,
            width: c1 - c0,
            height: r1 - r0,
        })
    }

    /// Pixels in the window.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True for a window without pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One frame's envelope after time-gain compensation (linear amplitude, 1 = the mean tissue
/// echo of 15 % gelatin) over a window of the image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Which pixels.
    pub window: Window,
    /// Amplitudes, `window.width` per row.
    pub values: Vec<f32>,
}

impl Envelope {
    /// The amplitude at image pixel (`col`, `row`), if inside the window.
    pub fn at(&self, col: u32, row: u32) -> Option<f32> {
        let w = self.window;
        (col >= w.col0 && row >= w.row0 && col < w.col0 + w.width && row < w.row0 + w.height)
            .then(|| self.values[((row - w.row0) * w.width + (col - w.col0)) as usize])
    }

    /// The part of this envelope inside `window` (which must lie within it).
    pub fn crop(&self, window: Window) -> Envelope {
        let mut values = Vec::with_capacity(window.len());
        for r in window.row0..window.row0 + window.height {
            for c in window.col0..window.col0 + window.width {
                values.push(self.at(c, r).unwrap_or(0.0));
            }
        }
        Envelope { window, values }
    }

    /// The log-compressed 8-bit image shown to the clinician (`dynamic_range_db` below the
    /// needle echo's level is black).
    pub fn to_gray8(&self, p: &UltrasoundSpec) -> Vec<u8> {
        log_compress(&self.values, p)
    }
}

/// Echo amplitudes as the log-compressed 8-bit display (`dynamic_range_db` below the needle
/// echo's level is black).
pub fn log_compress(values: &[f32], p: &UltrasoundSpec) -> Vec<u8> {
    let reference = p.needle_echo as f32;
    let range = p.dynamic_range_db as f32;
    values
        .iter()
        .map(|&e| {
            let db = 20.0 * (e.max(1e-6) / reference).log10();
            (255.0 * ((db + range) / range).clamp(0.0, 1.0)).round() as u8
        })
        .collect()
}

/// What is in the image plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneContent {
    /// Centre (x, y) of the needle's cross-section, mm; `None` where the plane is past the tip.
    pub needle: Option<[f64; 2]>,
    /// Echogenicity of the tissue layer at the plane (1 = gelatin 15 %).
    pub echogenicity: f64,
}

/// The 64-bit mix of SplitMix64: a counter-based generator, so pixel (r, c) of frame f gets
/// the same scatterer whichever window is synthesised.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key of image row `row` of frame `frame` (speckle realisation `seed`).
fn row_key(seed: u64, frame: u64, row: i64) -> u64 {
    mix(seed ^ mix(frame ^ mix(row as u64)))
}

/// The random draw of column `col` in the row of `key`: 64 bits, the same whichever window is
/// synthesised.
fn pixel_hash(key: u64, col: i64) -> u64 {
    mix(key ^ (col as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// √(3/2) / 2^15: scales a signed 16-bit draw to a uniform part of variance ½.
const UNIFORM_SCALE: f32 = 1.224_744_9 / 32_768.0;

/// Two independent zero-mean parts of variance ½ from 32 bits of `h`. Uniform, not Gaussian:
/// the point-spread function sums over a hundred scatterers per pixel, so the field it makes
/// is Gaussian all the same (and the envelope Rayleigh, tested), without a logarithm or a sine
/// per scatterer.
fn uniform_pair(h: u32) -> (f32, f32) {
    let a = (h & 0xFFFF) as i32 - 32_768;
    let b = (h >> 16) as i32 - 32_768;
    (a as f32 * UNIFORM_SCALE, b as f32 * UNIFORM_SCALE)
}

/// A normalised Gaussian kernel of σ `sigma_px` pixels (Σ k² = 1, so speckle keeps unit power).
fn kernel(sigma_px: f64) -> Vec<f32> {
    let half = (2.5 * sigma_px).ceil().max(1.0) as i64;
    let k: Vec<f64> = (-half..=half)
        .map(|i| (-(i as f64).powi(2) / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let norm = k.iter().map(|v| v * v).sum::<f64>().sqrt();
    k.iter().map(|v| (v / norm) as f32).collect()
}

/// Synthesise the envelope of frame `frame` (speckle realisation `seed`) over `window`.
pub fn synthesize(
    p: &UltrasoundSpec,
    seed: u64,
    frame: u64,
    content: &PlaneContent,
    window: Window,
) -> Envelope {
    let kl = kernel(p.psf_lateral / p.pixel);
    let ka = kernel(p.psf_axial / p.pixel);
    let (hl, ha) = (kl.len() / 2, ka.len() / 2);
    let (w, h) = (window.width as usize, window.height as usize);
    let (c0, r0) = (window.col0 as i64, window.row0 as i64);
    // Scatterers over the window plus the kernel margins (real and imaginary parts apart, so
    // the convolutions vectorise), convolved laterally then axially. Each pixel sums its taps
    // in the same order whatever the window, so a window equals the crop of the whole.
    let (mw, mh) = (w + 2 * hl, h + 2 * ha);
    let mut raw_re = vec![0.0f32; mw * mh];
    let mut raw_im = vec![0.0f32; mw * mh];
    let mut noise_bits = vec![0u32; w * h];
    for r in 0..mh {
        let row = r0 - ha as i64 + r as i64;
        let key = row_key(seed, frame, row);
        for c in 0..mw {
            let hash = pixel_hash(key, c0 - hl as i64 + c as i64);
            let (a, b) = uniform_pair(hash as u32);
            raw_re[r * mw + c] = a;
            raw_im[r * mw + c] = b;
            if r >= ha && r < ha + h && c >= hl && c < hl + w {
                noise_bits[(r - ha) * w + c - hl] = (hash >> 32) as u32;
            }
        }
    }
    let mut lat_re = vec![0.0f32; w * mh];
    let mut lat_im = vec![0.0f32; w * mh];
    for r in 0..mh {
        let (out_re, out_im) = (
            &mut lat_re[r * w..(r + 1) * w],
            &mut lat_im[r * w..(r + 1) * w],
        );
        for (i, &k) in kl.iter().enumerate() {
            let (in_re, in_im) = (
                &raw_re[r * mw + i..r * mw + i + w],
                &raw_im[r * mw + i..r * mw + i + w],
            );
            for c in 0..w {
                out_re[c] += k * in_re[c];
                out_im[c] += k * in_im[c];
            }
        }
    }
    let amplitude = (content.echogenicity / RAYLEIGH_MEAN) as f32;
    let floor = (NOISE_FLOOR / RAYLEIGH_MEAN) as f32;
    // The needle's echo is separable: a lateral profile per column times an axial one per row.
    // Laterally, the part of the round top surface that reflects back to the probe (about a
    // radius wide) spread by the PSF.
    let lateral_width = (p.psf_lateral.powi(2) + (0.5 * NEEDLE_RADIUS).powi(2)).sqrt();
    let needle_lateral: Vec<f32> = (0..w)
        .map(|c| {
            content.needle.map_or(0.0, |[nx, _]| {
                let dx = (p.x_of((c0 + c as i64) as f64) - nx) / lateral_width;
                (-0.5 * dx * dx).exp() as f32
            })
        })
        .collect();
    let mut values = vec![0.0f32; w * h];
    let (mut acc_re, mut acc_im) = (vec![0.0f32; w], vec![0.0f32; w]);
    for r in 0..h {
        let row = r0 + r as i64;
        let depth = (row as f64 + 0.5) * p.pixel;
        // Round-trip attenuation, undone by the scanner's time-gain compensation, which
        // amplifies the (unattenuated) electronic noise with it.
        let atten = 10f64.powf(-p.attenuation_db_per_mm * depth / 20.0) as f32;
        let gain = 1.0 / atten;
        let needle_axial = content
            .needle
            .map_or(0.0, |[_, ny]| needle_axial(p, ny, p.y_of(row as f64)));
        acc_re.fill(0.0);
        acc_im.fill(0.0);
        for (i, &k) in ka.iter().enumerate() {
            let (in_re, in_im) = (
                &lat_re[(r + i) * w..(r + i + 1) * w],
                &lat_im[(r + i) * w..(r + i + 1) * w],
            );
            for c in 0..w {
                acc_re[c] += k * in_re[c];
                acc_im[c] += k * in_im[c];
            }
        }
        let out = &mut values[r * w..(r + 1) * w];
        for c in 0..w {
            let (re, im) = (acc_re[c], acc_im[c]);
            let tissue = amplitude * (re * re + im * im).sqrt();
            let needle = needle_axial * needle_lateral[c];
            // The electronic noise: the other 32 bits of this pixel's draw (no PSF).
            let (na, nb) = uniform_pair(noise_bits[r * w + c]);
            let noise = floor * (na * na + nb * nb).sqrt();
            let signal = atten * atten * (tissue * tissue + needle * needle);
            out[c] = gain * (signal + noise * noise).sqrt();
        }
    }
    Envelope { window, values }
}

/// The axial profile of the needle's echo at deflection `y` for a cross-section centred at
/// `ny`: its top surface (facing the probe) and the reverberations behind it, each shaped by
/// the PSF (times the lateral profile, the echo's amplitude).
fn needle_axial(p: &UltrasoundSpec, ny: f64, y: f64) -> f32 {
    let top = ny + NEEDLE_RADIUS;
    let mut a = p.needle_echo;
    let mut sum = 0.0;
    let mut k = 0;
    while a > 0.02 * p.needle_echo && k < 16 {
        let dy = (y - (top - k as f64 * p.reverberation_spacing)) / p.psf_axial;
        if dy.abs() < 6.0 {
            sum += a * (-0.5 * dy * dy).exp();
        }
        a *= p.reverberation_decay;
        k += 1;
    }
    sum as f32
}

/// Where the echo of a needle centred at `y` peaks (its top surface), mm.
pub fn echo_y(y: f64) -> f64 {
    y + NEEDLE_RADIUS
}

/// Echogenicity of a tissue layer from its name (relative to 15 % gelatin): stiffer gelatin
/// scatters a little more, biological tissue (pork, muscle) about twice as much. A guess in
/// the absence of measured backscatter for the paper's phantoms.
pub fn echogenicity(layer_name: &str) -> f64 {
    let n = layer_name.to_ascii_lowercase();
    if n.contains("pork") || n.contains("bio") || n.contains("muscle") || n.contains("tissue") {
        2.0
    } else if n.contains("20") || n.contains("stiff") {
        1.3
    } else {
        1.0
    }
}
