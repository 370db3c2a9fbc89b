//! `param.toml`: the seed's sections and keys (§2.1.3), declared by the core,
//! by each physics plugin and by each problem, validated in one place.
//!
//! Every key is optional: its value is the problem's default unless the file or
//! a `--set Section.Key=VALUE` override gives one. Bad input is a [`ParamError`]
//! with a one-line message naming the key and what is allowed.

mod core_keys;
mod schema;
mod value;

pub use core_keys::declare_core_params;
pub use schema::{Check, ParamError, ParamSchema, ParamSpec, Params};
pub use value::{ParamKind, ParamValue};

#[cfg(test)]
mod tests;
