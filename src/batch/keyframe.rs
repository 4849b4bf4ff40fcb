//! Keyframed values: a number or an array of numbers at some frames, interpolated between them.
//!
//! The main type is [`Track`]. Numbers are interpolated linearly or by a Catmull–Rom spline
//! (the cubic Hermite curve through the keys whose tangent at key i is
//! (p[i+1] − p[i−1]) / (t[i+1] − t[i−1]), one-sided at the ends; [CR74]), component by
//! component; a track whose keys are all integers gives integers (rounded). Before the first key
//! and after the last the value holds. Other values (strings, booleans) hold from the last key
//! at or before the frame.
//!
//! [CR74] Catmull & Rom, "A class of local interpolating splines", Computer Aided Geometric
//! Design (1974).
//!
//! ```
//! use metarender::batch::keyframe::{Interpolation, Track};
//! let mut t = Track::default();
//! t.push(0.0, toml::Value::Float(0.0)).unwrap();
//! t.push(10.0, toml::Value::Float(1.0)).unwrap();
//! assert_eq!(t.at(5.0, Interpolation::Linear), toml::Value::Float(0.5));
//! ```

use serde::Deserialize;
use toml::Value;

/// How numbers are interpolated between keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Straight lines between keys.
    #[default]
    Linear,
    /// A Catmull–Rom spline through the keys (smooth; passes through every key).
    CatmullRom,
}

/// One key's value, as numbers when it is numeric.
#[derive(Debug, Clone, PartialEq)]
enum KeyValue {
    /// Numbers (one for a scalar), and whether the value was a scalar.
    Numbers { xs: Vec<f64>, scalar: bool },
    /// Anything else: held, not interpolated.
    Other(Value),
}

/// A keyframed value: keys at increasing frames.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// (frame, value), by frame.
    keys: Vec<(f64, KeyValue)>,
    /// Whether every key is an integer or an array of integers.
    integers: bool,
}

impl Track {
    /// Adds a key at `frame`.
    ///
    /// # Errors
    /// A message when the frame is not after the last key's, or the value's kind or length
    /// differs from the other keys'.
    pub fn push(&mut self, frame: f64, value: Value) -> Result<(), String> {
        if let Some((last, _)) = self.keys.last() {
            if frame <= *last {
                return Err(format!(
                    "key frame {frame} does not come after frame {last}"
                ));
            }
        }
        let ints = |v: &Value| match v {
            Value::Integer(_) => true,
            Value::Array(a) => a.iter().all(Value::is_integer),
            _ => false,
        };
        let integers = ints(&value) && (self.keys.is_empty() || self.integers);
        let kv = numbers(&value).unwrap_or(KeyValue::Other(value));
        if let Some((_, first)) = self.keys.first() {
            let shape = |k: &KeyValue| match k {
                KeyValue::Numbers { xs, scalar } => Some((xs.len(), *scalar)),
                KeyValue::Other(_) => None,
            };
            if shape(first) != shape(&kv) {
                return Err(format!(
                    "the value at frame {frame} is not of the same kind and length as at frame {}",
                    self.keys[0].0
                ));
            }
        }
        self.integers = integers;
        self.keys.push((frame, kv));
        Ok(())
    }

    /// The value at `frame`.
    ///
    /// # Panics
    /// If the track has no key (a manifest's track always has one).
    pub fn at(&self, frame: f64, interpolation: Interpolation) -> Value {
        let n = self.keys.len();
        assert!(n > 0, "a track has at least one key");
        // The segment [i, i + 1] that holds `frame`, or a held end.
        let i = self.keys.partition_point(|(t, _)| *t <= frame);
        if i == 0 || i == n || matches!(self.keys[0].1, KeyValue::Other(_)) {
            return self.value(&self.keys[i.saturating_sub(1)].1);
        }
        let i = i - 1;
        let xs = |k: usize| match &self.keys[k].1 {
            KeyValue::Numbers { xs, .. } => xs.as_slice(),
            KeyValue::Other(_) => &[],
        };
        let t = |k: usize| self.keys[k].0;
        let (t0, t1) = (t(i), t(i + 1));
        let s = (frame - t0) / (t1 - t0);
        let out: Vec<f64> = match interpolation {
            Interpolation::Linear => xs(i)
                .iter()
                .zip(xs(i + 1))
                .map(|(a, b)| a + (b - a) * s)
                .collect(),
            Interpolation::CatmullRom => {
                let tangent = |k: usize, c: usize| {
                    let (lo, hi) = (k.saturating_sub(1), (k + 1).min(n - 1));
                    (xs(hi)[c] - xs(lo)[c]) / (t(hi) - t(lo))
                };
                // Cubic Hermite basis on [t0, t1].
                let h = t1 - t0;
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                (0..xs(i).len())
                    .map(|c| {
                        h00 * xs(i)[c]
                            + h10 * h * tangent(i, c)
                            + h01 * xs(i + 1)[c]
                            + h11 * h * tangent(i + 1, c)
                    })
                    .collect()
            }
        };
        let scalar = matches!(self.keys[0].1, KeyValue::Numbers { scalar: true, .. });
        self.value(&KeyValue::Numbers { xs: out, scalar })
    }

