//! (owner: generation helper)
