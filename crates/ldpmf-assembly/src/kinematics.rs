//! (owner: assembly helper)
