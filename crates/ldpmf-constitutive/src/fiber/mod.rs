//! Fiber-matrix law (owner: fiber helper).
