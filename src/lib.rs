//! # tunnelscan
//!
//! Scan-vs-BIM monitoring of tunnels, after *Tunnel Point Cloud and BIM Model
//! Integration for Cross-section Monitoring* (the "paper"):
//!
//! - [`alignment`] — the road centreline, a piecewise cubic Hermite curve through
//!   surveyed piles (paper §2.3), its section frames and point location;
//! - [`profile`] — design cross-sections: the straight-wall arch template
//!   (paper Fig. 8) and user-drawn profiles, possibly varying along the tunnel;
//! - [`model`] — the BIM sweep of the profile along the centreline in units of
//!   length `S` (paper Fig. 3);
//! - [`registration`] — the rigid scan→BIM transform from feature-point pairs by
//!   SVD (paper §3.1, eqs. 1–8, with the reflection fix);
//! - [`mesh`] — triangle meshes and their closed-form checks;
//! - [`io`] — files in and out (CSV, TOML, OBJ, PLY, LAS/LAZ);
//! - [`svg`] — drawings of profiles and sections.
//!
//! Geometry never reads files or prints: [`io`] turns records into domain types.

pub mod alignment;
pub mod error;
pub mod io;
pub mod math;
pub mod mesh;
pub mod model;
pub mod profile;
pub mod registration;
pub mod svg;

pub use error::{Error, Result};
