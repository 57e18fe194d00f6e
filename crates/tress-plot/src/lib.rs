//! tress-plot (being written).
