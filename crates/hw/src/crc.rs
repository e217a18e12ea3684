//! The frame check of the wire protocol (PROTOCOL.md, "CRC"): CRC-16/IBM-3740, better known
//! as CRC-16/CCITT-FALSE.
//!
//! Parameters in the Rocksoft/Williams model: width 16, poly 0x1021, init 0xFFFF, no reflection
//! of input or output, xorout 0x0000; the check value for the ASCII bytes "123456789" is
//! 0x29B1. It detects every error of up to three bits and every burst of up to 16 bits in
//! frames far longer than ours, and it is a few lines of C on any microcontroller, which is
//! why it was chosen over a table-driven or reflected variant.

/// CRC-16/IBM-3740 of `bytes`, computed bit by bit (no table: frames are under 90 bytes).
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &byte in bytes {
        crc ^= (byte as u16) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::crc16;

    #[test]
    fn check_value_of_the_catalogue() {
        assert_eq!(crc16(b"123456789"), 0x29B1);
    }

    #[test]
    fn empty_input_is_the_init_value() {
        assert_eq!(crc16(&[]), 0xFFFF);
    }

    #[test]
    fn every_single_bit_flip_changes_the_crc() {
        let data = b"a frame of some length, 40 bytes or so!!";
        let good = crc16(data);
        for i in 0..data.len() * 8 {
            let mut bad = data.to_vec();
            bad[i / 8] ^= 1 << (i % 8);
            assert_ne!(crc16(&bad), good, "flip of bit {i} went unseen");
        }
    }
}
