//! A case on disk: controlDict and time control, time-directory names, atomic writing.
