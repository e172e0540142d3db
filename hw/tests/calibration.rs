//! The motion-capture ↔ robot-base calibration recovers a known transform from noisy point
//! pairs and refuses sets that cannot fix it.

use fabco_hw::calibration::{BaseFromMocap, PointPair, fit_rigid};
use glam::{DQuat, DVec3};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

fn known() -> BaseFromMocap {
    let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.4);
    BaseFromMocap {
        rotation_xyzw: q.to_array(),
        translation_m: [0.52, -0.31, 1.05],
    }
}

fn pairs(n: usize, noise_m: f64, seed: u64) -> Vec<PointPair> {
    let t = known();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, noise_m.max(1e-300)).expect("normal");
    (0..n)
        .map(|_| {
            // Poses spread over a 40 cm box, as the arm would carry the marker.
            let p = DVec3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            );
            let jitter = DVec3::new(
                noise.sample(&mut rng),
                noise.sample(&mut rng),
                noise.sample(&mut rng),
            );
            PointPair {
                in_mocap_m: (p + if noise_m > 0.0 { jitter } else { DVec3::ZERO }).to_array(),
                in_base_m: t.apply(p).to_array(),
            }
        })
        .collect()
}

fn errors(fit: &BaseFromMocap) -> (f64, f64) {
    let t = known();
    let angle_deg = fit.rotation().angle_between(t.rotation()).to_degrees();
    let dt_mm = (DVec3::from_array(fit.translation_m) - DVec3::from_array(t.translation_m)).length() * 1e3;
    (angle_deg, dt_mm)
}

#[test]
fn exact_pairs_give_the_transform_back() {
    let fit = fit_rigid(&pairs(6, 0.0, 1), 0.02).expect("fit");
    let (deg, mm) = errors(&fit.base_from_mocap);
    assert!(deg < 1e-9 && mm < 1e-9, "{deg} deg, {mm} mm");
    assert!(fit.max_residual_m < 1e-12);
}

#[test]
fn error_grows_with_noise_and_stays_small() {
    // Error vs noise, 8 pairs, 20 seeds each (printed for the record; asserted loosely).
    for noise_mm in [0.25, 0.5, 1.0, 2.0] {
        let mut worst = (0.0_f64, 0.0_f64);
        let mut rms = 0.0;
        for seed in 0..20 {
            let fit = fit_rigid(&pairs(8, noise_mm * 1e-3, seed), 0.02).expect("fit");
            let (deg, mm) = errors(&fit.base_from_mocap);
            worst = (worst.0.max(deg), worst.1.max(mm));
            rms += fit.rms_m * 1e3 / 20.0;
        }
        println!(
            "noise {noise_mm} mm: rotation error up to {:.3} deg, translation error up to {:.2} mm, mean rms residual {:.2} mm",
            worst.0, worst.1, rms
        );
        assert!(
            worst.0 < 0.6 * noise_mm,
            "rotation error {} deg at {noise_mm} mm noise",
            worst.0
        );
        assert!(
            worst.1 < 3.0 * noise_mm,
            "translation error {} mm at {noise_mm} mm noise",
            worst.1
        );
        assert!(
            rms < 2.0 * noise_mm && rms > 0.3 * noise_mm,
            "rms residual {rms} mm"
        );
    }
}

#[test]
fn degenerate_and_bad_sets_are_refused() {
    // Collinear points: the rotation about their line is free.
    let line: Vec<PointPair> = (0..6)
        .map(|i| {
            let p = DVec3::new(0.05 * f64::from(i), 0.02 * f64::from(i), -0.01 * f64::from(i));
            PointPair {
                in_mocap_m: p.to_array(),
                in_base_m: known().apply(p).to_array(),
            }
        })
        .collect();
    let e = fit_rigid(&line, 0.02).expect_err("collinear");
    assert!(e.to_string().contains("collinear"), "{e}");
    let e = fit_rigid(&pairs(2, 0.0, 1), 0.02).expect_err("two pairs");
    assert!(e.to_string().contains("at least 3"), "{e}");
    let mut nan = pairs(5, 0.0, 2);
    nan[3].in_mocap_m[1] = f64::NAN;
    let e = fit_rigid(&nan, 0.02).expect_err("NaN");
    assert!(e.to_string().contains("pair 4"), "{e}");
    // A pair read at the wrong pose: the fit is refused by the residual bound, naming it.
    let mut slipped = pairs(8, 0.0005, 3);
    slipped[5].in_mocap_m[2] += 0.03;
    let fit = fit_rigid(&slipped, 0.02).expect("fit");
    let e = fit.accept(0.005).expect_err("refused");
    assert!(e.to_string().contains("pair 6"), "{e}");
    assert!(
        fit_rigid(&pairs(8, 0.0005, 3), 0.02)
            .expect("fit")
            .accept(0.005)
            .is_ok()
    );
}
