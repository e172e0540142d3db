//! Scalar-to-colour maps. The default is **viridis**: perceptually uniform, monotonic in
//! lightness, readable with the common colour-vision deficiencies and in greyscale. Low
//! values are dark blue-violet, high values bright yellow.

/// A colour map: piecewise-linear interpolation between evenly spaced sRGB control points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorMap {
    name: &'static str,
    stops: &'static [[u8; 3]],
}

/// Viridis at 9 evenly spaced points (0, 1/8, ..., 1).
const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2d, 0x7b],
    [0x3b, 0x52, 0x8b],
    [0x2c, 0x72, 0x8e],
    [0x21, 0x91, 0x8c],
    [0x28, 0xae, 0x80],
    [0x5e, 0xc9, 0x62],
    [0xad, 0xdc, 0x30],
    [0xfd, 0xe7, 0x25],
];

impl ColorMap {
    /// Viridis.
    pub const VIRIDIS: Self = Self {
        name: "viridis",
        stops: &VIRIDIS,
    };

    /// Name of the map.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// sRGB colour (0..=255 per channel) of `t`, clamped to [0, 1]; NaN maps to 0.
    pub fn srgb8(&self, t: f32) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let n = self.stops.len() - 1;
        let x = t * n as f32;
        let i = (x.floor() as usize).min(n - 1);
        let f = x - i as f32;
        let (a, b) = (self.stops[i], self.stops[i + 1]);
        std::array::from_fn(|k| (f32::from(a[k]) + (f32::from(b[k]) - f32::from(a[k])) * f).round() as u8)
    }

    /// Linear-light RGBA (what the shaders take) of `t`.
    pub fn linear_rgba(&self, t: f32) -> [f32; 4] {
        let c = self.srgb8(t);
        [
            srgb_to_linear(c[0]),
            srgb_to_linear(c[1]),
            srgb_to_linear(c[2]),
            1.0,
        ]
    }
}

/// sRGB 8-bit channel to linear light.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// CIE L* lightness (0..100) of an sRGB colour.
pub fn lightness(c: [u8; 3]) -> f32 {
    let [r, g, b] = c.map(srgb_to_linear);
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    if y > 216.0 / 24389.0 {
        116.0 * y.cbrt() - 16.0
    } else {
        y * 24389.0 / 27.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_the_viridis_ends() {
        assert_eq!(ColorMap::VIRIDIS.srgb8(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(ColorMap::VIRIDIS.srgb8(1.0), [0xfd, 0xe7, 0x25]);
        assert_eq!(ColorMap::VIRIDIS.srgb8(-3.0), ColorMap::VIRIDIS.srgb8(0.0));
        assert_eq!(ColorMap::VIRIDIS.srgb8(7.0), ColorMap::VIRIDIS.srgb8(1.0));
        assert_eq!(ColorMap::VIRIDIS.srgb8(f32::NAN), ColorMap::VIRIDIS.srgb8(0.0));
    }

    #[test]
    fn lightness_increases_monotonically() {
        let mut prev = -1.0;
        for i in 0..=200 {
            let l = lightness(ColorMap::VIRIDIS.srgb8(i as f32 / 200.0));
            assert!(l > prev, "L* not increasing at {i}: {l} <= {prev}");
            prev = l;
        }
        let span = lightness(ColorMap::VIRIDIS.srgb8(1.0)) - lightness(ColorMap::VIRIDIS.srgb8(0.0));
        assert!(span > 70.0, "lightness span {span}");
    }
}
