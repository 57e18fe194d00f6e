//! The physical reference model (being written).
