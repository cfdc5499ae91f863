//! C ABI of sections (being written).
