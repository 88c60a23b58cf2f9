//! Closest points between two 3-D segments (closed form).
