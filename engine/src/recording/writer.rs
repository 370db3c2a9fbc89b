//! The run's MCAP recording. Topics:
//!
//! * `/run/info` (json, once): problem, dimension, box, boundaries, kernel,
//!   engine version and the complete effective `param.toml` text;
//! * `/snapshot` (`SNAPSHOT_ENCODING`): every particle field;
//! * `/diagnostics` (json, every step): the `Energy.dat` columns, dt and step;
//! * `/particles` (protobuf `foxglove.PointCloud`, with every snapshot): x, y, z,
//!   rho, bmag, P per particle, for the Foxglove app.
//!
//! Log times are simulation time in units of 1e-9 code time units. The file is
//! flushed chunk by chunk after every snapshot, so a killed run keeps them.

use super::point_cloud::{self, TOPIC_POINT_CLOUD};
use super::snapshot::{SNAPSHOT_ENCODING, Snapshot};
use mcap::records::MessageHeader;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

pub const TOPIC_RUN_INFO: &str = "/run/info";
pub const TOPIC_SNAPSHOT: &str = "/snapshot";
pub const TOPIC_DIAGNOSTICS: &str = "/diagnostics";

pub struct RecordingWriter {
    w: mcap::Writer<BufWriter<File>>,
    ch_snapshot: u16,
    ch_diag: u16,
    ch_points: u16,
    seq: u32,
}

fn log_time(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// The underlying I/O error where there is one (so "No space left on
/// device" reaches the user), else the MCAP error as text.
fn mcap_err(e: mcap::McapError) -> std::io::Error {
    match e {
        mcap::McapError::Io(io) => io,
        other => std::io::Error::other(other.to_string()),
    }
}

impl RecordingWriter {
    pub fn create(path: &Path, info: &serde_json::Value) -> std::io::Result<RecordingWriter> {
        let file = BufWriter::new(File::create(path)?);
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("spmhd")
            .chunk_size(Some(8 << 20));
        let mut w = opts.create(file).map_err(mcap_err)?;
        let none = BTreeMap::new();
        let ch_info = w
            .add_channel(0, TOPIC_RUN_INFO, "json", &none)
            .map_err(mcap_err)?;
        let ch_snapshot = w
            .add_channel(0, TOPIC_SNAPSHOT, SNAPSHOT_ENCODING, &none)
            .map_err(mcap_err)?;
        let ch_diag = w
            .add_channel(0, TOPIC_DIAGNOSTICS, "json", &none)
            .map_err(mcap_err)?;
        let (name, encoding, data) = point_cloud::schema();
        let points_schema = w.add_schema(&name, &encoding, &data).map_err(mcap_err)?;
        let ch_points = w
            .add_channel(
                points_schema,
                TOPIC_POINT_CLOUD,
                &point_cloud::message_encoding(),
                &none,
            )
            .map_err(mcap_err)?;
        let mut rec = RecordingWriter {
            w,
            ch_snapshot,
            ch_diag,
            ch_points,
            seq: 0,
        };
        rec.write(ch_info, 0.0, info.to_string().as_bytes())?;
        rec.w.flush().map_err(mcap_err)?;
        Ok(rec)
    }

    fn write(&mut self, channel_id: u16, t: f64, data: &[u8]) -> std::io::Result<()> {
        self.seq += 1;
        let header = MessageHeader {
            channel_id,
            sequence: self.seq,
            log_time: log_time(t),
            publish_time: log_time(t),
        };
        self.w
            .write_to_known_channel(&header, data)
            .map_err(mcap_err)
    }

    /// Writes a snapshot and closes the chunk so it survives a crash.
    pub fn snapshot(&mut self, s: &Snapshot) -> std::io::Result<()> {
        self.write(self.ch_snapshot, s.time, &s.encode())?;
        if let Some(points) = point_cloud::encode(s, log_time(s.time)) {
            self.write(self.ch_points, s.time, &points)?;
        }
        self.w.flush().map_err(mcap_err)
    }

    pub fn diagnostics(&mut self, t: f64, row: &serde_json::Value) -> std::io::Result<()> {
        self.write(self.ch_diag, t, row.to_string().as_bytes())
    }

    pub fn finish(mut self) -> std::io::Result<()> {
        self.w.finish().map_err(mcap_err)?;
        Ok(())
    }
}
