//! Device drivers (work in progress).
