//! A live 3-D view of a run (`eda run … --view`): the control thread only pushes every
//! `stride`-th tick's state into a preallocated lock-free queue ([`Feed`], an
//! [`eda::run::Watch`]); a thread of its own turns the states into the arm's points and
//! serves them, with the report's 3-D page, to browsers on 127.0.0.1 over a WebSocket
//! ([`LiveView`]). Viewers that join late get the run so far.

pub mod feed;
pub mod server;

pub use feed::{Feed, Sample, MAX_JOINTS};
pub use server::{LivePhase, LiveTask, LiveView, MAX_FRAMES};
