//! (owner: tessellation helper)
