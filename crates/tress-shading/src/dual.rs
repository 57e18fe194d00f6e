//! Dual scattering (being written).
