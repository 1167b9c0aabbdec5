//! Frames through a lossy, corrupting stream: the decoder never panics,
//! accepts exactly the frames that arrived intact, and counts the lost ones.

use proptest::prelude::*;
use protocol::*;

fn any_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (
            any::<u32>(),
            any::<[i16; 3]>(),
            any::<i16>(),
            any::<[i16; 3]>()
        )
            .prop_map(|(t_us, accel_lsb, temperature_lsb, gyro_lsb)| {
                Message::Raw(RawFrame {
                    t_us,
                    accel_lsb,
                    temperature_lsb,
                    gyro_lsb,
                })
            }),
        (
            any::<u32>(),
            0u8..5,
            any::<u8>(),
            any::<[i32; 4]>(),
            any::<[i32; 3]>(),
            any::<[i32; 3]>(),
            any::<[i32; 3]>(),
            0u8..7
        )
            .prop_map(
                |(
                    t_us,
                    e,
                    flags,
                    quaternion_q30,
                    euler_mdeg,
                    velocity_um_s,
                    displacement_um,
                    direction,
                )| {
                    let estimator = fusion::EstimatorKind::ALL[e as usize];
                    Message::Fused(FusedFrame {
                        t_us,
                        estimator,
                        flags,
                        quaternion_q30,
                        euler_mdeg,
                        velocity_um_s,
                        displacement_um,
                        direction,
                    })
                }
            ),
        (any::<u32>(), 0usize..6, any::<u16>()).prop_map(|(t_us, k, value)| {
            let kind = [
                EventKind::ModeChanged,
                EventKind::CalibrationStarted,
                EventKind::CalibrationDone,
                EventKind::SensorReady,
                EventKind::SensorLost,
                EventKind::Error,
            ][k];
            Message::Event(EventFrame { t_us, kind, value })
        }),
        (
            any::<[u8; 3]>(),
            any::<u8>(),
            any::<u16>(),
            any::<[i32; 3]>(),
            any::<[i32; 3]>()
        )
            .prop_map(
                |(firmware_version, who_am_i, sample_rate_hz, gyro_bias_mdps, accel_offset_ug)| {
                    Message::DeviceInfo(DeviceInfo {
                        firmware_version,
                        who_am_i,
                        sample_rate_hz,
                        dlpf: 3,
                        gyro_full_scale_dps: 250,
                        accel_full_scale_g: 2,
                        fixed_point: 1,
                        calibrated: 1,
                        gyro_bias_mdps,
                        accel_offset_ug,
                    })
                }
            ),
    ]
}

fn encode(message: &Message, sequence: u16) -> Vec<u8> {
    let mut frame = [0u8; MAX_FRAME];
    let len = message.encode(sequence, &mut frame);
    frame[..len].to_vec()
}

fn decode_all(bytes: &[u8]) -> (Vec<Decoded>, Stats) {
    let mut decoder = Decoder::new();
    let mut accepted = Vec::new();
    decoder.feed(bytes, |result| {
        if let Ok(decoded) = result {
            accepted.push(decoded);
        }
    });
    (accepted, decoder.stats())
}

/// What happens to one frame on its way.
#[derive(Clone, Debug)]
enum Fate {
    Intact,
    Lost,
    /// Bit positions (modulo the frame's length) to flip.
    Flipped(Vec<usize>),
    /// A byte position (modulo the frame's length) to delete.
    Truncated(usize),
}

