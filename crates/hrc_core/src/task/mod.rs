//! (reserved for its issue; see DESIGN.md)
