pub mod bench;
pub mod convergence;
pub mod export;
pub mod run;
