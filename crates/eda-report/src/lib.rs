//! # eda-report: figures and reports of eda runs
//!
//! Paper-style SVG figures of a run ([`figures`], on the plotters charts of [`chart`]), one self-contained HTML report
//! per run with the task, the metrics, the figures and a 3-D replay of the arm ([`html`]:
//! three.js inlined, a 2-D view without WebGL), and a run's files written as `eda run` writes
//! them ([`files`]). Nothing here touches the network: the report inlines everything.

pub mod chart;
pub mod figures;
pub mod files;
pub mod html;
pub mod live;
mod replay;
mod visuals;
