//! One module per subcommand.

pub mod bench;
pub mod eval;
pub mod sim;
pub mod train;
