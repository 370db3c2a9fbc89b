pub mod bench;
pub mod convergence;
pub mod cost_error;
pub mod export;
pub mod growth;
pub mod replay;
pub mod run;
pub mod scan;
