//! Synthetic terrestrial laser scans of a BIM model (being written).
