//! Snapshot messages: every particle field, in particle-id order.
//!
//! Layout of one message (little-endian):
//!
//! ```text
//! u32 H                        length of the JSON header
//! H bytes                      JSON: {"format": "spmhd.snapshot.v1", "time", "step", "dt", "n",
//!                                     "fields": [{"name", "dtype", "shape", "offset"}],
//!                                     "restart": {the run loop's state, see restart::RunState}}
//! zero padding to a multiple of 8
//! arrays                       field k starts at base + offset_k, base = align8(4 + H);
//!                              dtype "<f8" (float64) or "<u8" (uint64), C order
//! ```

use crate::components::*;
use crate::store::PluginColumns;
use crate::time::SimClock;
use bevy_ecs::prelude::*;
use glam::DVec3;

pub const SNAPSHOT_ENCODING: &str = "spmhd.snapshot.v1";

#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    U64(Vec<u64>),
    F64(Vec<f64>),
    Vec3(Vec<DVec3>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::U64(v) => v.len(),
            Column::F64(v) => v.len(),
            Column::Vec3(v) => v.len(),
        }
    }

    /// `other`'s values after this one's (None if they hold other types).
    fn append(&mut self, other: &Column) -> Option<()> {
        match (self, other) {
            (Column::U64(a), Column::U64(b)) => a.extend(b),
            (Column::F64(a), Column::F64(b)) => a.extend(b),
            (Column::Vec3(a), Column::Vec3(b)) => a.extend(b),
            _ => return None,
        }
        Some(())
    }

    /// The values at `order`.
    fn permuted(&self, order: &[usize]) -> Column {
        match self {
            Column::U64(v) => Column::U64(order.iter().map(|&k| v[k]).collect()),
            Column::F64(v) => Column::F64(order.iter().map(|&k| v[k]).collect()),
            Column::Vec3(v) => Column::Vec3(order.iter().map(|&k| v[k]).collect()),
        }
    }
}

/// What a listing of frames shows of each ([`Snapshot::decode_header`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameHeader {
    pub time: f64,
    pub step: u64,
    pub particles: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub time: f64,
    pub step: u64,
    pub dt: f64,
    pub columns: Vec<(String, Column)>,
    /// The run loop's state for resuming (`RunState` as JSON), or null.
    pub restart: serde_json::Value,
}

impl Snapshot {
    /// One snapshot of the particles of `parts` (the ranks' snapshots of the
    /// same moment), in particle-id order as [`collect_snapshot`] gives them.
    pub fn merged(parts: Vec<Snapshot>) -> Result<Snapshot, String> {
        let mut parts = parts.into_iter();
        let mut all = parts.next().ok_or("no snapshots to merge")?;
        for p in parts {
            for ((name, c), (other, o)) in all.columns.iter_mut().zip(&p.columns) {
                if name != other || c.append(o).is_none() {
                    return Err(format!("the ranks' snapshots differ in column '{name}'"));
                }
            }
        }
        let Some(Column::U64(ids)) = all.column("id") else {
            return Err("a snapshot without particle ids".into());
        };
        let mut order: Vec<usize> = (0..ids.len()).collect();
        order.sort_unstable_by_key(|&k| ids[k]);
        for (_, c) in &mut all.columns {
            *c = c.permuted(&order);
        }
        Ok(all)
    }

