//! One module per `ldpmf` subcommand.

pub mod generate;
pub mod pullout;
