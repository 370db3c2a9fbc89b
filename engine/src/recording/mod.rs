//! What a run writes: the MCAP recording, `Energy.dat`, `summary.json`.

mod energy_log;
mod mcap_file;
mod point_cloud;
mod snapshot;

pub use energy_log::EnergyLog;
pub use mcap_file::{Recording, TOPIC_DIAGNOSTICS, TOPIC_RUN_INFO, TOPIC_SNAPSHOT};
pub use point_cloud::TOPIC_POINT_CLOUD;
pub use snapshot::{Column, SNAPSHOT_ENCODING, Snapshot, collect_snapshot};