    pub fn n(&self) -> usize {
        self.columns.first().map(|c| c.1.len()).unwrap_or(0)
    }

    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.0 == name).map(|c| &c.1)
    }

    /// The first particle (in id order) with a non-finite value, or with a
    /// smoothing length or mass that is not positive: (id, field).
    pub fn first_unusable(&self) -> Option<(u64, String)> {
        let ids = match self.column("id") {
            Some(Column::U64(v)) => v.clone(),
            _ => (0..self.n() as u64).collect(),
        };
        (0..self.n()).find_map(|i| {
            self.columns.iter().find_map(|(name, col)| {
                let ok = match col {
                    Column::U64(_) => true,
                    Column::F64(v) if name == "h" || name == "mass" => {
                        v[i] > 0.0 && v[i].is_finite()
                    }
                    Column::F64(v) => v[i].is_finite(),
                    Column::Vec3(v) => v[i].is_finite(),
                };
                (!ok).then(|| (ids[i], name.clone()))
            })
        })
    }

    pub fn encode(&self) -> Vec<u8> {
        let n = self.n();
        let mut fields = Vec::new();
        let mut offset = 0usize;
        for (name, col) in &self.columns {
            let (dtype, shape, bytes) = match col {
                Column::U64(_) => ("<u8", vec![n], 8 * n),
                Column::F64(_) => ("<f8", vec![n], 8 * n),
                Column::Vec3(_) => ("<f8", vec![n, 3], 24 * n),
            };
            fields.push(
                serde_json::json!({"name": name, "dtype": dtype, "shape": shape, "offset": offset}),
            );
            offset += bytes;
        }
        let header = serde_json::json!({
            "format": SNAPSHOT_ENCODING, "time": self.time, "step": self.step, "dt": self.dt,
            "n": n, "fields": fields, "restart": self.restart,
        })
        .to_string();
        let base = (4 + header.len()).div_ceil(8) * 8;
        let mut out = Vec::with_capacity(base + offset);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.resize(base, 0);
        for (_, col) in &self.columns {
            match col {
                Column::U64(v) => v
                    .iter()
                    .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
                Column::F64(v) => v
                    .iter()
                    .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
                Column::Vec3(v) => v.iter().for_each(|x| {
                    for c in [x.x, x.y, x.z] {
                        out.extend_from_slice(&c.to_le_bytes());
                    }
                }),
            }
        }
        out
    }

    /// The JSON header of an encoded snapshot and where its columns start.
    fn header_of(data: &[u8]) -> Result<(serde_json::Value, usize), String> {
        let bad = |why: &str| format!("not a {SNAPSHOT_ENCODING} message: {why}");
        if data.len() < 4 {
            return Err(bad("too short"));
        }
        let hlen = u32::from_le_bytes(data[..4].try_into().unwrap()) as usize;
        let header_bytes = data
            .get(4..4 + hlen)
            .ok_or_else(|| bad("header truncated"))?;
        let header: serde_json::Value =
            serde_json::from_slice(header_bytes).map_err(|e| bad(&format!("header: {e}")))?;
        Ok((header, (4 + hlen).div_ceil(8) * 8))
    }

    /// The time, step and particle count of an encoded snapshot, from its
    /// header alone (a listing of frames decodes no column).
    pub fn decode_header(data: &[u8]) -> Result<FrameHeader, String> {
        let (header, _) = Self::header_of(data)?;
        let bad = |k: &str| format!("not a {SNAPSHOT_ENCODING} message: no '{k}'");
        Ok(FrameHeader {
            time: header["time"].as_f64().ok_or_else(|| bad("time"))?,
            step: header["step"].as_u64().unwrap_or(0),
            particles: header["n"].as_u64().ok_or_else(|| bad("n"))? as usize,
        })
    }

    pub fn decode(data: &[u8]) -> Result<Snapshot, String> {
        let bad = |why: &str| format!("not a {SNAPSHOT_ENCODING} message: {why}");
        let (header, base) = Self::header_of(data)?;
        let num = |k: &str| {
            header
                .get(k)
                .and_then(|v| v.as_f64())
                .ok_or_else(|| bad(&format!("no '{k}'")))
        };
        let n = header
            .get("n")
            .and_then(|v| v.as_u64())
            .ok_or_else(|| bad("no 'n'"))? as usize;
        let mut columns = Vec::new();
        for f in header
            .get("fields")
            .and_then(|f| f.as_array())
            .ok_or_else(|| bad("no fields"))?
        {
            let name = f["name"]
                .as_str()
                .ok_or_else(|| bad("field without name"))?
                .to_string();
            let off = base
                + f["offset"]
                    .as_u64()
                    .ok_or_else(|| bad("field without offset"))? as usize;
            let width = f["shape"].as_array().map(|s| s.len()).unwrap_or(1);
            let words = |count: usize| -> Result<_, String> {
                let bytes = data
                    .get(off..off + 8 * count)
                    .ok_or_else(|| bad(&format!("field {name} truncated")))?;
                Ok(bytes
                    .chunks_exact(8)
                    .map(|c| <[u8; 8]>::try_from(c).expect("8 bytes")))
            };
            let col = match (f["dtype"].as_str(), width) {
                (Some("<u8"), 1) => Column::U64(words(n)?.map(u64::from_le_bytes).collect()),
                (Some("<f8"), 1) => Column::F64(words(n)?.map(f64::from_le_bytes).collect()),
                (Some("<f8"), 2) => {
                    let w: Vec<f64> = words(3 * n)?.map(f64::from_le_bytes).collect();
                    Column::Vec3(
                        w.chunks_exact(3)
                            .map(|c| DVec3::new(c[0], c[1], c[2]))
                            .collect(),
                    )
                }
                _ => return Err(bad(&format!("field {name} has an unknown dtype/shape"))),
            };
            columns.push((name, col));
        }
        Ok(Snapshot {
            time: num("time")?,
            step: header.get("step").and_then(|v| v.as_u64()).unwrap_or(0),
            dt: num("dt")?,
            columns,
            restart: header
                .get("restart")
                .cloned()
                .unwrap_or(serde_json::Value::Null),
        })
    }
}

/// Reads every recorded particle field (the core's and the plugins'
/// [`ParticleColumn`](crate::store::ParticleColumn)s) from the world, ordered
/// by particle id.
pub fn collect_snapshot(world: &mut World) -> Snapshot {
    let clock = *world.resource::<SimClock>();
    let mut rows: Vec<(u64, Entity, bool)> = world
        .query::<(Entity, &ParticleId, Has<Frozen>)>()
        .iter(world)
        .map(|(e, id, frozen)| (id.0, e, frozen))
        .collect();
    rows.sort_by_key(|r| r.0);
    let entities: Vec<Entity> = rows.iter().map(|r| r.1).collect();
    let mut columns = ParticleBundle::recorded_columns(world, &entities);
    columns.push((
        "frozen".into(),
        Column::U64(rows.iter().map(|r| r.2 as u64).collect()),
    ));
    if let Some(plugins) = world.get_resource::<PluginColumns>() {
        columns.extend(plugins.recorded(world, &entities));
    }
    Snapshot {
        time: clock.t,
        step: clock.step,
        dt: clock.dt,
        columns,
        restart: serde_json::Value::Null,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_decode_round_trip() {
        let s = Snapshot {
            time: 0.25,
            step: 7,
            dt: 1e-3,
            columns: vec![
                ("id".into(), Column::U64(vec![0, 1, 2])),
                ("rho".into(), Column::F64(vec![1.0, 2.0, f64::MIN_POSITIVE])),
                (
                    "pos".into(),
                    Column::Vec3(vec![DVec3::X, DVec3::Y, DVec3::new(0.1, -0.2, 3e-300)]),
                ),
            ],
            // Floats in the JSON header must survive exactly (resume is bitwise).
            restart: serde_json::json!({"dt_next": 1.0e-3 / 3.0, "t": 0.1 + 0.2}),
        };
        let bytes = s.encode();
        assert_eq!(Snapshot::decode(&bytes).unwrap(), s);
        assert!(Snapshot::decode(&bytes[..bytes.len() - 3]).is_err());
    }
}
