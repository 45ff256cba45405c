//! Facet traction: matrix plus bridging fibers (owner: fiber helper).
