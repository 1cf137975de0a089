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

#[cfg(test)]
mod tests {
    use crate::choices::Choices;
    use crate::env::{Action, ActionSpace, EnvKind};
    use rand::SeedableRng;

    /// Every environment draws a frame of its states: shapes inside its visible ranges.
    #[test]
    fn every_environment_has_a_scene() {
        for &kind in EnvKind::ALL {
            let spec = kind.spec();
            let mut env = kind.make(50);
            env.reset(&mut rand::rngs::StdRng::seed_from_u64(1));
            for t in 0..20 {
                let scene = (spec.scene)(&env.state());
                assert!(!scene.shapes.is_empty(), "{kind}");
                assert!(scene.x.0 < scene.x.1 && scene.y.0 < scene.y.1, "{kind}");
                let action = match spec.action_space {
                    ActionSpace::Discrete(n) => Action::Discrete(t % n),
                    ActionSpace::Interval { high, .. } => Action::Continuous(if t % 2 == 0 { high } else { -high }),
                };
                if env.step(action).terminated {
                    break;
                }
            }
        }
    }
}
