//! `host-tool recover`: the file a recorder left when it could not finish
//! (SIGKILL, a power cut, a full disk) rewritten into an indexed MCAP file
//! that every reader opens. The recorder closes a chunk every second, so
//! every complete chunk is kept: all but about the last second.

use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use std::io::{Seek, Write};

/// What a recovery kept, and where the input stopped being readable.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Recovered {
    /// Messages rewritten.
    pub messages: u64,
    /// Metadata records rewritten (the device info).
    pub metadata: u64,
    /// Why reading stopped before the end of a complete file, if it did:
    /// typically a chunk cut short.
    pub damage: Option<String>,
}

/// Reads every complete record of `input` (chunks whose CRC checks, in
/// order) and writes them to `output` as a finished, indexed file.
pub fn recover<W: Write + Seek>(input: &[u8], output: W) -> Result<Recovered, String> {
    let records = ChunkFlattener::new_with_options(
        input,
        Options::IgnoreEndMagic | Options::ValidateChunkCrcs,
    )
    .map_err(|e| format!("not an MCAP file: {e}"))?;
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .create(output)
        .map_err(|e| format!("cannot write: {e}"))?;
    let mut recovered = Recovered::default();
    let mut finished = false;
    let mut started = false;
    for record in records {
        let written = match record {
            Ok(Record::Schema { header, data }) => writer
                .add_schema_with_id(header.id, &header.name, &header.encoding, &data)
                .map(|_| ()),
            Ok(Record::Channel(channel)) => writer
                .add_channel_with_id(
                    channel.id,
                    channel.schema_id,
                    &channel.topic,
                    &channel.message_encoding,
                    &channel.metadata,
                )
                .map(|_| ()),
            Ok(Record::Message { header, data }) => {
                recovered.messages += 1;
                writer.write_to_known_channel(&header, &data)
            }
            Ok(Record::Metadata(metadata)) => {
                recovered.metadata += 1;
                writer.write_metadata(&metadata)
            }
            Ok(Record::DataEnd(_)) => {
                finished = true;
                break;
            }
            Ok(_) => Ok(()),
            Err(e) if !started => return Err(format!("not an MCAP file: {e}")),
            Err(e) => {
                recovered.damage = Some(e.to_string());
                break;
            }
        };
        started = true;
        if let Err(e) = written {
            // A record that reads but does not fit (a message on a channel
            // never declared): the file is damaged from here on.
            recovered.damage = Some(e.to_string());
            break;
        }
    }
    if !finished && recovered.damage.is_none() {
        recovered.damage = Some("the file ends without its summary".into());
    }
    writer.finish().map_err(|e| format!("cannot write: {e}"))?;
    Ok(recovered)
}