fn any_fate() -> impl Strategy<Value = Fate> {
    prop_oneof![
        6 => Just(Fate::Intact),
        1 => Just(Fate::Lost),
        1 => prop::collection::vec(any::<usize>(), 1..4).prop_map(Fate::Flipped),
        1 => any::<usize>().prop_map(Fate::Truncated),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_message_round_trips(message in any_message(), sequence in any::<u16>()) {
        let bytes = encode(&message, sequence);
        prop_assert!(bytes.len() <= MAX_FRAME);
        prop_assert_eq!(bytes.iter().filter(|&&b| b == 0).count(), 1, "one zero: the delimiter");
        let (accepted, stats) = decode_all(&bytes);
        prop_assert_eq!(accepted.len(), 1);
        prop_assert_eq!(accepted[0].message, message);
        prop_assert_eq!(accepted[0].sequence, sequence);
        prop_assert_eq!(stats.frames, 1);
    }

    #[test]
    fn garbage_never_panics_and_yields_no_frame(garbage in prop::collection::vec(any::<u8>(), 0..2000)) {
        let (accepted, stats) = decode_all(&garbage);
        // A random frame passes CRC-32 with odds of 1 in 4 billion.
        prop_assert!(accepted.is_empty(), "{accepted:?}");
        prop_assert!(stats.discarded_bytes <= garbage.len() as u64);
    }

    #[test]
    fn intact_frames_pass_damaged_ones_are_refused_and_losses_are_counted(
        messages in prop::collection::vec(any_message(), 1..40),
        fates in prop::collection::vec(any_fate(), 40),
        start in any::<u16>(),
        noise in prop::collection::vec(any::<u8>(), 0..30),
    ) {
        // Noise first: a reader that starts mid-stream.
        let mut stream = noise.clone();
        stream.push(0);
        let mut expected = Vec::new();
        let mut lost_since_last = 0u64;
        let mut counted_losses = 0u64;
        for (i, message) in messages.iter().enumerate() {
            let sequence = start.wrapping_add(i as u16);
            let mut frame = encode(message, sequence);
            let fate = &fates[i];
            match fate {
                Fate::Intact => {
                    stream.extend_from_slice(&frame);
                    // Losses show as a gap between two accepted frames.
                    if !expected.is_empty() {
                        counted_losses += lost_since_last;
                    }
                    expected.push((sequence, *message));
                    lost_since_last = 0;
                }
                Fate::Lost => lost_since_last += 1,
                Fate::Flipped(bits) => {
                    let len = frame.len();
                    let mut flipped: Vec<usize> = bits.iter().map(|b| b % (len * 8)).collect();
                    flipped.sort();
                    flipped.dedup();
                    for bit in flipped {
                        frame[bit / 8] ^= 1 << (bit % 8);
                    }
                    // A flipped delimiter merges this frame with the next: end it anyway.
                    frame.push(0);
                    stream.extend_from_slice(&frame);
                    lost_since_last += 1;
                }
                Fate::Truncated(at) => {
                    let at = at % (frame.len() - 1); // keep the delimiter
                    frame.remove(at);
                    stream.extend_from_slice(&frame);
                    lost_since_last += 1;
                }
            }
        }
        let (accepted, stats) = decode_all(&stream);
        let got: Vec<(u16, Message)> = accepted.iter().map(|d| (d.sequence, d.message)).collect();
        prop_assert_eq!(got, expected);
        prop_assert_eq!(stats.dropped, counted_losses);
    }
}

#[test]
fn other_versions_and_types_are_refused() {
    let mut frame = encode(
        &Message::Event(EventFrame {
            t_us: 1,
            kind: EventKind::Error,
            value: 2,
        }),
        7,
    );
    // Rebuild the packet with version 2 and a fresh CRC.
    let mut packet = [0u8; MAX_PACKET];
    let len = cobs::decode(&frame[..frame.len() - 1], &mut packet).unwrap();
    for (byte_index, value, expected) in [
        (0usize, 2u8, FrameError::Version(2)),
        (1, 0x7E, FrameError::UnknownType(0x7E)),
    ] {
        let mut changed = packet;
        changed[byte_index] = value;
        let crc = crc::crc32(&changed[..len - CRC_LEN]);
        changed[len - CRC_LEN..len].copy_from_slice(&crc.to_le_bytes());
        let mut encoded = [0u8; MAX_FRAME];
        let n = cobs::encode(&changed[..len], &mut encoded).unwrap();
        frame = encoded[..n].to_vec();
        frame.push(0);
        let mut decoder = Decoder::new();
        assert_eq!(decoder.push_all(&frame), vec![Err(expected)]);
        assert_eq!(decoder.stats().unsupported, 1);
    }
}

trait PushAll {
    fn push_all(&mut self, bytes: &[u8]) -> Vec<Result<Decoded, FrameError>>;
}

impl PushAll for Decoder {
    fn push_all(&mut self, bytes: &[u8]) -> Vec<Result<Decoded, FrameError>> {
        bytes.iter().filter_map(|&b| self.push(b)).collect()
    }
}

#[test]
fn the_documented_example_is_byte_exact() {
    // docs/protocol.md: a raw sample, sequence 258, at t = 1000 µs, lying flat.
    let message = Message::Raw(RawFrame {
        t_us: 1000,
        accel_lsb: [0, 0, 16384],
        temperature_lsb: -1200,
        gyro_lsb: [131, -1, 0],
    });
    let bytes = encode(&message, 258);
    let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(
        hex.join(" "),
        "07 01 01 02 01 e8 03 01 01 01 01 01 01 05 40 50 fb 83 03 ff ff 01 05 bb b1 e8 25 00"
    );
}

#[test]
fn a_device_that_resets_is_a_restart_not_a_loss() {
    let sample = |t_us| {
        Message::Raw(RawFrame {
            t_us,
            ..RawFrame::default()
        })
    };
    let info = Message::DeviceInfo(DeviceInfo::default());
    let mut stream = encode(&info, 0);
    stream.extend(encode(&sample(1_000), 1));
    stream.extend(encode(&sample(2_000), 20_000)); // 19 998 lost
    stream.extend(encode(&sample(90_000_000), 60_000)); // a long outage: 39 999 lost
    stream.extend(encode(&info, 0)); // reset: numbering starts over
    stream.extend(encode(&sample(5_000), 1));
    stream.extend(encode(&sample(7_000), 3)); // one lost
    stream.extend(encode(&sample(1_000), 1)); // a step back, clock back: a restart
    stream.extend(encode(&sample(8_000), 1)); // a repeated number, clock on: not one
    let (accepted, stats) = decode_all(&stream);
    assert_eq!(
        accepted.iter().map(|d| d.restarted).collect::<Vec<_>>(),
        [false, false, false, false, true, false, false, true, false]
    );
    assert_eq!(stats.restarts, 2);
    assert_eq!(stats.dropped, 19_998 + 39_999 + 1 + 65_535);
}

#[test]
fn sequence_numbers_wrap_without_false_losses() {
    let message = Message::Event(EventFrame {
        t_us: 0,
        kind: EventKind::SensorReady,
        value: 0x68,
    });
    let mut stream = encode(&message, u16::MAX);
    stream.extend(encode(&message, 0));
    stream.extend(encode(&message, 3));
    let (accepted, stats) = decode_all(&stream);
    assert_eq!(accepted.len(), 3);
    assert_eq!(accepted[2].dropped_before, 2);
    assert_eq!(stats.dropped, 2);
}

#[test]
fn every_error_code_the_firmware_sends_has_a_meaning() {
    let codes = error_code::ALL;
    assert!(codes.windows(2).all(|w| w[1] == w[0] + 1), "{codes:?}");
    let meanings: Vec<_> = codes.map(error_code::describe).into_iter().collect();
    assert!(meanings.iter().all(Option::is_some), "{meanings:?}");
    let mut distinct = meanings.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), codes.len(), "{meanings:?}");
    assert_eq!(error_code::describe(0), None);
    assert_eq!(error_code::describe(codes[codes.len() - 1] + 1), None);
}
