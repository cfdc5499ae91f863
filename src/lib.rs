//! # tunnelscan
//!
//! Scan-vs-BIM monitoring of tunnels, after *Tunnel Point Cloud and BIM Model
//! Integration for Cross-section Monitoring* (the "paper"):
//!
//! - [`alignment`] — the road centreline, a piecewise cubic Hermite curve through
//!   surveyed piles (paper §2.3), its section frames and point location;
//! - [`axis`] — the as-built axis and profile derived from a scan alone, and
//!   the built axis against the design;
//! - [`alignment::design`] — design alignments (lines, arcs, clothoids; grades and vertical
//!   curves) as LandXML and IFC 4.3 deliver them, evaluated exactly;
//! - [`profile`] — design cross-sections: the straight-wall arch template
//!   (paper Fig. 8) and user-drawn profiles, possibly varying along the tunnel;
//! - [`model`] — the BIM sweep of the profile along the centreline in units of
//!   length `S` (paper Fig. 3);
//! - [`registration`] — the rigid scan→BIM transform from feature-point pairs by
//!   SVD (paper §3.1, eqs. 1–8, with the reflection fix);
//! - [`section`] — the cut at any station: scan, BIM and terrain in one frame,
//!   scan-vs-design deviations (paper §3.2, Fig. 11);
//! - [`terrain`] — the mountain TIN and its cut by a section plane;
//! - [`scan`] — the one pass over a scan file (LAS/LAZ) that every per-point
//!   command runs with its own stages;
//! - [`monitor`] — monitoring over time: epoch comparison, clearance gauge,
//!   the unrolled deviation map;
//! - [`simulate`] — synthetic laser scans with known truth, for tests and the demo;
//! - [`demo`] — the paper's tunnel with a simulated scan, as a ready project;
//! - [`project`] — the project file `tunnel.toml`;
//! - [`pipeline`] — the `run` workflow on a project file, as the command
//!   line, the C ABI and Python call it;
//! - [`report`] — the self-contained HTML report;
//! - [`mesh`] — triangle meshes and their closed-form checks;
//! - [`io`] — files in and out (CSV, TOML, OBJ, PLY, LAS/LAZ; IFC 4.3 and DXF out);
//! - [`svg`] — drawings of profiles and sections.
//!
//! [`ffi`] is the C ABI over all of these (header `include/tunnelscan.h`).
//!
//! Geometry never reads files or prints: [`io`] turns records into domain types
//! and [`scan`] streams them through the geometry.

pub mod alignment;
pub mod axis;
pub mod demo;
pub mod error;
pub mod ffi;
pub mod io;
pub mod math;
pub mod mesh;
pub mod model;
pub mod monitor;
pub mod pipeline;
pub mod profile;
pub mod project;
pub mod registration;
pub mod rings;
pub mod report;
pub mod scan;
pub mod section;
pub mod simulate;
pub mod svg;
pub mod terrain;

pub use error::{Error, Result};
