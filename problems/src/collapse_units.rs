//! Physical units of the collapse (seed §2.2.6, "無次元化"): the code's
//! G = c_s = ρ0 = 1 read in cgs from the cloud's mass M0 and sound speed c_s.
//!
//! R0 = α 2GM0/(5c_s²) (seed eq. 2.13), ρ0 = M0/(4πR0³/3), and then
//! t_u = 1/√(Gρ0), L_u = c_s t_u, M_u = ρ0 L_u³, v_u = c_s, and for the field
//! B_u = √(4πρ0) c_s: the code's B has the √(4π) of Gaussian units divided
//! out (seed §1.2), so B_Gauss = B_code · B_u. With M0 = 1 M☉ and c_s = 0.188
//! km/s (10 K, mean molecular weight 2.34) this gives the seed's R0 = 3.0e3 au
//! and B0 = 15 μG at α = 0.3, Γ = 0.001.

use serde_json::json;
use spmhd_engine::units::CodeUnits;
use std::f64::consts::PI;

/// Gravitational constant (cgs).
const G: f64 = 6.674e-8;
const M_SUN: f64 = 1.989e33;
const AU: f64 = 1.496e13;
const YEAR: f64 = 3.156e7;

/// One code unit of each quantity, in cgs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalUnits {
    pub length_cm: f64,
    pub time_s: f64,
    pub velocity_cm_s: f64,
    pub density_g_cm3: f64,
    pub mass_g: f64,
    pub field_gauss: f64,
}

impl PhysicalUnits {
    /// For a cloud of `mass_msun` solar masses, sound speed `sound_speed_kms`
    /// and thermal-to-gravitational energy ratio `alpha`.
    pub fn of_cloud(alpha: f64, mass_msun: f64, sound_speed_kms: f64) -> PhysicalUnits {
        let m0 = mass_msun * M_SUN;
        let cs = sound_speed_kms * 1e5;
        let r0 = alpha * 2.0 * G * m0 / (5.0 * cs * cs);
        let rho0 = m0 / (4.0 / 3.0 * PI * r0.powi(3));
        let time = 1.0 / (G * rho0).sqrt();
        let length = cs * time;
        PhysicalUnits {
            length_cm: length,
            time_s: time,
            velocity_cm_s: cs,
            density_g_cm3: rho0,
            mass_g: rho0 * length.powi(3),
            field_gauss: (4.0 * PI * rho0).sqrt() * cs,
        }
    }

    pub fn length_au(&self) -> f64 {
        self.length_cm / AU
    }

    pub fn time_yr(&self) -> f64 {
        self.time_s / YEAR
    }

    pub fn velocity_kms(&self) -> f64 {
        self.velocity_cm_s / 1e5
    }

    pub fn mass_msun(&self) -> f64 {
        self.mass_g / M_SUN
    }

    pub fn field_microgauss(&self) -> f64 {
        self.field_gauss * 1e6
    }

    /// The run's unit system (`/run/info`'s `units`): the base units of
    /// G = c_s = ρ0 = 1.
    pub fn code_units(&self) -> CodeUnits {
        CodeUnits::physical(
            [
                "L_u = c_s/sqrt(G rho0)",
                "M_u = rho0 L_u^3",
                "t_u = 1/sqrt(G rho0)",
            ],
            [self.length_cm, self.mass_g, self.time_s],
        )
    }

    /// The units as recorded in `/run/info` (`physical_units`) for plots.
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "length_au": self.length_au(),
            "time_yr": self.time_yr(),
            "velocity_kms": self.velocity_kms(),
            "density_g_cm3": self.density_g_cm3,
            "mass_msun": self.mass_msun(),
            "field_microgauss": self.field_microgauss(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seeds_default_cloud_in_physical_units() {
        let alpha = 0.3;
        let u = PhysicalUnits::of_cloud(alpha, 1.0, 0.188);
        // R0 in code units is √(15/(8πα)) (seed eq. 2.17); the seed quotes
        // 3.0e3 au, 0.0485 pc × α, and B0 = 43.4 μG Γ^½/α² = 15 μG.
        let r0_au = (15.0 / (8.0 * PI * alpha)).sqrt() * u.length_au();
        assert!((r0_au / 3.0e3 - 1.0).abs() < 0.01, "R0 = {r0_au} au");
        let b0_ug = (3.0 * 0.001 / alpha).sqrt() * u.field_microgauss();
        let b0_seed = 43.4 * 0.001f64.sqrt() / (alpha * alpha);
        assert!(
            (b0_ug / b0_seed - 1.0).abs() < 0.01,
            "B0 = {b0_ug} μG against {b0_seed}"
        );
        // The cloud holds M0: (4π/3) R0³ code masses.
        let m_code = 4.0 / 3.0 * PI * (15.0 / (8.0 * PI * alpha)).powf(1.5);
        assert!((m_code * u.mass_msun() - 1.0).abs() < 1e-12);
    }
}
