//! Terrain TINs (being written).
