//! Consistent Overhead Byte Stuffing: the packet is rewritten without zero
//! bytes, so a zero can end every frame and a reader that lost its place
//! resynchronises at the next zero. At most one byte per 254 is added.

/// Longest packet [`encode`] takes: a block of 254 bytes without zero
/// would need splitting, and no frame comes near it.
pub const MAX_ENCODED_PACKET: usize = 253;

/// Largest encoded length for `len` payload bytes (excluding the delimiter).
pub const fn max_encoded_len(len: usize) -> usize {
    len + len / 254 + 1
}

/// Encodes `input` (at most [`MAX_ENCODED_PACKET`] bytes) into `output`;
/// returns the encoded length, or `None` if `input` is too long or `output`
/// too short. The delimiter is not written.
pub fn encode(input: &[u8], output: &mut [u8]) -> Option<usize> {
    let room = output.get_mut(1..=input.len())?;
    room.copy_from_slice(input);
    encode_in_place(output, input.len())
}

/// Encodes the packet of `len` bytes (at most [`MAX_ENCODED_PACKET`]) held
/// in `buffer[1..=len]` where it stands: every zero becomes the distance
/// to the next zero (or to the end), and `buffer[0]` the distance to the
/// first. Returns the encoded length, `len + 1`, or `None` if `len` is too
/// long or `buffer` too short. The delimiter is not written.
pub fn encode_in_place(buffer: &mut [u8], len: usize) -> Option<usize> {
    if len > MAX_ENCODED_PACKET {
        return None;
    }
    let encoded = buffer.get_mut(..=len)?;
    let mut code_at = 0;
    for at in 1..encoded.len() {
        if encoded[at] == 0 {
            encoded[code_at] = (at - code_at) as u8;
            code_at = at;
        }
    }
    encoded[code_at] = (encoded.len() - code_at) as u8;
    Some(encoded.len())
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
    fn the_longest_packet_and_no_longer() {
        let data: [u8; MAX_ENCODED_PACKET] = core::array::from_fn(|i| (i % 255 + 1) as u8);
        let (e, n) = round_trip(&data);
        assert_eq!((n, e[0]), (MAX_ENCODED_PACKET + 1, 254));
        round_trip(&[0u8; MAX_ENCODED_PACKET]);
        assert_eq!(
            encode(&[7u8; MAX_ENCODED_PACKET + 1], &mut [0u8; 600]),
            None
        );
    }

    #[test]
    fn full_blocks_from_elsewhere_decode() {
        // Another encoder splits 254 bytes without zero as 0xFF + 254 bytes.
        let mut encoded = [7u8; 256];
        encoded[0] = 0xFF;
        encoded[255] = 0x01;
        let mut decoded = [0u8; 300];
        assert_eq!(decode(&encoded, &mut decoded), Some(254));
        assert_eq!(&decoded[..254], &[7u8; 254]);
    }

    #[test]
    fn malformed_input_is_refused() {
        let mut out = [0u8; 16];
        assert_eq!(decode(&[0x05, 1, 2], &mut out), None); // run past the end
        assert_eq!(decode(&[0x02, 0x00], &mut out), None); // a zero inside
        assert_eq!(decode(&[0x03, 1, 2], &mut [0u8; 1]), None); // no room
    }
}
