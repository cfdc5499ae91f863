//! LAS/LAZ point clouds through the `las` crate.
