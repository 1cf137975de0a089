//! The command line: its definitions (`args.rs`, clap's structs, whose doc comments are the
//! `--help` text) and the turning of flags into configs (`to_config.rs`).

mod args;
mod to_config;

pub use args::*;
