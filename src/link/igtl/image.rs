//! IMAGE content: a 2D or 3D image with its voxel-to-world matrix (OpenIGTLink image header
//! version 1, as PlusServer, the C++ library and pyigtl write it).
//!
//! ```text
//! u16 version (1)  u8 components  u8 scalar type  u8 endian (1 big, 2 little)
//! u8 coordinate (1 RAS, 2 LPS)  u16 size[3] (i, j, k)
//! f32 t[3] s[3] n[3]   the i, j, k axes in world units (direction × spacing)
//! f32 p[3]             the world position of the image's centre, M·((size − 1) / 2)
//! u16 subvolume offset[3]  u16 subvolume size[3]
//! voxels of the subvolume, i fastest, components interleaved, in the declared endianness
//! ```

use super::errors::ContentError;
use super::wire::{Reader, put_f32s};

/// Size of the image header that precedes the voxels, bytes.
pub const IMAGE_HEADER_SIZE: usize = 72;

/// The scalar types of IMAGE voxels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarType {
    /// `int8` (2).
    I8,
    /// `uint8` (3).
    U8,
    /// `int16` (4).
    I16,
    /// `uint16` (5).
    U16,
    /// `int32` (6).
    I32,
    /// `uint32` (7).
    U32,
    /// `float32` (10).
    F32,
    /// `float64` (11).
    F64,
}

impl ScalarType {
    /// From the wire code; `None` for an unknown code.
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            2 => Self::I8,
            3 => Self::U8,
            4 => Self::I16,
            5 => Self::U16,
            6 => Self::I32,
            7 => Self::U32,
            10 => Self::F32,
            11 => Self::F64,
            _ => return None,
        })
    }

    /// The wire code.
    pub fn code(self) -> u8 {
        match self {
            Self::I8 => 2,
            Self::U8 => 3,
            Self::I16 => 4,
            Self::U16 => 5,
            Self::I32 => 6,
            Self::U32 => 7,
            Self::F32 => 10,
            Self::F64 => 11,
        }
    }

    /// Bytes per scalar.
    pub fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

/// The world frame an IMAGE's matrix maps into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coordinate {
    /// Right-anterior-superior (1).
    Ras,
    /// Left-posterior-superior (2; pyigtl's default).
    Lps,
}

/// IMAGE content. Only whole images are modelled: a subvolume other than the whole image is
/// refused on decoding, as pyigtl does.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Scalars per voxel (1 for a B-mode frame).
    pub components: u8,
    /// Scalar type of the voxels.
    pub scalar: ScalarType,
    /// Whether the voxels are big-endian (the header's numbers always are).
    pub big_endian: bool,
    /// The world frame of [`Self::ijk_to_world`].
    pub coordinate: Coordinate,
    /// Voxels along i, j, k.
    pub size: [u16; 3],
    /// Row-major 3×4 map from voxel indices (i, j, k, 1) to world millimetres: columns i, j,
    /// k axes (direction × spacing), then the world position of voxel (0, 0, 0).
    pub ijk_to_world: [[f64; 4]; 3],
    /// The voxels as sent, `size` product × components × scalar size bytes.
    pub data: Vec<u8>,
}

fn field(field: &'static str, value: u64, allowed: &'static str) -> ContentError {
    ContentError::ImageField {
        field,
        value,
        allowed,
    }
}

impl Image {
    /// A single-component 8-bit frame of `width` × `height` pixels (rows of `width`), with
    /// its i (column) and j (row) axes and the world position of pixel (0, 0), in RAS.
    pub fn gray8(
        width: u16,
        height: u16,
        pixels: Vec<u8>,
        column_axis: [f64; 3],
        row_axis: [f64; 3],
        origin: [f64; 3],
    ) -> Self {
        // The k axis: the plane's normal, as long as the mean pixel size (a slice thickness).
        let n = cross(column_axis, row_axis);
        let len = n.iter().map(|v| v * v).sum::<f64>().sqrt();
        let slice = len.sqrt();
        let k = if len > 0.0 {
            n.map(|v| v / len * slice)
        } else {
            [0.0, 0.0, 1.0]
        };
        let ([cx, cy, cz], [rx, ry, rz], [kx, ky, kz], [ox, oy, oz]) =
            (column_axis, row_axis, k, origin);
        let m = [[cx, rx, kx, ox], [cy, ry, ky, oy], [cz, rz, kz, oz]];
        Self {
            components: 1,
            scalar: ScalarType::U8,
            big_endian: true,
            coordinate: Coordinate::Ras,
            size: [width, height, 1],
            ijk_to_world: m,
            data: pixels,
        }
    }

    /// Voxel count (the product of `size`).
    pub fn voxels(&self) -> usize {
        self.size.iter().map(|&s| usize::from(s)).product()
    }

    /// The bytes the voxels must take.
    fn expected_data_len(&self) -> usize {
        self.voxels() * usize::from(self.components) * self.scalar.size()
    }

