//! The layering rules of the crate (ARCHITECTURE.md, DESIGN.md):
//! - the geometry core — `alignment` (with the design alignment), `profile`,
//!   `model`, `registration`, `section`, `terrain`, `monitor`, `axis`,
//!   `mesh`, `svg`, `math`, `rings` — reads no files. It may not name
//!   `crate::io` (or reach it through `super::`), nor the file-reading scan
//!   pass, nor `std::fs`; files come in and go out through `io`, `scan`, the
//!   workflow (`pipeline`) and the front ends;
//! - the command line restates no default: a flag's default is read from the
//!   module that owns the parameter (`default_value_t = X::default().field`
//!   or a constant), never written as a number (0 excepted, where it means
//!   none: no chamfer, the first station).

use std::path::{Path, PathBuf};

const CORE: [&str; 12] = ["alignment", "profile", "model", "registration", "section", "terrain", "monitor", "axis", "mesh", "svg", "math", "rings"];

/// The module's file and every file of its submodules.
fn sources(module: &str) -> Vec<PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let file = src.join(format!("{module}.rs"));
    let mut out = if file.is_file() { vec![file] } else { vec![src.join(module).join("mod.rs")] };
    let dir = src.join(module);
    if dir.is_dir() {
        let mut stack = vec![dir];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") && p != out[0] {
                    out.push(p);
                }
            }
        }
    }
    out
}

#[test]
fn the_geometry_core_imports_no_file_io() {
    let forbidden = ["crate::io", "crate::{io", "crate::scan", "super::io", "super::super::io", "std::fs", "File::open"];
    let mut found = Vec::new();
    for module in CORE {
        let files = sources(module);
        assert!(files[0].is_file(), "src/{module}.rs (or src/{module}/mod.rs) is missing: update the list of core modules");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for f in forbidden {
                    if code.contains(f) {
                        found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(found.is_empty(), "the geometry core reads files:\n{}", found.join("\n"));
}

#[test]
fn the_command_line_restates_no_default() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let mut found = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let file = e.unwrap().path();
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let Some(rest) = line.split("default_value_t = ").nth(1) else { continue };
            let value: String = rest.chars().take_while(|c| !matches!(c, ',' | ')')).collect();
            let number = value.trim().replace('_', "");
            if number.parse::<f64>().is_ok_and(|v| v != 0.0) {
                found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "command-line defaults written as numbers (read them from their owner):\n{}", found.join("\n"));
}
