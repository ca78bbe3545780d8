//! Pictures of data they are given: [`chart`] (line and bar charts, SVG and
//! PNG) and [`figure`] (the paper's XY/XZ dot pictures). Nothing here runs a
//! simulation or a study.

pub mod chart;
pub mod figure;
