//! Resonances of the coupled linear system (MODEL.md §14): filled in below.
