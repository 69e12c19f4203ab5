//! Gain tuner (work in progress).
