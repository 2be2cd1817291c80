//! One module per subcommand.

pub mod bench;
pub mod eval;
pub mod plot;
pub mod sim;
pub mod sweep;
pub mod train;