    /// `k` as a TOML value (integers when the track's keys are).
    fn value(&self, k: &KeyValue) -> Value {
        let num = |x: f64| {
            if self.integers {
                Value::Integer(x.round() as i64)
            } else {
                Value::Float(x)
            }
        };
        match k {
            KeyValue::Numbers { xs, scalar: true } => num(xs[0]),
            KeyValue::Numbers { xs, .. } => Value::Array(xs.iter().copied().map(num).collect()),
            KeyValue::Other(v) => v.clone(),
        }
    }
}

/// `v` as numbers, when it is a number or a non-empty array of numbers.
fn numbers(v: &Value) -> Option<KeyValue> {
    let num = |v: &Value| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    };
    match v {
        Value::Array(a) if !a.is_empty() => Some(KeyValue::Numbers {
            xs: a.iter().map(num).collect::<Option<_>>()?,
            scalar: false,
        }),
        _ => Some(KeyValue::Numbers {
            xs: vec![num(v)?],
            scalar: true,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(keys: &[(f64, Value)]) -> Track {
        let mut t = Track::default();
        for (f, v) in keys {
            t.push(*f, v.clone()).unwrap();
        }
        t
    }

    fn floats(v: &Value) -> Vec<f64> {
        match v {
            Value::Array(a) => a.iter().map(|x| x.as_float().unwrap()).collect(),
            x => vec![x.as_float().unwrap()],
        }
    }

    #[test]
    fn both_interpolations_pass_through_the_keys_and_hold_at_the_ends() {
        let t = track(&[
            (0.0, Value::Float(1.0)),
            (4.0, Value::Float(3.0)),
            (6.0, Value::Float(-2.0)),
        ]);
        for i in [Interpolation::Linear, Interpolation::CatmullRom] {
            for (f, want) in [
                (-3.0, 1.0),
                (0.0, 1.0),
                (4.0, 3.0),
                (6.0, -2.0),
                (9.0, -2.0),
            ] {
                let got = floats(&t.at(f, i))[0];
                assert!((got - want).abs() < 1e-12, "{i:?} at {f}: {got} vs {want}");
            }
        }
        assert_eq!(t.at(2.0, Interpolation::Linear), Value::Float(2.0));
    }

    #[test]
    fn catmull_rom_reproduces_straight_lines_and_is_smooth() {
        // On collinear keys with uneven spacing the spline is the line (to 1e-12).
        let t = track(&[
            (0.0, Value::Float(0.0)),
            (1.0, Value::Float(2.0)),
            (5.0, Value::Float(10.0)),
        ]);
        for k in 0..=50 {
            let f = f64::from(k) / 10.0;
            let got = floats(&t.at(f, Interpolation::CatmullRom))[0];
            assert!((got - 2.0 * f).abs() < 1e-12, "at {f}: {got}");
        }
        // Its slope is continuous at an inner key (within 1e-6 of the tangent 0 at the peak).
        let p = track(&[
            (0.0, Value::Float(0.0)),
            (1.0, Value::Float(1.0)),
            (2.0, Value::Float(0.0)),
        ]);
        let at = |f| floats(&p.at(f, Interpolation::CatmullRom))[0];
        let eps = 1e-7;
        let (left, right) = (
            (at(1.0) - at(1.0 - eps)) / eps,
            (at(1.0 + eps) - at(1.0)) / eps,
        );
        assert!(left.abs() < 1e-6 && right.abs() < 1e-6, "{left} {right}");
    }

    #[test]
    fn arrays_integers_and_other_values() {
        let v = |xs: &[f64]| Value::Array(xs.iter().map(|&x| Value::Float(x)).collect());
        let t = track(&[(0.0, v(&[0.0, 0.0, 4.0])), (2.0, v(&[2.0, 4.0, 4.0]))]);
        assert_eq!(floats(&t.at(1.0, Interpolation::Linear)), [1.0, 2.0, 4.0]);
        let t = track(&[(0.0, Value::Integer(1)), (3.0, Value::Integer(8))]);
        assert_eq!(t.at(1.0, Interpolation::Linear), Value::Integer(3));
        let t = track(&[(0.0, "path".into()), (5.0, "direct".into())]);
        assert_eq!(t.at(4.9, Interpolation::CatmullRom), Value::from("path"));
        assert_eq!(t.at(5.0, Interpolation::CatmullRom), Value::from("direct"));
        let mut bad = track(&[(0.0, v(&[0.0, 1.0]))]);
        assert!(bad.push(1.0, Value::Float(2.0)).is_err());
        assert!(bad.push(0.0, v(&[1.0, 1.0])).is_err());
    }
}
