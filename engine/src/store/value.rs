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

impl ColumnValue for u64 {
    fn column(values: Vec<Self>) -> Column {
        Column::U64(values)
    }
    fn values(column: &Column) -> Option<&[Self]> {
        match column {
            Column::U64(v) => Some(v),
            _ => None,
        }
    }
}

impl ColumnValue for f64 {
    fn column(values: Vec<Self>) -> Column {
        Column::F64(values)
    }
    fn values(column: &Column) -> Option<&[Self]> {
        match column {
            Column::F64(v) => Some(v),
            _ => None,
        }
    }
}

impl ColumnValue for DVec3 {
    fn column(values: Vec<Self>) -> Column {
        Column::Vec3(values)
    }
    fn values(column: &Column) -> Option<&[Self]> {
        match column {
            Column::Vec3(v) => Some(v),
            _ => None,
        }
    }
}
