//! Files esosmc writes: output folders and files that never replace a
//! user's own ([`destination`]), time series streamed to disk ([`spool`]).

pub mod destination;
pub mod spool;
