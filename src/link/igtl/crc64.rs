//! CRC-64/ECMA-182 as used by OpenIGTLink for message bodies.

use crc::{CRC_64_ECMA_182, Crc};

/// CRC-64/ECMA-182: polynomial 0x42F0E1EBA9EA3693, initial value 0, no
/// reflection, no final XOR (the OpenIGTLink body checksum).
const ECMA_182: Crc<u64> = Crc::<u64>::new(&CRC_64_ECMA_182);

/// Computes the OpenIGTLink body CRC (CRC-64/ECMA-182) of `bytes`.
pub fn crc64(bytes: &[u8]) -> u64 {
    ECMA_182.checksum(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value() {
        assert_eq!(crc64(b"123456789"), 0x6C40_DF5F_0B49_7347);
    }

    #[test]
    fn empty_body_is_zero() {
        assert_eq!(crc64(b""), 0);
    }
}
