//! Energy integral and normalization (being written).
