//! Verification: tessellation (owner: its helper).