    /// The first component of voxel number `index` (i fastest) as f64; `None` out of range.
    pub fn scalar_at(&self, index: usize) -> Option<f64> {
        let size = self.scalar.size();
        let at = index
            .checked_mul(usize::from(self.components))?
            .checked_mul(size)?;
        let b = self.data.get(at..at.checked_add(size)?)?;
        let be = self.big_endian;
        macro_rules! read {
            ($t:ty, $n:literal) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(b);
                if be {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        Some(match self.scalar {
            ScalarType::I8 => f64::from(read!(i8, 1)),
            ScalarType::U8 => f64::from(read!(u8, 1)),
            ScalarType::I16 => f64::from(read!(i16, 2)),
            ScalarType::U16 => f64::from(read!(u16, 2)),
            ScalarType::I32 => f64::from(read!(i32, 4)),
            ScalarType::U32 => f64::from(read!(u32, 4)),
            ScalarType::F32 => f64::from(read!(f32, 4)),
            ScalarType::F64 => read!(f64, 8),
        })
    }

    /// Decodes IMAGE content.
    pub(super) fn decode(content: &[u8]) -> Result<Self, ContentError> {
        let short = || ContentError::WrongSize {
            type_name: "IMAGE",
            size: content.len(),
            allowed: "72 header bytes and the voxels",
        };
        let mut r = Reader::new(content);
        let version = r.u16().ok_or_else(short)?;
        if version != 1 {
            return Err(field("image header version", version.into(), "1"));
        }
        let head: [u8; 4] = r.array().ok_or_else(short)?;
        let [components, scalar, endian, coordinate] = head;
        if components == 0 {
            return Err(field("components", 0, "1 to 255"));
        }
        let scalar = ScalarType::from_code(scalar)
            .ok_or_else(|| field("scalar type", scalar.into(), "2-7, 10 or 11"))?;
        let big_endian = match endian {
            1 => true,
            2 => false,
            e => return Err(field("endian", e.into(), "1 (big) or 2 (little)")),
        };
        let coordinate = match coordinate {
            1 => Coordinate::Ras,
            2 => Coordinate::Lps,
            c => return Err(field("coordinate", c.into(), "1 (RAS) or 2 (LPS)")),
        };
        let mut size = [0u16; 3];
        for v in &mut size {
            *v = r.u16().ok_or_else(short)?;
        }
        if let Some(&s) = size.iter().find(|&&s| s == 0) {
            return Err(field("size", s.into(), "1 to 65535 per axis"));
        }
        let m = r.f32s::<12>().ok_or_else(short)?;
        if m.iter().any(|v| !v.is_finite()) {
            return Err(ContentError::NonFinite { type_name: "IMAGE" });
        }
        let mut sub = [0u16; 6];
        for v in &mut sub {
            *v = r.u16().ok_or_else(short)?;
        }
        let [o0, o1, o2, s0, s1, s2] = sub;
        if [o0, o1, o2] != [0; 3] || [s0, s1, s2] != size {
            return Err(ContentError::ImageSubvolume {
                offset: [o0, o1, o2],
                size: [s0, s1, s2],
                image: size,
            });
        }
        // Columns t, s, n scaled by spacing; p is the centre: origin = p − M·(size − 1)/2.
        let [tx, ty, tz, sx, sy, sz, nx, ny, nz, px, py, pz] = m.map(f64::from);
        let [hi, hj, hk] = half_extent(size);
        let ijk_to_world = [
            [tx, sx, nx, px - tx * hi - sx * hj - nx * hk],
            [ty, sy, ny, py - ty * hi - sy * hj - ny * hk],
            [tz, sz, nz, pz - tz * hi - sz * hj - nz * hk],
        ];
        let image = Self {
            components,
            scalar,
            big_endian,
            coordinate,
            size,
            ijk_to_world,
            data: r.rest().to_vec(),
        };
        let expected = image.expected_data_len();
        if image.data.len() != expected {
            return Err(ContentError::ImageData {
                size: image.data.len(),
                expected,
            });
        }
        Ok(image)
    }

    /// Whether the matrix is finite and the voxels fill the image exactly.
    pub(super) fn check(&self) -> Result<(), ContentError> {
        if self.ijk_to_world.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ContentError::NonFinite { type_name: "IMAGE" });
        }
        if self.components == 0 {
            return Err(field("components", 0, "1 to 255"));
        }
        if let Some(&s) = self.size.iter().find(|&&s| s == 0) {
            return Err(field("size", s.into(), "1 to 65535 per axis"));
        }
        let expected = self.expected_data_len();
        if self.data.len() != expected {
            return Err(ContentError::ImageData {
                size: self.data.len(),
                expected,
            });
        }
        Ok(())
    }

