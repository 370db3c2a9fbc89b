//! `particle_fields!`: one line per core particle field generates its
//! component, its place in the [`ParticleBundle`](crate::components::ParticleBundle),
//! its snapshot column and its restore. The table itself is in
//! [`components`](crate::components).
//!
//! Each entry reads `Component(type) as bundle_field: (recording)`, where the
//! recording is `("name")` for a field recorded under that column name and
//! restored from it, or `(unrecorded VALUE)` for one a snapshot does not hold
//! (restored as VALUE). An entry ending in `, owner_only` is a field that
//! another rank's copy of the particle (a halo row, there for its neighbours)
//! never reads before the step's shares refresh it: it is not sent with the
//! halo ([`Part::Halo`](super::transfer::Part)), and a halo row holds its default.

/// See the [module documentation](self).
macro_rules! particle_fields {
    ($( $(#[$meta:meta])* $Comp:ident($ty:ty) as $field:ident: $rec:tt $(, $only:ident)?; )*) => {
        $(
            $(#[$meta])*
            #[derive(Component, Clone, Copy, Debug, Default)]
            pub struct $Comp(pub $ty);
        )*

        /// Everything a particle entity carries: every core field.
        #[derive(Bundle, Clone, Copy, Debug, Default)]
        pub struct ParticleBundle {
            $(pub $field: $Comp,)*
        }

        impl ParticleBundle {
            /// The snapshot names of the recorded core fields (and `frozen`).
            // One push per recorded entry (unrecorded ones expand to nothing).
            #[allow(clippy::vec_init_then_push)]
            pub(crate) fn recorded_column_names() -> Vec<&'static str> {
                let mut out = Vec::new();
                $( particle_fields!(@name $rec, out); )*
                out.push("frozen");
                out
            }

            /// The recorded core fields of `entities` (in that order), as snapshot columns.
            #[allow(clippy::vec_init_then_push)]
            pub(crate) fn recorded_columns(
                world: &World,
                entities: &[Entity],
            ) -> Vec<(String, $crate::recording::Column)> {
                let mut out = Vec::new();
                $( particle_fields!(@record $rec, out, world, entities, $Comp, $ty); )*
                out
            }

            /// The core fields of `entities` (in that order) that `part` holds,
            /// recorded or not, as columns: with [`Part::Whole`](super::transfer::Part)
            /// all a particle needs to go on in another process. Recorded
            /// fields keep their snapshot names, the others are named after
            /// their bundle field.
            pub(crate) fn state_columns(
                world: &World,
                entities: &[Entity],
                part: $crate::store::transfer::Part,
            ) -> Vec<(String, $crate::recording::Column)> {
                // One entity lookup per particle, not one per field.
                let bundles: Vec<ParticleBundle> = entities
                    .iter()
                    .map(|&e| {
                        let p = world.entity(e);
                        ParticleBundle {
                            $($field: *p.get::<$Comp>().expect("every particle has every core field"),)*
                        }
                    })
                    .collect();
                let mut out = Vec::new();
                $(
                    if part.holds(particle_fields!(@on_halo $($only)?)) {
                        out.push((
                            particle_fields!(@state_name $rec, $field).to_string(),
                            <$ty as $crate::store::ColumnValue>::column(
                                bundles.iter().map(|b| b.$field.0).collect(),
                            ),
                        ));
                    }
                )*
                out
            }

            /// The particles of [`state_columns`](Self::state_columns) of the
            /// same `part`, in their order (the fields a halo is not sent:
            /// their defaults).
            pub(crate) fn all_of_state(
                s: &$crate::recording::Snapshot,
                part: $crate::store::transfer::Part,
            ) -> Result<Vec<ParticleBundle>, String> {
                // None: a field the parcel does not hold (its default).
                $( let $field: Option<&[$ty]> = if part.holds(particle_fields!(@on_halo $($only)?)) {
                    Some(<$ty as $crate::store::ColumnValue>::of_snapshot(
                        s,
                        particle_fields!(@state_name $rec, $field),
                    )?)
                } else {
                    None
                }; )*
                Ok((0..s.n())
                    .map(|i| ParticleBundle {
                        $($field: $Comp($field.map_or_else(Default::default, |v| v[i])),)*
                    })
                    .collect())
            }

            /// Every particle of a snapshot, in its order, from its recorded fields.
            pub(crate) fn all_of_snapshot(
                s: &$crate::recording::Snapshot,
            ) -> Result<Vec<ParticleBundle>, String> {
                $( let $field = particle_fields!(@column $rec, s, $ty)?; )*
                let n = s.n();
                Ok((0..n)
                    .map(|i| ParticleBundle {
                        $($field: $Comp(particle_fields!(@value $rec, $field, i)),)*
                    })
                    .collect())
            }
        }
    };
    (@record ($name:literal), $out:ident, $world:ident, $entities:ident, $Comp:ident, $ty:ty) => {
        $out.push((
            $name.to_string(),
            <$ty as $crate::store::ColumnValue>::column(
                $entities
                    .iter()
                    .map(|&e| $world.get::<$Comp>(e).expect("every particle has every core field").0)
                    .collect(),
            ),
        ));
    };
    (@record (unrecorded $reset:expr), $($rest:tt)*) => {};
    (@on_halo) => {
        true
    };
    (@on_halo owner_only) => {
        false
    };
    (@state_name ($name:literal), $field:ident) => {
        $name
    };
    (@state_name (unrecorded $reset:expr), $field:ident) => {
        stringify!($field)
    };
    (@name ($name:literal), $out:ident) => {
        $out.push($name);
    };
    (@name (unrecorded $reset:expr), $out:ident) => {};
    (@column ($name:literal), $s:ident, $ty:ty) => {
        <$ty as $crate::store::ColumnValue>::of_snapshot($s, $name)
    };
    (@column (unrecorded $reset:expr), $s:ident, $ty:ty) => {
        Ok::<(), String>(())
    };
    (@value ($name:literal), $field:ident, $i:ident) => {
        $field[$i]
    };
    (@value (unrecorded $reset:expr), $field:ident, $i:ident) => {{
        let _ = $field;
        $reset
    }};
}

pub(crate) use particle_fields;
