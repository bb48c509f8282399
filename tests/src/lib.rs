//! End-to-end tests of sinew live in `tests/`; this library only holds shared helpers.
