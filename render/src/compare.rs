//! Comparing an image with a golden: how many pixels differ beyond a per-channel tolerance.
//! The snapshot tests and the GPU check use the one [`ImageTolerance::SNAPSHOT`].

use crate::Image;

/// How closely an image must match its golden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageTolerance {
    /// A pixel differs when any channel differs by more than this.
    pub channel_tolerance: u8,
    /// At most this fraction of pixels may differ.
    pub max_differing_fraction: f64,
}

impl ImageTolerance {
    /// The tolerance of every golden (lavapipe against lavapipe on another CPU passes it; a
    /// moved path or a changed colour does not).
    pub const SNAPSHOT: Self = Self {
        channel_tolerance: 6,
        max_differing_fraction: 0.002,
    };
}

/// What a comparison found.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageDifference {
    /// Pixels differing beyond the tolerance.
    pub differing_pixels: usize,
    /// Their fraction of all pixels (1 when the sizes differ).
    pub differing_fraction: f64,
    /// The sizes are equal and the fraction is within the tolerance.
    pub within: bool,
    /// Red where pixels differ, the image in grey elsewhere (empty when the sizes differ).
    pub diff: Image,
}

/// Compare `image` with `golden` under `tol`.
pub fn compare_images(golden: &Image, image: &Image, tol: &ImageTolerance) -> ImageDifference {
    if (golden.width, golden.height) != (image.width, image.height) {
        return ImageDifference {
            differing_pixels: (image.width * image.height) as usize,
            differing_fraction: 1.0,
            within: false,
            diff: Image {
                width: 0,
                height: 0,
                rgba: Vec::new(),
            },
        };
    }
    let mut diff = Image {
        width: golden.width,
        height: golden.height,
        rgba: Vec::with_capacity(golden.rgba.len()),
    };
    let mut n = 0;
    for (pa, pb) in golden.rgba.chunks(4).zip(image.rgba.chunks(4)) {
        let differs = pa
            .iter()
            .zip(pb)
            .any(|(x, y)| x.abs_diff(*y) > tol.channel_tolerance);
        if differs {
            n += 1;
            diff.rgba.extend([255, 0, 0, 255]);
        } else {
            let grey = (u16::from(pa[0]) + u16::from(pa[1]) + u16::from(pa[2])) / 6 + 128;
            let g = grey.min(255) as u8;
            diff.rgba.extend([g, g, g, 255]);
        }
    }
    let fraction = n as f64 / f64::from((golden.width * golden.height).max(1));
    ImageDifference {
        differing_pixels: n,
        differing_fraction: fraction,
        within: fraction <= tol.max_differing_fraction,
        diff,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, v: u8) -> Image {
        Image {
            width: w,
            height: h,
            rgba: vec![v; (w * h * 4) as usize],
        }
    }

    #[test]
    fn small_channel_differences_pass_and_a_changed_region_or_size_does_not() {
        let tol = ImageTolerance::SNAPSHOT;
        let a = flat(100, 100, 100);
        assert!(compare_images(&a, &flat(100, 100, 106), &tol).within);
        let mut b = a.clone();
        for px in b.rgba.chunks_mut(4).take(30) {
            px[0] = 200;
        }
        let d = compare_images(&a, &b, &tol);
        assert_eq!(d.differing_pixels, 30);
        assert!(!d.within, "0.3 % is over 0.2 %");
        assert!(!compare_images(&a, &flat(100, 99, 100), &tol).within);
    }
}
