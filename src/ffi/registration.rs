//! C ABI of registration (being written).
