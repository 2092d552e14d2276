//! Simulation over time (see below).
