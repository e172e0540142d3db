//! What the feedback view draws, in world metres (z up). Nothing here knows about robots:
//! paths with scalars, boxes, a ground grid, cylinders, segments, markers, axes, a legend.

use glam::{Quat, Vec3};

use crate::camera::Bounds;
use crate::colormap::ColorMap;

/// How a path is coloured.
#[derive(Debug, Clone, PartialEq)]
pub enum PathColors {
    /// One scalar in [0, 1] per point through a colour map.
    Scalar {
        /// Values, one per point.
        values: Vec<f32>,
        /// The map.
        map: ColorMap,
    },
    /// One colour (linear RGBA).
    Solid([f32; 4]),
}

/// A polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Points, metres.
    pub points: Vec<Vec3>,
    /// Colouring.
    pub colors: PathColors,
    /// Line width, pixels.
    pub width_px: f32,
    /// Draw it smoothed (Catmull-Rom through the points).
    pub smooth: bool,
}

impl Path {
    /// The main path: thick, smoothed, coloured by `values` through viridis.
    pub fn primary(points: Vec<Vec3>, values: Vec<f32>) -> Self {
        Self {
            points,
            colors: PathColors::Scalar {
                values,
                map: ColorMap::VIRIDIS,
            },
            width_px: 6.0,
            smooth: true,
        }
    }

    /// A muted overlay path (robot rollouts, earlier demonstrations).
    pub fn muted(points: Vec<Vec3>, srgb: [u8; 3]) -> Self {
        Self {
            points,
            colors: PathColors::Solid(srgb_rgba(srgb, 0.9)),
            width_px: 2.5,
            smooth: true,
        }
    }
}

/// A wireframe box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireBox {
    /// Lower corner, metres.
    pub min: Vec3,
    /// Upper corner, metres.
    pub max: Vec3,
}

/// A square grid in a horizontal plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Centre of the grid, metres.
    pub centre: Vec3,
    /// Half the side length, metres.
    pub half_extent_m: f32,
    /// Line spacing, metres.
    pub spacing_m: f32,
}

/// An upright open cylinder (the vial).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Centre of the bottom disc, metres.
    pub base: Vec3,
    /// Radius, metres (the vial: 10 mm, a 20 mm opening).
    pub radius_m: f32,
    /// Height, metres.
    pub height_m: f32,
}

/// A straight thick segment (the pipette).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// One end, metres.
    pub from: Vec3,
    /// Other end, metres.
    pub to: Vec3,
    /// Width, pixels.
    pub width_px: f32,
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// Shape of a marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// Start of a path.
    Start,
    /// End of a path.
    End,
}

/// A small solid at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Where, metres.
    pub at: Vec3,
    /// Which.
    pub shape: MarkerShape,
    /// Size, metres.
    pub size_m: f32,
}

/// Small coordinate axes (x red, y green, z blue) showing an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Origin, metres.
    pub at: Vec3,
    /// Orientation.
    pub rotation: Quat,
    /// Axis length, metres.
    pub length_m: f32,
}

/// The colour bar.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    /// Name of the scalar, e.g. "FEASIBILITY W".
    pub title: String,
    /// The colour map.
    pub map: ColorMap,
}

/// Everything in one view.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Paths; the first is usually the demonstration.
    pub paths: Vec<Path>,
    /// Wireframe boxes.
    pub boxes: Vec<WireBox>,
    /// A ground grid.
    pub grid: Option<Grid>,
    /// Cylinders.
    pub cylinders: Vec<Cylinder>,
    /// Segments.
    pub segments: Vec<Segment>,
    /// Markers.
    pub markers: Vec<Marker>,
    /// Orientation axes.
    pub axes: Vec<Axes>,
    /// The colour bar.
    pub legend: Option<Legend>,
    /// Background colour (sRGB).
    pub background_srgb: [u8; 3],
}

impl Scene {
    /// An empty scene with the default background.
    pub fn new() -> Self {
        Self {
            background_srgb: [246, 246, 243],
            ..Self::default()
        }
    }

    /// Bounds of everything that has a place (None for an empty scene).
    pub fn bounds(&self) -> Option<Bounds> {
        let mut pts: Vec<Vec3> = self.paths.iter().flat_map(|p| p.points.iter().copied()).collect();
        for b in &self.boxes {
            pts.extend([b.min, b.max]);
        }
        for c in &self.cylinders {
            pts.push(c.base - Vec3::new(c.radius_m, c.radius_m, 0.0));
            pts.push(c.base + Vec3::new(c.radius_m, c.radius_m, c.height_m));
        }
        for s in &self.segments {
            pts.extend([s.from, s.to]);
        }
        for m in &self.markers {
            pts.push(m.at);
        }
        if let Some(g) = &self.grid {
            pts.push(g.centre - Vec3::new(g.half_extent_m, g.half_extent_m, 0.0));
            pts.push(g.centre + Vec3::new(g.half_extent_m, g.half_extent_m, 0.0));
        }
        Bounds::of_points(&pts)
    }
}

/// Linear RGBA from sRGB 8-bit and an alpha.
pub fn srgb_rgba(c: [u8; 3], alpha: f32) -> [f32; 4] {
    let l = c.map(crate::colormap::srgb_to_linear);
    [l[0], l[1], l[2], alpha]
}
