//! The household world of cocotamp. This first part holds the Housekeep placement
//! data that households are generated from and that the oracle prior is computed from.

pub mod housekeep;

pub use housekeep::Housekeep;
