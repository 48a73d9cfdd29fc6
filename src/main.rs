//! The `coarsefoam` command line: thin; every subcommand calls the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use coarsefoam::foam::{self, write};

#[derive(Parser)]
#[command(
    name = "coarsefoam",
    version,
    about = "OpenFOAM-case-driven CoarseMP-PIC solver"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse an OpenFOAM file and write it back (expanded) to standard output: a debugging aid.
    Parse {
        /// The file (`.gz` read transparently).
        file: PathBuf,
        /// Write binary lists.
        #[arg(long)]
        binary: bool,
        /// Significant digits (0: shortest exact).
        #[arg(long, default_value_t = 0)]
        precision: usize,
    },
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
        Command::Parse {
            file,
            binary,
            precision,
        } => {
            let f = foam::read_file(&file)?;
            let opts = write::WriteOptions {
                format: if binary {
                    write::Format::Binary
                } else {
                    write::Format::Ascii
                },
                precision,
                compress: false,
            };
            use std::io::Write;
            std::io::stdout().write_all(&write::to_bytes(&f, &opts))?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("coarsefoam: error: {e}");
            ExitCode::FAILURE
        }
    }
}
