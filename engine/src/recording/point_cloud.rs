//! Snapshots as `foxglove.PointCloud` messages, so the Foxglove app plays a
//! recording back as a moving point cloud (coloured by ρ, |B| or P) with no
//! code of ours. Each point is six little-endian float64: x, y, z, rho, bmag, P
//! (z = 0 in 2-D). The `/snapshot` channel stays the exact, restartable record.

use super::snapshot::{Column, Snapshot};
use foxglove::Encode;
use foxglove::schemas::packed_element_field::NumericType;
use foxglove::schemas::{PackedElementField, PointCloud, Timestamp};

pub const TOPIC_POINT_CLOUD: &str = "/particles";

const FIELDS: [&str; 6] = ["x", "y", "z", "rho", "bmag", "P"];
const STRIDE: usize = FIELDS.len() * 8;

/// The schema record of the channel: (name, encoding, data).
pub fn schema() -> (String, String, Vec<u8>) {
    let s = PointCloud::get_schema().expect("foxglove.PointCloud has a schema");
    (s.name, s.encoding, s.data.into_owned())
}

pub fn message_encoding() -> String {
    PointCloud::get_message_encoding()
}

/// The snapshot's particles as an encoded point cloud stamped with the
/// message's log time (ns); `None` if the snapshot lacks positions, density,
/// field or pressure.
pub fn encode(s: &Snapshot, log_time_ns: u64) -> Option<Vec<u8>> {
    let (
        Some(Column::Vec3(pos)),
        Some(Column::F64(rho)),
        Some(Column::Vec3(b)),
        Some(Column::F64(p)),
    ) = (
        s.column("pos"),
        s.column("rho"),
        s.column("B"),
        s.column("P"),
    )
    else {
        return None;
    };
    let mut data = Vec::with_capacity(pos.len() * STRIDE);
    for i in 0..pos.len() {
        for v in [pos[i].x, pos[i].y, pos[i].z, rho[i], b[i].length(), p[i]] {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let fields = FIELDS
        .iter()
        .enumerate()
        .map(|(k, name)| PackedElementField {
            name: name.to_string(),
            offset: (8 * k) as u32,
            r#type: NumericType::Float64 as i32,
        })
        .collect();
    let stamp = Timestamp::new_checked(
        u32::try_from(log_time_ns / 1_000_000_000).unwrap_or(u32::MAX),
        (log_time_ns % 1_000_000_000) as u32,
    );
    let msg = PointCloud {
        timestamp: Some(stamp.unwrap_or(Timestamp::MAX)),
        frame_id: "box".into(),
        pose: None,
        point_stride: STRIDE as u32,
        fields,
        data: data.into(),
    };
    let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(0) + 64);
    msg.encode(&mut buf).ok()?;
    Some(buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Decode;
    use glam::DVec3;

    #[test]
    fn points_carry_position_density_field_and_pressure() {
        let s = Snapshot {
            time: 1.25,
            step: 3,
            dt: 0.1,
            columns: vec![
                (
                    "pos".into(),
                    Column::Vec3(vec![DVec3::new(0.1, 0.2, 0.0), DVec3::new(0.5, 0.6, 0.7)]),
                ),
                ("rho".into(), Column::F64(vec![1.0, 2.0])),
                (
                    "B".into(),
                    Column::Vec3(vec![DVec3::new(3.0, 4.0, 0.0), DVec3::ZERO]),
                ),
                ("P".into(), Column::F64(vec![0.5, 0.25])),
            ],
            restart: serde_json::Value::Null,
        };
        let msg = PointCloud::decode(encode(&s, 1_250_000_000).unwrap().as_slice()).unwrap();
        assert_eq!(msg.point_stride, 48);
        assert_eq!(
            msg.fields
                .iter()
                .map(|f| f.name.as_str())
                .collect::<Vec<_>>(),
            FIELDS
        );
        let at = |point: usize, field: usize| {
            let o = point * 48 + field * 8;
            f64::from_le_bytes(msg.data[o..o + 8].try_into().unwrap())
        };
        assert_eq!(
            [at(0, 0), at(0, 1), at(0, 3), at(0, 4), at(0, 5)],
            [0.1, 0.2, 1.0, 5.0, 0.5]
        );
        assert_eq!([at(1, 2), at(1, 3), at(1, 4)], [0.7, 2.0, 0.0]);
        let ts = msg.timestamp.unwrap();
        assert_eq!((ts.sec(), ts.nsec()), (1, 250_000_000));
    }
}
