//! Verification: single_tet (owner: its helper).
