//! The element types of snapshot columns.

use crate::recording::{Column, Snapshot};
use glam::DVec3;

/// A value a per-particle column holds, and its snapshot [`Column`].
pub trait ColumnValue: Copy + Default + Send + Sync + 'static {
    /// The column of these values, in particle-id order.
    fn column(values: Vec<Self>) -> Column;
    /// The values of a column of this type (None if it holds another type).
    fn values(column: &Column) -> Option<&[Self]>;

    /// The values of snapshot column `name`, or why there are none.
    fn of_snapshot<'a>(s: &'a Snapshot, name: &str) -> Result<&'a [Self], String> {
        match s.column(name) {
            Some(c) => Self::values(c).ok_or_else(|| {
                format!("the snapshot's column '{name}' holds another type of value")
            }),
            None => Err(format!("the snapshot lacks the column '{name}'")),
        }
    }
}

/// `ColumnValue` for a type and the [`Column`] variant that holds it.
macro_rules! column_value {
    ($($ty:ty => $variant:ident),* $(,)?) => {$(
        impl ColumnValue for $ty {
            fn column(values: Vec<Self>) -> Column {
                Column::$variant(values)
            }
            fn values(column: &Column) -> Option<&[Self]> {
                match column {
                    Column::$variant(v) => Some(v),
                    _ => None,
                }
            }
        }
    )*};
}

column_value!(u64 => U64, f64 => F64, DVec3 => Vec3);
