//! A run's recording, written and read here: the MCAP file ([`writer`],
//! [`reader`], with [`scan`] verifying every checksum), its snapshot messages
//! ([`Snapshot`]), `Energy.dat` and the Foxglove point cloud.

mod energy_log;
mod point_cloud;
pub mod reader;
pub mod scan;
mod snapshot;
pub mod writer;

pub use energy_log::EnergyLog;
pub use point_cloud::TOPIC_POINT_CLOUD;
pub use reader::{FrameChoice, ReadError, Recording};
pub use snapshot::{Column, FrameHeader, SNAPSHOT_ENCODING, Snapshot, collect_snapshot};
pub use writer::{RecordingWriter, TOPIC_DIAGNOSTICS, TOPIC_RUN_INFO, TOPIC_SNAPSHOT};
