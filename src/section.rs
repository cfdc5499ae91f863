//! Cross-sections at any station (being written).
