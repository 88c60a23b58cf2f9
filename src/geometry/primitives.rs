//! Coarse primitives.
