//! A task file's gains: a scalar, a diagonal or a full matrix (re-exported by
//! [`crate::schema`]).

use serde::{Deserialize, Serialize};

/// A gain: a scalar (× identity), a diagonal, or a full symmetric matrix.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Gain {
    /// k · I.
    Scalar(f64),
    /// diag(k₁, …).
    Diagonal(Vec<f64>),
    /// Rows of a full matrix.
    Full(Vec<Vec<f64>>),
}

impl<'de> Deserialize<'de> for Gain {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // a visitor, not an untagged enum: a missing key keeps serde's "missing field"
        d.deserialize_any(GainVisitor)
    }
}

const GAIN_EXPECTED: &str =
    "a number (k·I), a list of numbers (a diagonal) or a list of rows (a full matrix)";

struct GainVisitor;

impl<'de> serde::de::Visitor<'de> for GainVisitor {
    type Value = Gain;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(GAIN_EXPECTED)
    }

    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Gain, E> {
        Ok(Gain::Scalar(v))
    }

    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Gain, E> {
        Ok(Gain::Scalar(v as f64))
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Gain, E> {
        Ok(Gain::Scalar(v as f64))
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Gain, A::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Item {
            Number(f64),
            Row(Vec<f64>),
        }
        let mut items = Vec::new();
        while let Some(item) = seq
            .next_element::<Item>()
            .map_err(|_| serde::de::Error::custom(format!("a gain must be {GAIN_EXPECTED}")))?
        {
            items.push(item);
        }
        if items.iter().all(|i| matches!(i, Item::Number(_))) {
            Ok(Gain::Diagonal(
                items
                    .into_iter()
                    .map(|i| match i {
                        Item::Number(x) => x,
                        Item::Row(_) => unreachable!(),
                    })
                    .collect(),
            ))
        } else if items.iter().all(|i| matches!(i, Item::Row(_))) {
            Ok(Gain::Full(
                items
                    .into_iter()
                    .map(|i| match i {
                        Item::Row(r) => r,
                        Item::Number(_) => unreachable!(),
                    })
                    .collect(),
            ))
        } else {
            Err(serde::de::Error::custom(
                "a gain mixes numbers and rows: give a diagonal or a full matrix",
            ))
        }
    }
}

impl Gain {
    /// As an n×n matrix.
    pub fn matrix(&self, n: usize, what: &str) -> eda::Result<nalgebra::DMatrix<f64>> {
        let bad = |m: String| eda::Error::InvalidValue {
            what: what.into(),
            message: m,
        };
        match self {
            Gain::Scalar(k) => Ok(nalgebra::DMatrix::identity(n, n) * *k),
            Gain::Diagonal(d) if d.len() == n => Ok(nalgebra::DMatrix::from_diagonal(
                &nalgebra::DVector::from_column_slice(d),
            )),
            Gain::Diagonal(d) => Err(bad(format!(
                "has {} diagonal entries, expected {n}",
                d.len()
            ))),
            Gain::Full(rows) if rows.len() == n && rows.iter().all(|r| r.len() == n) => {
                Ok(nalgebra::DMatrix::from_fn(n, n, |i, j| rows[i][j]))
            }
            Gain::Full(_) => Err(bad(format!("must be {n}×{n}"))),
        }
    }
}
