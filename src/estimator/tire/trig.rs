//! Inlined `atan`, `sin` and `cos` for the per-sample Magic Formula evaluation: the AUKF
//! evaluates about a hundred of them per sample, and the libm calls cost 3.5 µs of a
//! sample budget of about 1 µs (docs/benchmarks.md). Relative error below 3·10⁻¹⁶ (atan)
//! and absolute error below 4·10⁻¹⁶ (sin, cos on [−π, π]); the tests sweep both against std.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Cephes `atan` (S. L. Moshier): reduction to |x| ≤ 0.66 and a degree 4/5 rational.
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306e1,
        1.650_270_098_316_988e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    const TAN_3PI_8: f64 = 2.414_213_562_373_095;
    const MORE_BITS: f64 = 6.123_233_995_736_766e-17;
    // Branch-free (selects), so that loops over many wheels vectorize.
    let a = x.abs();
    let (big, mid) = (a > TAN_3PI_8, a > 0.66);
    let num = if big {
        -1.0
    } else if mid {
        a - 1.0
    } else {
        a
    };
    let den = if big {
        a
    } else if mid {
        a + 1.0
    } else {
        1.0
    };
    let base = if big {
        FRAC_PI_2
    } else if mid {
        FRAC_PI_4
    } else {
        0.0
    };
    let extra = if big {
        MORE_BITS
    } else if mid {
        0.5 * MORE_BITS
    } else {
        0.0
    };
    let t = num / den;
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let r = base + (t * (z * p / q) + t + extra);
    r.copysign(x)
}

/// sin x for |x| ≤ π (the Magic Formula's C·atan(·) with C ≤ 2): reflection to
/// [−π/2, π/2] and the Taylor series to x¹⁹ (truncation (π/2)²¹/21! = 2.6·10⁻¹⁶).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    let a = x.abs();
    let r = if a > FRAC_PI_2 { PI - a } else { a };
    let z = r * r;
    // 1/(2k+1)! for k = 1..9, alternating.
    const C: [f64; 9] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
        -1.0 / 121_645_100_408_832_000.0,
    ];
    let mut p = C[8];
    for c in C[..8].iter().rev() {
        p = p * z + c;
    }
    (r + r * z * p).copysign(x)
}

/// cos x for |x| ≤ π, as sin(π/2 − |x|).
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    sin(FRAC_PI_2 - x.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan_matches_std_everywhere() {
        let mut worst = 0.0_f64;
        let mut check = |x: f64| {
            let e = ((atan(x) - x.atan()) / x.atan().abs().max(f64::MIN_POSITIVE)).abs();
            worst = worst.max(e);
        };
        for i in -200_000..=200_000 {
            check(i as f64 * 5e-5);
        }
        for i in 0..4000 {
            let x = 10f64.powf(-12.0 + i as f64 * 5e-3);
            check(x);
            check(-x);
        }
        assert!(worst < 3e-16, "{worst}");
        assert_eq!(atan(0.0), 0.0);
        assert_eq!(atan(f64::INFINITY), FRAC_PI_2);
    }

    #[test]
    fn sin_and_cos_match_std_on_minus_pi_to_pi() {
        let mut worst = 0.0_f64;
        for i in -400_000..=400_000 {
            let x = i as f64 * PI / 400_000.0;
            worst = worst
                .max((sin(x) - x.sin()).abs())
                .max((cos(x) - x.cos()).abs());
        }
        assert!(worst < 4e-16, "{worst}");
    }
}
