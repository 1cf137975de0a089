//! The widths of a network's hidden layers, and how they are written.

use serde::{Deserialize, Serialize};

/// The widths of a network's hidden layers, in order. One layer is written as a bare number, so
/// files from before deeper networks read and write the same.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Hidden(pub Vec<usize>);

impl Hidden {
    pub fn one(width: usize) -> Self {
        Hidden(vec![width])
    }

    /// `128`, or `64x64` for two layers (commas already separate a sweep's values).
    pub fn parse(s: &str) -> Result<Hidden, String> {
        let widths: Result<Vec<usize>, _> = s.trim().split('x').map(|w| w.trim().parse::<usize>()).collect();
        match widths {
            Ok(w) if !w.is_empty() && w.iter().all(|&n| n > 0) => Ok(Hidden(w)),
            _ => Err(format!(
                "a network's hidden widths are whole numbers > 0 joined by x (128, 64x64), got {s:?}"
            )),
        }
    }
}

/// `Option<Hidden>` as its written form (`64x64`), for CSV cells, where a list would spill into
/// several columns (`#[serde(serialize_with = "…")]`).
pub fn serialize_written<S: serde::Serializer>(h: &Option<Hidden>, s: S) -> Result<S::Ok, S::Error> {
    h.as_ref().map(Hidden::to_string).serialize(s)
}

impl std::fmt::Display for Hidden {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let widths: Vec<String> = self.0.iter().map(usize::to_string).collect();
        f.write_str(&widths.join("x"))
    }
}

impl Serialize for Hidden {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0.as_slice() {
            [width] => width.serialize(s),
            widths => widths.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Hidden {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Widths {
            One(usize),
            Many(Vec<usize>),
            /// `"64x64"`, as the flag writes it (a sweep's grid file).
            Written(String),
        }
        match Widths::deserialize(d)? {
            Widths::One(width) => Ok(Hidden::one(width)),
            Widths::Many(widths) if !widths.is_empty() => Ok(Hidden(widths)),
            Widths::Many(_) => Err(serde::de::Error::custom("a network needs at least one hidden layer")),
            Widths::Written(s) => Hidden::parse(&s).map_err(serde::de::Error::custom),
        }
    }
}
