//! tress-hair (being written).
