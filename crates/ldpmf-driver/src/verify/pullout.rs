//! Verification: pullout (owner: its helper).
