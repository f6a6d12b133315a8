//! # eda-report: figures and reports of eda runs
//!
//! Paper-style SVG figures drawn with plotters ([`figures`]) and one self-contained HTML
//! report per run with the task, the metrics, the figures and a 3-D replay of the arm
//! ([`html`]). Nothing here touches the network: the report inlines everything.

pub mod figures;
pub mod html;
