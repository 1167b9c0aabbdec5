//! Consistent Overhead Byte Stuffing: the packet is rewritten without zero
//! bytes, so a zero can end every frame and a reader that lost its place
//! resynchronises at the next zero. At most one byte per 254 is added.

/// Largest encoded length for `len` payload bytes (excluding the delimiter).
pub const fn max_encoded_len(len: usize) -> usize {
    len + len / 254 + 1
}

/// Encodes `input` into `output`; returns the encoded length, or `None` if
/// `output` is too short. The delimiter is not written.
pub fn encode(input: &[u8], output: &mut [u8]) -> Option<usize> {
    if output.len() < max_encoded_len(input.len()) {
        return None;
    }
    let mut code_index = 0;
    let mut out = 1;
    let mut code: u8 = 1;
    for &byte in input {
        if byte == 0 {
            output[code_index] = code;
            code_index = out;
            out += 1;
            code = 1;
        } else {
            output[out] = byte;
            out += 1;
            code += 1;
            if code == 0xFF {
                output[code_index] = code;
                code_index = out;
                out += 1;
                code = 1;
            }
        }
    }
    output[code_index] = code;
    Some(out)
}

/// Decodes `input` (one frame, without its delimiter) into `output`; returns
/// the decoded length, or `None` for a malformed frame or a short `output`.
pub fn decode(input: &[u8], output: &mut [u8]) -> Option<usize> {
    let mut read = 0;
    let mut written = 0;
    while read < input.len() {
        let code = input[read];
        if code == 0 {
            return None;
        }
        read += 1;
        let run = usize::from(code) - 1;
        if read + run > input.len() || written + run > output.len() {
            return None;
        }
        for &byte in &input[read..read + run] {
            if byte == 0 {
                return None;
            }
        }
        output[written..written + run].copy_from_slice(&input[read..read + run]);
        written += run;
        read += run;
        if code != 0xFF && read < input.len() {
            if written >= output.len() {
                return None;
            }
            output[written] = 0;
            written += 1;
        }
    }
    Some(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(data: &[u8]) -> ([u8; 600], usize) {
        let mut encoded = [0u8; 600];
        let n = encode(data, &mut encoded).unwrap();
        assert!(!encoded[..n].contains(&0), "{data:?}");
        let mut decoded = [0u8; 600];
        let m = decode(&encoded[..n], &mut decoded).unwrap();
        assert_eq!(&decoded[..m], data);
        (encoded, n)
    }

    #[test]
    fn known_encodings() {
        let (e, n) = round_trip(&[0x11, 0x22, 0x00, 0x33]);
        assert_eq!(&e[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
        let (e, n) = round_trip(&[0x00]);
        assert_eq!(&e[..n], &[0x01, 0x01]);
        let (e, n) = round_trip(&[]);
        assert_eq!(&e[..n], &[0x01]);
    }

    #[test]
    fn long_runs_without_zeros() {
        let data: [u8; 300] = core::array::from_fn(|i| (i % 255 + 1) as u8);
        let (_, n) = round_trip(&data);
        assert!(n <= max_encoded_len(300));
        round_trip(&[7u8; 254]);
        round_trip(&[7u8; 508]);
    }

    #[test]
    fn malformed_input_is_refused() {
        let mut out = [0u8; 16];
        assert_eq!(decode(&[0x05, 1, 2], &mut out), None); // run past the end
        assert_eq!(decode(&[0x02, 0x00], &mut out), None); // a zero inside
        assert_eq!(decode(&[0x03, 1, 2], &mut [0u8; 1]), None); // no room
    }
}
