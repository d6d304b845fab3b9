//! The paper's experiments as campaigns (`prrt experiment NAME`). So far: `fig2` and
//! `calibration`, executed on
//! the internal plant (the physics plant and the other experiments are the execution issue's).

pub mod atrv;
pub mod calibration;
pub mod campaign;
pub mod fig2;
mod svg;
