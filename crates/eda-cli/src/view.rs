//! `eda run --view`: the live view served while the command's tasks run (`eda-view`), and
//! the watch each task's options carry.

use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::anyhow;
use eda_sim::PreparedTask;
use eda_view::{Feed, LiveTask, LiveView, MAX_JOINTS};

use crate::Failure;

/// The address `--view` serves on when given without one.
pub const DEFAULT_VIEW: &str = "127.0.0.1:8765";

/// A live view and its feed.
pub struct View {
    server: LiveView,
    feed: Arc<Feed>,
}

impl View {
    /// Serve on `addr`; `paced` holds each run to the wall clock (eda's simulator, whose runs
    /// would otherwise end before a viewer saw them). Every task must have at most
    /// [`MAX_JOINTS`] joints.
    pub fn start(addr: SocketAddr, paced: bool, tasks: &[PreparedTask]) -> Result<Self, Failure> {
        if let Some(t) = tasks.iter().find(|t| t.model().dof() > MAX_JOINTS) {
            return Err(Failure::Input(anyhow!(
                "--view: {} has {} joints; the live view shows at most {MAX_JOINTS}",
                t.spec().name,
                t.model().dof()
            )));
        }
        let feed = Feed::new(1);
        let feed = Arc::new(if paced { feed.paced() } else { feed });
        let server = LiveView::start(addr, feed.clone())
            .map_err(|e| Failure::Input(anyhow!("--view {addr}: {e}")))?;
        println!(
            "live view: {} (open it in a browser; the view plays at the robot's pace{})",
            server.url(),
            if paced {
                ", and the simulation runs in real time"
            } else {
                ""
            }
        );
        Ok(Self { server, feed })
    }

    /// Show `task` from now on, and the watch its options carry.
    pub fn watch(&self, task: &PreparedTask) -> Arc<dyn eda::run::Watch> {
        self.server.show(LiveTask::of(task.spec(), task.model()));
        self.feed.clone()
    }

    /// Tell the viewers the run is over, and stop serving.
    pub fn finish(self) {
        self.server.finish();
    }
}
