//! The `polyomino` command line: one file per subcommand.

pub mod compare;
pub mod optimize;
pub mod render;
pub mod sample;
pub mod spectrum;
pub mod tiling;
pub mod zoneplate;
