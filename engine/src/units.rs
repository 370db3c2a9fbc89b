//! The run's unit system: what one code unit of length, mass and time is.
//!
//! Every problem has one. Most are dimensionless (the set-up's numbers, with
//! no physical scale); a problem in physical units (the collapse) declares
//! its base units in cgs with [`declare_units`]. The system is recorded in
//! `/run/info` as `units`, so readers (the Python package, its SWIFT-layout
//! HDF5) can report physical quantities. The code's B has the √(4π) of
//! Gaussian units divided out (magnetic pressure B²/2, seed §1.2), so one
//! code unit of field is √(4π M/(L T²)) gauss.

use crate::plugin::RunMetadata;
use bevy_app::App;
use serde_json::json;

/// One base unit: its name and, in a physical system, its value in cgs.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    pub name: String,
    pub cgs: Option<f64>,
}

/// Length, mass and time units of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct CodeUnits {
    pub length: BaseUnit,
    pub mass: BaseUnit,
    pub time: BaseUnit,
}

impl CodeUnits {
    /// The set-up's own numbers: no physical scale.
    pub fn dimensionless() -> CodeUnits {
        let unit = |name: &str| BaseUnit {
            name: name.into(),
            cgs: None,
        };
        CodeUnits {
            length: unit("code length"),
            mass: unit("code mass"),
            time: unit("code time"),
        }
    }

    /// Base units named `names` (length, mass, time) worth `cgs` (cm, g, s).
    pub fn physical(names: [&str; 3], cgs: [f64; 3]) -> CodeUnits {
        let unit = |i: usize| BaseUnit {
            name: names[i].into(),
            cgs: Some(cgs[i]),
        };
        CodeUnits {
            length: unit(0),
            mass: unit(1),
            time: unit(2),
        }
    }

    /// `/run/info`'s `units`: `system` ("dimensionless" or "cgs"), each base
    /// unit's name and cgs value (null when dimensionless), and the field's.
    pub fn to_json(&self) -> serde_json::Value {
        let field_gauss = match (self.length.cgs, self.mass.cgs, self.time.cgs) {
            (Some(l), Some(m), Some(t)) => Some((4.0 * std::f64::consts::PI * m / l).sqrt() / t),
            _ => None,
        };
        let system = if field_gauss.is_some() {
            "cgs"
        } else {
            "dimensionless"
        };
        let base = |u: &BaseUnit| json!({"name": u.name, "cgs": u.cgs});
        json!({
            "system": system,
            "length": base(&self.length),
            "mass": base(&self.mass),
            "time": base(&self.time),
            "field_gauss": field_gauss,
        })
    }
}

/// Records `units` as the run's unit system (replacing the core's
/// dimensionless default); call it from the problem's plugin.
pub fn declare_units(app: &mut App, units: &CodeUnits) {
    app.world_mut()
        .resource_mut::<RunMetadata>()
        .0
        .insert("units".into(), units.to_json());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_physical_system_gives_the_gaussian_field_unit() {
        // 1 cm, 1 g, 1 s: √(4π) G.
        let j = CodeUnits::physical(["cm", "g", "s"], [1.0, 1.0, 1.0]).to_json();
        assert_eq!(j["system"], "cgs");
        let b = j["field_gauss"].as_f64().unwrap();
        assert!((b - (4.0 * std::f64::consts::PI).sqrt()).abs() < 1e-12);
        let d = CodeUnits::dimensionless().to_json();
        assert_eq!(d["system"], "dimensionless");
        assert!(d["length"]["cgs"].is_null() && d["field_gauss"].is_null());
    }
}
