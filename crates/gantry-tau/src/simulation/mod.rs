//! simulation (filled in by its issue).
