//! GJK distance between convex polytopes.
