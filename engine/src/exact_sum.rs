//! Sums of f64 that do not depend on the order of their terms: every term is
//! added exactly into a fixed-point accumulator wide enough for any double
//! (a "superaccumulator", after Neal 2015, arXiv:1505.05571), and the exact
//! total is rounded once. So a diagnostic summed over the particles gives
//! the same bits on any number of threads and of ranks, however the
//! particles are split between them.

/// Bits per limb; a limb holds a signed multiple of 2^(32k − 1074).
const LIMB_BITS: u32 = 32;
/// 2046 bit positions of a double's mantissa, the 85 bits a shifted
/// mantissa spans, and room for carries.
const LIMBS: usize = 68;
/// Terms added before the limbs are normalised (each adds < 2^32 to a limb,
/// so an i64 limb takes 2^31 of them).
const ADDS_BEFORE_CARRY: u32 = 1 << 30;

/// An exact running sum of f64 terms.
#[derive(Clone, Debug)]
pub struct ExactSum {
    limbs: [i64; LIMBS],
    adds: u32,
    /// The sum of the infinite and NaN terms (0 if none).
    special: f64,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum {
            limbs: [0; LIMBS],
            adds: 0,
            special: 0.0,
        }
    }
}

impl ExactSum {
    pub fn new() -> ExactSum {
        ExactSum::default()
    }

    /// Adds `x` exactly.
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.special += x;
            return;
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as u32;
        let frac = bits & ((1 << 52) - 1);
        // x = ±m · 2^(p − 1074), p the bit position of m's lowest bit.
        let (m, p) = if exp == 0 {
            (frac, 0)
        } else {
            (frac | 1 << 52, exp - 1)
        };
        if m == 0 {
            return;
        }
        let (k, s) = ((p / LIMB_BITS) as usize, p % LIMB_BITS);
        let wide = (m as u128) << s;
        let sign = if x < 0.0 { -1 } else { 1 };
        for (j, limb) in self.limbs[k..k + 3].iter_mut().enumerate() {
            *limb += sign * ((wide >> (LIMB_BITS * j as u32)) as i64 & 0xffff_ffff);
        }
        self.adds += 1;
        if self.adds == ADDS_BEFORE_CARRY {
            self.carry();
        }
    }

    /// Adds another sum exactly.
    pub fn merge(&mut self, other: &ExactSum) {
        let mut o = other.clone();
        o.carry();
        self.carry();
        for (a, b) in self.limbs.iter_mut().zip(o.limbs) {
            *a += b;
        }
        self.special += other.special;
        self.carry();
    }

    /// Brings every limb but the top one into [0, 2^32): then the limbs are
    /// a unique representation of the exact sum.
    fn carry(&mut self) {
        for k in 0..LIMBS - 1 {
            let c = self.limbs[k] >> LIMB_BITS;
            self.limbs[k] -= c << LIMB_BITS;
            self.limbs[k + 1] += c;
        }
        self.adds = 0;
    }

    /// The exact sum, rounded to a double (a function of the exact value
    /// only, so of no order of the terms).
    pub fn value(&self) -> f64 {
        if self.special != 0.0 || self.special.is_nan() {
            return self.special;
        }
        let mut s = self.clone();
        s.carry();
        let negative = s.limbs[LIMBS - 1] < 0;
        if negative {
            s.limbs.iter_mut().for_each(|l| *l = -*l);
            s.carry();
        }
        let Some(top) = (0..LIMBS).rev().find(|&k| s.limbs[k] != 0) else {
            return 0.0;
        };
        // The three highest limbs hold ≥ 65 significant bits: enough for a
        // deterministic rounding (u128 → f64 rounds to nearest).
        let low = top.saturating_sub(2);
        let mut wide: u128 = 0;
        for k in (low..=top).rev() {
            wide = (wide << LIMB_BITS) | s.limbs[k] as u128;
        }
        let shift = (LIMB_BITS as i32) * low as i32 - 1074;
        let v = scale(wide as f64, shift);
        if negative { -v } else { v }
    }

    /// The limbs, normalised, for sending to other ranks (and the special sum).
    pub fn to_parts(&self) -> (Vec<i64>, f64) {
        let mut s = self.clone();
        s.carry();
        (s.limbs.to_vec(), s.special)
    }

    /// The sum of parts made by [`to_parts`](Self::to_parts).
    pub fn from_parts(limbs: &[i64], special: f64) -> ExactSum {
        let mut s = ExactSum::default();
        s.limbs.copy_from_slice(limbs);
        s.special = special;
        s
    }
}

/// v · 2^e without overflow or underflow in the intermediate powers.
fn scale(v: f64, e: i32) -> f64 {
    let mut v = v;
    let mut e = e;
    while e > 1000 {
        v *= 2f64.powi(1000);
        e -= 1000;
    }
    while e < -1000 {
        v *= 2f64.powi(-1000);
        e += 1000;
    }
    v * 2f64.powi(e)
}

impl FromIterator<f64> for ExactSum {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> ExactSum {
        let mut s = ExactSum::new();
        iter.into_iter().for_each(|x| s.add(x));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(k: &mut u64) -> f64 {
        *k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*k >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn small_integer_sums_are_exact() {
        let s: ExactSum = [1.0, 2.0, -0.5, 1e-300, -1e-300, 3.25]
            .into_iter()
            .collect();
        assert_eq!(s.value(), 5.75);
        let s: ExactSum = [1e16, 1.0, -1e16].into_iter().collect();
        assert_eq!(s.value(), 1.0, "naive summation gives 0 here");
        assert_eq!(ExactSum::new().value(), 0.0);
        let s: ExactSum = [-2.5, -1e-320, f64::MAX, -f64::MAX].into_iter().collect();
        assert_eq!(s.value(), -2.5);
    }

    #[test]
    fn any_order_and_any_split_give_the_same_bits() {
        let mut k = 7;
        let terms: Vec<f64> = (0..5000)
            .map(|i| {
                let x = lcg(&mut k) - 0.5;
                x * 10f64.powi((i % 40) - 20)
            })
            .collect();
        let forward: ExactSum = terms.iter().copied().collect();
        let backward: ExactSum = terms.iter().rev().copied().collect();
        let mut split = ExactSum::new();
        for part in terms.chunks(777) {
            split.merge(&part.iter().copied().collect());
        }
        assert_eq!(forward.value().to_bits(), backward.value().to_bits());
        assert_eq!(forward.value().to_bits(), split.value().to_bits());
        // And it is the sum: within an ulp-scale of a compensated one.
        let mut naive = 0.0;
        terms.iter().for_each(|x| naive += x);
        assert!(
            (forward.value() - naive).abs() <= 1e-12 * terms.iter().map(|x| x.abs()).sum::<f64>()
        );
        let (limbs, special) = forward.to_parts();
        assert_eq!(
            ExactSum::from_parts(&limbs, special).value(),
            forward.value()
        );
    }

    #[test]
    fn non_finite_terms_give_their_own_sum() {
        let s: ExactSum = [1.0, f64::INFINITY].into_iter().collect();
        assert_eq!(s.value(), f64::INFINITY);
        let s: ExactSum = [f64::INFINITY, f64::NEG_INFINITY].into_iter().collect();
        assert!(s.value().is_nan());
    }
}
