//! Monitoring over time (DESIGN.md "Monitoring conventions"): the same tunnel
//! scanned again and again, each epoch already in the BIM frame, and the
//! questions an owner asks — what moved since the first scan, where and by
//! how much ([`compare`]), does the structure gauge still fit ([`gauge`]),
//! and where on the lining are the deviations ([`unroll`], the developed map).
//!
//! # Input
//! Every measure here is built from per-point [`Sample`]s `(station, u, v,
//! deviation)` — what the per-point pass gives each scan point — gathered by
//! an accumulator that takes them point by point, chunk by chunk or from cut
//! [`Section`](crate::section::Section)s, and merges (for per-thread
//! accumulation): [`StationSamples`] keeps the lining points near a set of
//! monitored stations (epoch comparison, gauge); [`UnrolledMap`] sums
//! deviations into station × arc cells. Only points within a band around the
//! design intrados (default ±0.5 m, as the section statistics) count, so
//! clutter, people and the mountain do not enter a median or a gauge check.
//!
//! Angles are the profile's one convention ([`crate::profile`]): degrees at
//! the profile centre from the crown, positive to the left. Nothing here reads
//! files or prints.
//!
//! # Submodules
//! - [`samples`] — the per-point records and the station accumulator;
//! - [`compare`] — epoch displacements per station and sector, springline
//!   chord and crown changes, trends;
//! - [`gauge`] — the clearance gauge and its check against the lining;
//! - [`unroll`] — the unrolled (developed) deviation or displacement map and
//!   its raster image.

pub mod compare;
pub mod gauge;
pub mod samples;
pub mod unroll;

pub use compare::{compare_epochs, Change, CompareOptions, EpochComparison, SectorComparison, StationComparison, Trend};
pub use gauge::{check_gauge, Gauge, GaugeCheck, GaugeOptions, Intrusion};
pub use samples::{LiningPoint, Sample, StationSamples, DEFAULT_BAND, MONITORING_THICKNESS};
pub use unroll::{Cell, ColourScale, Raster, UnrolledMap, DEFAULT_CELL, DEFAULT_PIXELS};
