//! What a frame of an environment shows, as plain shapes in the environment's own coordinates:
//! each environment says what to draw, and `render` draws any scene (environments need no
//! plotting library).

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A polyline `width` pixels wide, dashed (dash, gap in pixels) or solid.
    Line {
        points: Vec<(f64, f64)>,
        colour: Rgb,
        width: u32,
        dashes: Option<(u32, u32)>,
    },
    /// A filled axis-aligned rectangle between two corners.
    Rect {
        from: (f64, f64),
        to: (f64, f64),
        colour: Rgb,
    },
    /// A filled circle of `radius` pixels.
    Dot { at: (f64, f64), radius: u32, colour: Rgb },
}

/// One frame: the visible x and y ranges and the shapes, drawn in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub shapes: Vec<Shape>,
}

pub const BLACK: Rgb = (0, 0, 0);
pub const RED: Rgb = (255, 0, 0);
