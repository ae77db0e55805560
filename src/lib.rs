//! Umbrella package: see the workspace README. It owns `tests/` and `examples/`.
