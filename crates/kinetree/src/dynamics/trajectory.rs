//! Inverse dynamics along a motion.
