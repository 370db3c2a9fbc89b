pub mod bench;
pub mod convergence;
pub mod run;
