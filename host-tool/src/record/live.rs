//! The live view (`record --live`): the recording's channels, with the same
//! topics and schemas, served to the Foxglove app through the Foxglove SDK's
//! WebSocket server as they are recorded: the 3D panel, plots and log of
//! `docs/foxglove-layout.json` work on the live board as on the file.

use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A channel of the recording, as the live view declares it too.
#[derive(Clone, Debug)]
pub struct Declared {
    /// The MCAP channel's id.
    pub id: u16,
    /// Its topic.
    pub topic: String,
    /// Its schema's name.
    pub schema_name: String,
    /// Its JSON schema, as text.
    pub schema: String,
}

/// The running server and its channels.
pub struct Live {
    /// Kept: channels and sinks part when their context goes.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: BTreeMap<u16, Arc<RawChannel>>,
}

impl Live {
    /// Serves `declared` on 127.0.0.1:`port` (0 picks a free port).
    pub fn serve(port: u16, declared: &[Declared]) -> Result<Self, String> {
        let context = Context::new();
        let mut channels = BTreeMap::new();
        for channel in declared {
            let schema = Schema::new(
                channel.schema_name.clone(),
                "jsonschema",
                channel.schema.clone().into_bytes(),
            );
            let raw = context
                .channel_builder(channel.topic.clone())
                .message_encoding("json")
                .schema(schema)
                .build_raw()
                .map_err(|e| format!("live view: {e}"))?;
            channels.insert(channel.id, raw);
        }
        let server = context
            .websocket_server()
            .name("imu-fusion host-tool record")
            .bind("127.0.0.1", port)
            .start_blocking()
            .map_err(|e| format!("live view: cannot serve on port {port}: {e}"))?;
        Ok(Self {
            _context: context,
            server: Some(server),
            channels,
        })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, WebSocketServerHandle::port)
    }

    /// Sends a message on the channel of MCAP id `channel_id`.
    pub fn log(&self, channel_id: u16, message: &[u8], log_time_ns: u64) {
        if let Some(channel) = self.channels.get(&channel_id) {
            channel.log_with_meta(
                message,
                PartialMetadata {
                    log_time: Some(log_time_ns),
                },
            );
        }
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            let _ = server.stop();
        }
    }
}
