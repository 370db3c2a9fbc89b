//! Reading recordings: the engine's reader ([`spmhd_engine::recording::reader`]),
//! whose errors the command line reports as bad input.

pub use spmhd_engine::recording::reader::{FrameChoice, ReadError, Recording};
pub use spmhd_engine::recording::scan;

impl From<ReadError> for crate::Failure {
    fn from(e: ReadError) -> crate::Failure {
        crate::Failure::input(e.0)
    }
}
