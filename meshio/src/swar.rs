//! Eight bytes at a time in one `u64` ("SIMD within a register"): the byte tests and the digit
//! conversion that the lexer's fast paths use. A word holds eight bytes of text in little-endian
//! order, so byte `k` of the text is bits `8k..8k + 8`. A test sets the high bit (bit `8k + 7`)
//! of every byte it holds for, and is exact for every byte value: no carry crosses from one byte
//! into the next.

/// The high bit of every byte.
pub const HIGH: u64 = 0x8080_8080_8080_8080;
/// The low seven bits of every byte.
const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
/// One in every byte.
const ONES: u64 = 0x0101_0101_0101_0101;

/// The eight bytes at the start of `bytes` as a word; past the end, `pad`.
pub fn word(bytes: &[u8], pad: u8) -> u64 {
    match bytes.first_chunk::<8>() {
        Some(first) => u64::from_le_bytes(*first),
        None => {
            let mut padded = [pad; 8];
            padded[..bytes.len()].copy_from_slice(bytes);
            u64::from_le_bytes(padded)
        }
    }
}

/// The bytes of `x` equal to zero.
fn zero(x: u64) -> u64 {
    // (b & 0x7f) + 0x7f reaches the high bit unless b & 0x7f is 0; or-ing b covers b = 0x80.
    !(((x & LOW7) + LOW7) | x) & HIGH
}

/// The bytes of `x` equal to `b`.
pub fn equal(x: u64, b: u8) -> u64 {
    zero(x ^ (ONES * u64::from(b)))
}

/// The bytes of `x` below `b`, for `b` ≤ 0x80.
pub fn below(x: u64, b: u8) -> u64 {
    // (b' & 0x7f) + (0x80 - b) reaches the high bit exactly when b' & 0x7f ≥ b.
    !(((x & LOW7) + ONES * u64::from(0x80 - b)) | x) & HIGH
}

/// The bytes of `x` that are not ASCII digits.
fn non_digits(x: u64) -> u64 {
    // A digit has the high nibble 3 and a low nibble of at most 9 (plus 6, at most 15).
    let high_nibble = (x & 0xf0f0_f0f0_f0f0_f0f0) ^ 0x3030_3030_3030_3030;
    let low_nibble = ((x & 0x0f0f_0f0f_0f0f_0f0f) + 0x0606_0606_0606_0606) & 0x1010_1010_1010_1010;
    !zero(high_nibble | low_nibble) & HIGH
}

/// The number of bytes before the first byte whose high bit `mask` sets (8 if none).
pub fn leading(mask: u64) -> usize {
    mask.trailing_zeros() as usize / 8
}

/// The value of the run of ASCII digits that `x` starts with (at most 8), and its length.
pub fn digits(x: u64) -> (u64, usize) {
    let len = leading(non_digits(x));
    if len == 0 {
        return (0, 0);
    }
    // Keep the digits' values, the first digit (the most significant) in the lowest byte, and
    // shift them to the top so that the missing digits read as leading zeros.
    let v = (x & 0x0f0f_0f0f_0f0f_0f0f) << (8 * (8 - len));
    // Pairs, then quadruples, then all eight: each step joins neighbours as 10^k · hi + lo.
    let v = (v.wrapping_mul(10 * 256 + 1) >> 8) & 0x00ff_00ff_00ff_00ff;
    let v = (v.wrapping_mul(100 * 65_536 + 1) >> 16) & 0x0000_ffff_0000_ffff;
    let v = v.wrapping_mul(10_000 * (1 << 32) + 1) >> 32;
    (v, len)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(bytes: &[u8], test: impl Fn(u8) -> bool) -> u64 {
        (0..8).fold(0, |m, k| {
            m | if test(bytes[k]) { 0x80 << (8 * k) } else { 0 }
        })
    }

    #[test]
    fn byte_tests_hold_for_every_byte_in_every_position() {
        for b in 0..=255u8 {
            for k in 0..8 {
                // The byte under test among neighbours that provoke carries and borrows.
                for fill in [0x00, 0x7f, 0x80, 0xff, b'0', b' '] {
                    let mut bytes = [fill; 8];
                    bytes[k] = b;
                    let x = word(&bytes, 0);
                    for c in [b' ', b'#', b'\n', 0x00, 0x80, 0xff] {
                        assert_eq!(
                            equal(x, c),
                            reference(&bytes, |y| y == c),
                            "{bytes:?} = {c}"
                        );
                    }
                    for c in [0x20, 0x21, 0x01, 0x80] {
                        assert_eq!(below(x, c), reference(&bytes, |y| y < c), "{bytes:?} < {c}");
                    }
                    assert_eq!(
                        non_digits(x),
                        reference(&bytes, |y| !y.is_ascii_digit()),
                        "{bytes:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn digit_runs_read_as_their_value() {
        for text in [
            "0",
            "7 ",
            "12345678",
            "99999999",
            "00000001",
            "1234567/",
            "10203 4",
            "x1",
            "",
            "5\n",
            "987654321",
        ] {
            let run: String = text
                .chars()
                .take(8)
                .take_while(char::is_ascii_digit)
                .collect();
            let want = (run.parse().unwrap_or(0), run.len());
            assert_eq!(digits(word(text.as_bytes(), b' ')), want, "{text:?}");
        }
    }
}
