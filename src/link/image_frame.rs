//! An OpenIGTLink `IMAGE` as a transverse frame in the insertion frame: its IJK-to-world
//! matrix (LPS flipped to RAS, the tracker's reference frame taken as RAS, as 3D Slicer does)
//! mapped through `link.reference_to_insertion`, and its scalars made echo amplitudes. Units: mm.

use glam::DVec3;

use super::frames::Frames;
use super::igtl::{Coordinate, Image, ScalarType};
use crate::scenario::UltrasoundSpec;
use crate::sensing::image::TransverseFrame;

/// The frame in `image`, or why it cannot be one (the message is then dropped and counted).
///
/// A 2D image is a volume with one axis of size 1 (PlusServer sends i × j × 1; pyigtl writes a
/// 2D array as 1 × j × k): its other two axes, in order, are the columns and the rows. Only the
/// first component is read. 8-bit scalars are taken as a log-compressed B-mode display, as
/// scanners send it, and expanded with `ultrasound.dynamic_range_db` (255 = the needle echo);
/// wider scalars are taken as linear amplitudes.
pub fn transverse_frame(
    image: &Image,
    frames: &Frames,
    p: &UltrasoundSpec,
) -> Result<TransverseFrame, String> {
    let axes: Vec<usize> = (0..3).filter(|&a| image.size[a] > 1).collect();
    let (ci, ri) = match axes.as_slice() {
        [c, r] => (*c, *r),
        [_, _, _] => {
            return Err(format!(
                "IMAGE of {:?} voxels is a volume (allowed: a 2D frame, one axis of size 1)",
                image.size
            ));
        }
        _ => {
            return Err(format!(
                "IMAGE of {:?} voxels has fewer than 2 axes longer than 1 (allowed: a 2D frame \
                 of at least 3 × 3 pixels)",
                image.size
            ));
        }
    };
    let (width, height) = (u32::from(image.size[ci]), u32::from(image.size[ri]));
    let m = &image.ijk_to_world;
    let flip = match image.coordinate {
        Coordinate::Ras => DVec3::ONE,
        Coordinate::Lps => DVec3::new(-1.0, -1.0, 1.0),
    };
    let column = |a: usize| DVec3::new(m[0][a], m[1][a], m[2][a]) * flip;
    let col_step = frames.direction_to_insertion(column(ci));
    let row_step = frames.direction_to_insertion(column(ri));
    let origin = frames.to_insertion(column(3));
    // Voxel (i, j, k) is number i + size_i·(j + size_j·k): the stride of each frame axis.
    let strides = [
        1usize,
        usize::from(image.size[0]),
        usize::from(image.size[0]) * usize::from(image.size[1]),
    ];
    let (cs, rs) = (strides[ci], strides[ri]);
    let range = p.dynamic_range_db;
    let reference = p.needle_echo;
    // 8-bit: a table of the 256 expanded amplitudes (one powf per level, not per pixel).
    let expand: Option<Vec<f32>> =
        matches!(image.scalar, ScalarType::U8 | ScalarType::I8).then(|| {
            (0..256)
                .map(|g| {
                    (reference * 10f64.powf(((f64::from(g) / 255.0) * range - range) / 20.0)) as f32
                })
                .collect()
        });
    let mut values = Vec::with_capacity((width * height) as usize);
    for r in 0..height as usize {
        for c in 0..width as usize {
            let raw = image
                .scalar_at(c * cs + r * rs)
                .ok_or("IMAGE voxels end early")?;
            let amplitude = match &expand {
                Some(table) => {
                    let level = if image.scalar == ScalarType::I8 {
                        raw + 128.0
                    } else {
                        raw
                    };
                    table[level.clamp(0.0, 255.0) as usize]
                }
                None => raw.max(0.0) as f32,
            };
            values.push(amplitude);
        }
    }
    let frame = TransverseFrame {
        width,
        height,
        values,
        origin,
        col_step,
        row_step,
    };
    if frame.pixel_of(origin + col_step + row_step).is_none() {
        return Err("IMAGE matrix has parallel or zero pixel axes".into());
    }
    Ok(frame)
}

