//! tress-graph (being written).
