//! The self-affine generator's Hurst exponent, measured back by height-difference scaling
//! `⟨|h(x+r) - h(x)|²⟩ ∝ r^{2H}` (independent of the Fourier filtering that made it), and
//! the generator's determinism.
//!
//! A discrete periodic surface departs from pure power-law scaling at both ends: below a few
//! grid steps the missing modes beyond the Nyquist wavenumber make it smoother (the slope
//! rises, most for small `H`), and towards the period the missing modes below `1/L` saturate
//! it (the slope falls, most for large `H`). Lags 2 to 16 on a 512 x 512 grid sit between;
//! measured (seeds 1-4): H 0.5 -> 0.522, 0.7 -> 0.684, 0.8 -> 0.759; H 0.7 on 480 x 480 and
//! 499 x 499 (not powers of two): 0.683, 0.684.

use meniscus::fracture::surface::{log_log_slope, structure_function, SelfAffine};

fn estimate(hurst: f64, n: usize, seeds: std::ops::Range<u64>) -> f64 {
    let (first, last) = (2usize, 16usize);
    let mut mean = vec![0.0; last];
    let count = (seeds.end - seeds.start) as f64;
    for seed in seeds {
        let s = SelfAffine {
            hurst,
            nx: n,
            ny: n,
            lx: n as f64,
            ly: n as f64,
            seed,
        }
        .generate()
        .unwrap();
        for (m, v) in mean.iter_mut().zip(structure_function(&s, last)) {
            *m += v / count;
        }
    }
    let x: Vec<f64> = (first..=last).map(|r| r as f64).collect();
    log_log_slope(&x, &mean[first - 1..]) / 2.0
}

#[test]
fn hurst_exponent_is_recovered_by_height_difference_scaling() {
    for hurst in [0.5, 0.7, 0.8] {
        let h = estimate(hurst, 512, 1..5);
        eprintln!("H = {hurst}: estimated {h:.4}");
        assert!((h - hurst).abs() <= 0.05, "H = {hurst}: estimated {h}");
    }
}

#[test]
fn hurst_exponent_holds_on_a_grid_that_is_not_a_power_of_two() {
    // 480 = 2^5 · 3 · 5 and 499 (a prime): the FFT's mixed-radix and prime-length paths.
    for n in [480, 499] {
        let h = estimate(0.7, n, 1..5);
        eprintln!("n = {n}, H = 0.7: estimated {h:.4}");
        assert!((h - 0.7).abs() <= 0.05, "n = {n}: estimated {h}");
    }
}

#[test]
fn same_seed_same_surface_other_seed_other_surface() {
    let make = |seed| {
        SelfAffine {
            hurst: 0.7,
            nx: 48,
            ny: 32,
            lx: 24.0,
            ly: 16.0,
            seed,
        }
        .generate()
        .unwrap()
    };
    let (a, b, c) = (make(7), make(7), make(8));
    assert_eq!(a, b);
    assert_ne!(a, c);
    let mean = a.heights.iter().sum::<f64>() / a.heights.len() as f64;
    assert!(mean.abs() < 1e-12);
    assert!((a.rms() - 1.0).abs() < 1e-12);
}

#[test]
fn bad_parameters_are_errors() {
    let ok = SelfAffine {
        hurst: 0.7,
        nx: 8,
        ny: 8,
        lx: 1.0,
        ly: 1.0,
        seed: 0,
    };
    assert!(SelfAffine { hurst: 1.0, ..ok }.generate().is_err());
    assert!(SelfAffine {
        hurst: f64::NAN,
        ..ok
    }
    .generate()
    .is_err());
    assert!(SelfAffine { nx: 1, ..ok }.generate().is_err());
    assert!(SelfAffine { ly: 0.0, ..ok }.generate().is_err());
}

/// FNV-1a over the heights' bits.
fn fingerprint(heights: &[f64]) -> u64 {
    heights.iter().fold(0xcbf2_9ce4_8422_2325, |h, v| {
        v.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
    })
}

#[test]
fn a_seed_gives_the_same_bits_on_every_cpu() {
    // The FFT is rustfft's scalar planner without SIMD back ends, so these bits are the same
    // on every CPU; a change here changes every synthetic fracture (and the invasions on them).
    let bits = |nx, ny| {
        let s = SelfAffine {
            hurst: 0.7,
            nx,
            ny,
            lx: nx as f64 / 4.0,
            ly: ny as f64 / 4.0,
            seed: 1,
        }
        .generate()
        .unwrap();
        fingerprint(&s.heights)
    };
    let got = [bits(64, 32), bits(30, 18)];
    eprintln!("fingerprints {:#018x} {:#018x}", got[0], got[1]);
    assert_eq!(got, [0x9a19_7bea_0042_dcbd, 0x3e64_529b_77ea_829e]);
}