    /// Appends the content bytes (call [`Self::check`] first).
    pub(super) fn encode(&self, out: &mut Vec<u8>) {
        out.reserve(IMAGE_HEADER_SIZE + self.data.len());
        out.extend_from_slice(&1u16.to_be_bytes());
        out.push(self.components);
        out.push(self.scalar.code());
        out.push(if self.big_endian { 1 } else { 2 });
        out.push(match self.coordinate {
            Coordinate::Ras => 1,
            Coordinate::Lps => 2,
        });
        for s in self.size {
            out.extend_from_slice(&s.to_be_bytes());
        }
        let [[tx, sx, nx, ox], [ty, sy, ny, oy], [tz, sz, nz, oz]] = self.ijk_to_world;
        let [hi, hj, hk] = half_extent(self.size);
        let values = [
            tx,
            ty,
            tz,
            sx,
            sy,
            sz,
            nx,
            ny,
            nz,
            ox + tx * hi + sx * hj + nx * hk,
            oy + ty * hi + sy * hj + ny * hk,
            oz + tz * hi + sz * hj + nz * hk,
        ]
        .map(|v| v as f32);
        put_f32s(out, &values);
        for _ in 0..3 {
            out.extend_from_slice(&0u16.to_be_bytes());
        }
        for s in self.size {
            out.extend_from_slice(&s.to_be_bytes());
        }
        out.extend_from_slice(&self.data);
    }
}

/// Half the extent in voxels along each axis, (size − 1) / 2: where the centre sits.
fn half_extent(size: [u16; 3]) -> [f64; 3] {
    size.map(|s| (f64::from(s) - 1.0) / 2.0)
}

fn cross([ax, ay, az]: [f64; 3], [bx, by, bz]: [f64; 3]) -> [f64; 3] {
    [ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Image {
        Image::gray8(
            3,
            2,
            vec![1, 2, 3, 4, 5, 250],
            [0.1, 0.0, 0.0],
            [0.0, -0.1, 0.0],
            [-1.0, 15.0, 40.0],
        )
    }

    #[test]
    fn round_trip_keeps_the_matrix_and_the_voxels() {
        let img = frame();
        img.check().unwrap();
        let mut out = Vec::new();
        img.encode(&mut out);
        assert_eq!(out.len(), IMAGE_HEADER_SIZE + 6);
        let back = Image::decode(&out).unwrap();
        assert_eq!(back.size, [3, 2, 1]);
        assert_eq!(back.data, img.data);
        for r in 0..3 {
            for c in 0..4 {
                let d = back.ijk_to_world[r][c] - img.ijk_to_world[r][c];
                assert!(d.abs() < 1e-5, "[{r}][{c}] {d}");
            }
        }
        assert_eq!(back.scalar_at(5), Some(250.0));
        assert_eq!(back.scalar_at(6), None);
    }

    #[test]
    fn the_centre_goes_on_the_wire() {
        let mut out = Vec::new();
        frame().encode(&mut out);
        // p = origin + t·(3−1)/2 + s·(2−1)/2 = (−1 + 0.1, 15 − 0.05, 40).
        let px = f32::from_be_bytes(out[48..52].try_into().unwrap());
        let py = f32::from_be_bytes(out[52..56].try_into().unwrap());
        assert!(
            (px - (-0.9)).abs() < 1e-6 && (py - 14.95).abs() < 1e-5,
            "{px} {py}"
        );
    }

    #[test]
    fn sixteen_bit_in_either_endianness() {
        let mut img = frame();
        img.scalar = ScalarType::U16;
        img.data = [1000u16, 2, 3, 4, 5, 65535]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        img.big_endian = false;
        let mut out = Vec::new();
        img.encode(&mut out);
        let back = Image::decode(&out).unwrap();
        assert_eq!(back.scalar_at(0), Some(1000.0));
        assert_eq!(back.scalar_at(5), Some(65535.0));
        let mut be = img.clone();
        be.big_endian = true;
        be.data = [1000u16, 2, 3, 4, 5, 65535]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        assert_eq!(be.scalar_at(0), Some(1000.0));
    }

    #[test]
    fn bad_headers_name_the_field_and_the_range() {
        let mut good = Vec::new();
        frame().encode(&mut good);
        let with = |at: usize, v: u8| {
            let mut b = good.clone();
            b[at] = v;
            Image::decode(&b).unwrap_err().to_string()
        };
        assert!(with(3, 9).contains("scalar type 9 (allowed: 2-7, 10 or 11)"));
        assert!(with(4, 3).contains("endian 3"));
        assert!(with(5, 0).contains("coordinate 0"));
        assert!(with(2, 0).contains("components 0"));
        assert!(with(1, 2).contains("image header version 2"));
        assert!(with(66, 9).contains("subvolume"));
        let e = Image::decode(&good[..good.len() - 1])
            .unwrap_err()
            .to_string();
        assert!(e.contains("5 voxel bytes") && e.contains("6"), "{e}");
        assert!(Image::decode(&good[..40]).is_err());
        let mut nan = good.clone();
        nan[12..16].copy_from_slice(&f32::NAN.to_be_bytes());
        assert!(matches!(
            Image::decode(&nan),
            Err(ContentError::NonFinite { .. })
        ));
    }
}
