//! One file per subcommand.

pub mod analyze;
pub mod fit;
pub mod info;
pub mod recover;
pub mod simulate;