/// The IMAGE a transverse probe at depth `plane_z` sends for `gray` (the synthetic probe's
/// displayed frame, `p.width` per row), in the insertion frame mapped back to the reference
/// frame: what `needlesteer rig` sends.
pub fn image_of_gray(
    gray: Vec<u8>,
    plane_z: f64,
    p: &UltrasoundSpec,
    frames: &Frames,
) -> Option<Image> {
    let (w, h) = (u16::try_from(p.width).ok()?, u16::try_from(p.height).ok()?);
    let origin = frames.to_reference(DVec3::new(p.x_of(0.0), p.y_of(0.0), plane_z));
    let col = frames.direction_to_reference(DVec3::new(p.pixel, 0.0, 0.0));
    let row = frames.direction_to_reference(DVec3::new(0.0, -p.pixel, 0.0));
    Some(Image::gray8(
        w,
        h,
        gray,
        col.to_array(),
        row.to_array(),
        origin.to_array(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::IDENTITY_4X4;
    use crate::sensing::image::bmode::{PlaneContent, Window, synthesize};

    #[test]
    fn the_synthetic_frame_comes_back_where_it_was_imaged() {
        let p = UltrasoundSpec::default();
        // Reference → insertion: a 90° turn about x and a shift, so the matrix is really used.
        let m = [
            1.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, -1.0, 0.0, //
            0.0, 1.0, 0.0, 10.0, //
            0.0, 0.0, 0.0, 1.0,
        ];
        let frames = Frames::from_row_major(&m).unwrap();
        let content = PlaneContent {
            needle: Some([0.3, 0.5]),
            echogenicity: 1.0,
        };
        let env = synthesize(&p, 1, 0, &content, Window::full(&p));
        let gray = env.to_gray8(&p);
        let img = image_of_gray(gray.clone(), 42.0, &p, &frames).unwrap();
        let f = transverse_frame(&img, &frames, &p).unwrap();
        assert_eq!((f.width, f.height), (p.width, p.height));
        let q = f.point_at(10.0, 20.0);
        assert!(
            (q - DVec3::new(p.x_of(10.0), p.y_of(20.0), 42.0)).length() < 1e-4,
            "{q}"
        );
        // 8-bit expansion inverts the display's log compression (to its quantisation).
        for (i, (&g, &v)) in gray.iter().zip(&f.values).enumerate().step_by(997) {
            if g > 0 && g < 255 {
                let e = env.values[i];
                assert!((v / e - 1.0).abs() < 0.03, "pixel {i}: {v} vs {e}");
            }
        }
    }

    #[test]
    fn lps_16_bit_and_refusals() {
        let p = UltrasoundSpec::default();
        let id = Frames::from_row_major(&IDENTITY_4X4).unwrap();
        let mut img = Image::gray8(
            4,
            3,
            vec![0; 12],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 6.0, 7.0],
        );
        img.coordinate = Coordinate::Lps;
        img.scalar = ScalarType::U16;
        img.data = (0..12u16).flat_map(|v| (v * 100).to_be_bytes()).collect();
        let f = transverse_frame(&img, &id, &p).unwrap();
        assert_eq!(f.origin, DVec3::new(-5.0, -6.0, 7.0));
        assert_eq!(f.col_step, DVec3::new(-1.0, 0.0, 0.0));
        assert_eq!(f.values[5], 500.0, "linear: voxel (1, 1)");
        // pyigtl's 2D layout: size 1 × j × k, the columns along j.
        let mut py = img.clone();
        py.size = [1, 4, 3];
        let f = transverse_frame(&py, &id, &p).unwrap();
        assert_eq!((f.width, f.height), (4, 3));
        assert_eq!(f.values[5], 500.0);
        let mut vol = img.clone();
        vol.size = [2, 2, 3];
        assert!(
            transverse_frame(&vol, &id, &p)
                .unwrap_err()
                .contains("volume")
        );
        let mut line = img.clone();
        line.size = [12, 1, 1];
        assert!(
            transverse_frame(&line, &id, &p)
                .unwrap_err()
                .contains("2D frame")
        );
        let mut flat = img;
        flat.ijk_to_world[1][1] = 0.0;
        flat.ijk_to_world[0][1] = 1.0;
        assert!(
            transverse_frame(&flat, &id, &p)
                .unwrap_err()
                .contains("parallel")
        );
    }
}
