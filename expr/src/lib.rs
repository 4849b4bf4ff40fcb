//! Expressions in x, y, z (placeholder: being written).
