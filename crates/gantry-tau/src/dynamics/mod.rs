//! dynamics (filled in by its issue).
