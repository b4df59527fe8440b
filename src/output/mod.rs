//! Images out (and references in): EXR, PNG preview, error metrics (DESIGN.md §6).
