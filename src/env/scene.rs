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
                let action = match spec.action_space {
                    ActionSpace::Discrete(n) => Action::Discrete(t % n),
                    ActionSpace::Interval { high, .. } => Action::Continuous(if t % 2 == 0 { high } else { -high }),
                };
                let scene = (spec.scene)(&env.state(), Some(action));
                assert!(!scene.shapes.is_empty(), "{kind}");
                assert!(scene.x.0 < scene.x.1 && scene.y.0 < scene.y.1, "{kind}");
                for shape in &scene.shapes {
                    let points = match shape {
                        super::Shape::Line { points, .. } => points.clone(),
                        super::Shape::Rect { from, to, .. } => vec![*from, *to],
                        super::Shape::Dot { at, .. } => vec![*at],
                    };
                    for (x, y) in points {
                        let inside = (scene.x.0..=scene.x.1).contains(&x) && (scene.y.0..=scene.y.1).contains(&y);
                        assert!(inside, "{kind}: ({x}, {y}) outside the scene");
                    }
                }
                if env.step(action).terminated {
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod torque {
    use crate::env::{Action, EnvKind};

    /// The pendulum's torque is drawn: an arc whose length grows with |u| (clipped at the
    /// bound) and whose end shows its sign; no action, no arc.
    #[test]
    fn the_pendulum_shows_its_torque() {
        let scene = EnvKind::Pendulum.spec().scene;
        let state = [0.3, 0.0];
        let arc = |u: Option<f32>| {
            let s = scene(&state, u.map(Action::Continuous));
            s.shapes.len()
        };
        let bare = arc(None);
        assert!(arc(Some(1.0)) > bare, "a torque adds shapes");
        assert_eq!(arc(Some(0.0)), bare, "no torque, no arc");
        let points = |u: f32| match &scene(&state, Some(Action::Continuous(u))).shapes[bare] {
            super::Shape::Line { points, .. } => points.clone(),
            other => panic!("the torque is a line, got {other:?}"),
        };
        let (short, long, clipped) = (points(0.5), points(2.0), points(5.0));
        assert!(long.len() > short.len(), "a larger torque draws a longer arc");
        assert_eq!(long, clipped, "the drawn torque is the applied, clipped one");
        // Opposite torques draw mirrored arcs: their ends sit on opposite sides.
        let (pos, neg) = (points(1.0), points(-1.0));
        let end = |p: &[(f64, f64)]| p[p.len() - 1].0;
        assert!(end(&pos) * end(&neg) < 0.0, "{pos:?} vs {neg:?}");
    }
}
