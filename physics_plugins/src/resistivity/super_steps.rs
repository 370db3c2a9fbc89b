//! Super-time-stepping (Alexiades, Amiez & Gremaud 1996): N forward-Euler
//! sub-steps
//!
//! τ_j = Δt_expl / [(ν − 1) cos((2j − 1)π/(2N)) + 1 + ν],  j = 1..N,
//!
//! whose product of amplification factors stays within [−1, 1] over the whole
//! spectrum the explicit step Δt_expl resolves, while their sum, the super-step,
//! approaches N²Δt_expl for ν → 0 (N/(2√ν) · [(1+√ν)^{2N} − (1−√ν)^{2N}] /
//! [(1+√ν)^{2N} + (1−√ν)^{2N}] Δt_expl). First order in time; ν ≈ 0.01 and
//! N ≈ 5 as Tsukamoto, Iwasaki & Inutsuka (2013) use for Ohmic diffusion.

/// ν and the sub-steps allowed before the MHD step is limited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperSteps {
    pub nu: f64,
    pub max_substeps: usize,
}

impl SuperSteps {
    /// The N sub-steps τ_j of one super-step, for the explicit step `base`.
    pub fn cycle(&self, n: usize, base: f64) -> Vec<f64> {
        let nu = self.nu;
        (1..=n)
            .map(|j| {
                let c = ((2 * j - 1) as f64 * std::f64::consts::PI / (2 * n) as f64).cos();
                base / ((nu - 1.0) * c + 1.0 + nu)
            })
            .collect()
    }

    /// The longest super-step of `max_substeps` sub-steps.
    pub fn longest(&self, base: f64) -> f64 {
        self.cycle(self.max_substeps, base).iter().sum()
    }

    /// Sub-steps covering exactly `dt`: the fewest whose super-step reaches
    /// `dt` (more than `max_substeps` if h shrank since the step was chosen),
    /// scaled down to sum to `dt` (shorter sub-steps stay stable).
    pub fn substeps(&self, dt: f64, base: f64) -> Vec<f64> {
        if !base.is_finite() {
            return vec![dt];
        }
        let mut n = 1;
        let mut cycle = self.cycle(n, base);
        while cycle.iter().sum::<f64>() < dt {
            n += 1;
            cycle = self.cycle(n, base);
        }
        let scale = dt / cycle.iter().sum::<f64>();
        cycle.into_iter().map(|t| t * scale).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn super_step_matches_closed_form_and_stays_stable() {
        let s = SuperSteps {
            nu: 0.01,
            max_substeps: 5,
        };
        let (n, q) = (5, 0.1_f64);
        let (a, b) = ((1.0 + q).powi(2 * n), (1.0 - q).powi(2 * n));
        let closed = n as f64 / (2.0 * q) * (a - b) / (a + b);
        assert!(
            (s.longest(1.0) - closed).abs() < 1e-12 * closed,
            "{}",
            s.longest(1.0)
        );
        // Every mode the explicit step resolves (λ Δt_expl ∈ [0, 2]) is damped.
        for k in 0..=2000 {
            let lambda = 2.0 * k as f64 / 2000.0;
            let g: f64 = s
                .cycle(n as usize, 1.0)
                .iter()
                .map(|t| 1.0 - t * lambda)
                .product();
            assert!(g.abs() <= 1.0 + 1e-12, "λ = {lambda}: |G| = {}", g.abs());
        }
        let sub = s.substeps(7.3, 1.0);
        assert!((sub.iter().sum::<f64>() - 7.3).abs() < 1e-12);
        assert!(s.cycle(sub.len() - 1, 1.0).iter().sum::<f64>() < 7.3);
    }
}
