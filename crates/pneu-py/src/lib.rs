//! Python bindings (not yet built).
