//! Scenario files (RON): specimen, mix, fibers, seed, test (owner: generation helper).
