//! The `tunnelscan` command: glue over the library. See `tunnelscan --help`.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    cli::main()
}
