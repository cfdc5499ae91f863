//! Rigid scan→BIM registration (being written).
