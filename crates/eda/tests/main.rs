#![allow(missing_docs)]
//! Integration tests of the core crate, built as one binary.

mod alloc_count;
mod chain;
mod common;
mod dmp;
mod dynamics;
mod fuzz;
mod log;
mod primitives;
mod spatial;
mod urdf;
