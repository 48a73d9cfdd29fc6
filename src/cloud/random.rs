//! OpenFOAM's random stream: Rand48 (the 48-bit linear congruential generator of `drand48`) with
//! doubles drawn as libstdc++'s `std::uniform_real_distribution<double>` draws them. Portable and
//! reproducible: the same seed gives the same numbers on every machine and for any thread count.

const A: u64 = 0x5_DEEC_E66D;
const C: u64 = 0xB;
const MASK: u64 = (1 << 48) - 1;

/// A Rand48 stream with OpenFOAM's seeding (`Random(seed)`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rand48 {
    state: u64,
}

impl Rand48 {
    /// The stream OpenFOAM's `Random(seed)` gives (the cloud uses seed 0 in serial runs).
    pub fn new(seed: u32) -> Self {
        Rand48 {
            state: ((u64::from(seed) << 16) | 0x330E) & MASK,
        }
    }

    /// The raw 48-bit state (for restart files).
    pub fn state(&self) -> u64 {
        self.state
    }

    /// A stream at a given raw state.
    pub fn from_state(state: u64) -> Self {
        Rand48 {
            state: state & MASK,
        }
    }

    /// The next 31-bit output (the top bits of the state), as `lrand48`.
    pub fn next_u31(&mut self) -> u32 {
        self.state = (A.wrapping_mul(self.state).wrapping_add(C)) & MASK;
        (self.state >> 17) as u32
    }

    /// A double in [0, 1): libstdc++'s `generate_canonical<double, 53>` over a 2^31-range engine
    /// takes two draws, `(g1 + g2·2^31) / 2^62`, and maps a result of 1 to the largest double below 1.
    pub fn sample01(&mut self) -> f64 {
        let r = (1u64 << 31) as f64;
        let g1 = self.next_u31() as f64;
        let g2 = self.next_u31() as f64;
        let v = (g1 + g2 * r) / (r * r);
        if v >= 1.0 {
            1.0 - f64::EPSILON / 2.0
        } else {
            v
        }
    }

    /// `position(a, b)`: a + u (b - a).
    pub fn position(&mut self, a: f64, b: f64) -> f64 {
        a + self.sample01() * (b - a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_glibc_and_libstdcxx() {
        // Reference values printed by glibc (srand48(0); lrand48()) and by libstdc++
        // (std::uniform_real_distribution<double>(0, 1) over an lrand48 engine of range 2^31),
        // compiled with Debian's gcc 12 on this project's machine.
        let mut r = Rand48::new(0);
        let first: Vec<u32> = (0..3).map(|_| r.next_u31()).collect();
        assert_eq!(first, vec![366850414, 1610402240, 206956554]);
        let mut r = Rand48::new(0);
        let u: Vec<f64> = (0..3).map(|_| r.sample01()).collect();
        assert_eq!(
            u,
            vec![
                0.7499019802412149,
                0.870_465_226_981_961_9,
                0.785_799_258_657_406_7
            ]
        );
    }
}
