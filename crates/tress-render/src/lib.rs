//! tress-render (being written).
