//! Task-file key paths such as `phases[draw].position[0].stiffness[2]`: tables by key, arrays
//! of tables by index or by their `name`, a gain's entry by index. Read and written on the
//! task as a TOML value, so every key of the file can be varied and every change goes through
//! the same parsing and validation as the file itself.

use std::fmt;

use toml::Value;

/// One step of a path: a key, then any number of selectors.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Step {
    key: String,
    selectors: Vec<Selector>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Selector {
    Index(usize),
    Name(String),
}

/// A parsed key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyPath {
    text: String,
    steps: Vec<Step>,
}

/// Why a key path does not apply.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("key `{path}`: {message}")]
pub struct KeyError {
    /// The path as given.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl KeyPath {
    /// Parse `a.b[0].c[name][2]`.
    pub fn parse(text: &str) -> Result<Self, KeyError> {
        let err = |m: &str| KeyError {
            path: text.into(),
            message: m.into(),
        };
        if text.is_empty() || text.len() > 512 {
            return Err(err("must be 1 to 512 characters"));
        }
        let mut steps = Vec::new();
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            let valid = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
            if key.is_empty() || !key.chars().all(valid) {
                return Err(err("each part needs a key of letters, digits, '_' or '-'"));
            }
            let mut selectors = Vec::new();
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(|| err("a '[' without its ']'"))?;
                if !rest.starts_with('[') || close < 2 {
                    return Err(err("selectors are [index] or [name]"));
                }
                let inner = &rest[1..close];
                selectors.push(match inner.parse::<usize>() {
                    Ok(i) => Selector::Index(i),
                    Err(_) if inner.chars().all(valid) => Selector::Name(inner.into()),
                    Err(_) => return Err(err("a selector is an index or a name")),
                });
                rest = &rest[close + 1..];
            }
            steps.push(Step {
                key: key.into(),
                selectors,
            });
        }
        Ok(Self {
            text: text.into(),
            steps,
        })
    }

    fn error(&self, message: impl Into<String>) -> KeyError {
        KeyError {
            path: self.text.clone(),
            message: message.into(),
        }
    }

    /// The number at this path in `root` (integers read as floats).
    pub fn get(&self, root: &Value) -> Result<f64, KeyError> {
        let mut v = root;
        for step in &self.steps {
            v = v
                .get(&step.key)
                .ok_or_else(|| self.error(format!("no `{}` here", step.key)))?;
            for s in &step.selectors {
                v = self.select(v, s)?;
            }
        }
        number(v).ok_or_else(|| self.error("is not a number"))
    }

    fn select<'a>(&self, v: &'a Value, s: &Selector) -> Result<&'a Value, KeyError> {
        let items = v
            .as_array()
            .ok_or_else(|| self.error("a selector on something that is not a list"))?;
        match s {
            Selector::Index(i) => items
                .get(*i)
                .ok_or_else(|| self.error(format!("index {i} of a list of {}", items.len()))),
            Selector::Name(n) => items
                .iter()
                .find(|e| e.get("name").and_then(Value::as_str) == Some(n))
                .ok_or_else(|| self.error(format!("no entry named `{n}`"))),
        }
    }

    /// Set the number at this path in `root` to x. The last key may be missing from its table
    /// (a key the file left at its default); a scalar gain cannot take an entry index (give the
    /// gain as a list in the task file to vary one of its entries).
    pub fn set(&self, root: &mut Value, x: f64) -> Result<(), KeyError> {
        if !x.is_finite() {
            return Err(self.error(format!("{x} is not a finite number")));
        }
        let last = self.steps.len() - 1;
        let mut v = root;
        for (k, step) in self.steps.iter().enumerate() {
            let table = v
                .as_table_mut()
                .ok_or_else(|| self.error(format!("`{}` is not under a table", step.key)))?;
            if k == last && step.selectors.is_empty() {
                if let Some(old) = table.get(&step.key) {
                    if number(old).is_none() {
                        return Err(self.error("is not a number (a scalar gain or value)"));
                    }
                }
                table.insert(step.key.clone(), Value::Float(x));
                return Ok(());
            }
            v = table
                .get_mut(&step.key)
                .ok_or_else(|| self.error(format!("no `{}` here", step.key)))?;
            for s in &step.selectors {
                if number(v).is_some() {
                    return Err(self.error(
                        "a scalar here: write it as a list in the task file to vary one entry",
                    ));
                }
                let items = v
                    .as_array_mut()
                    .ok_or_else(|| self.error("a selector on something that is not a list"))?;
                let n = items.len();
                let i = match s {
                    Selector::Index(i) if *i < n => *i,
                    Selector::Index(i) => {
                        return Err(self.error(format!("index {i} of a list of {n}")))
                    }
                    Selector::Name(name) => items
                        .iter()
                        .position(|e| e.get("name").and_then(Value::as_str) == Some(name))
                        .ok_or_else(|| self.error(format!("no entry named `{name}`")))?,
                };
                v = &mut items[i];
            }
        }
        if number(v).is_none() {
            return Err(self.error("is not a number"));
        }
        *v = Value::Float(x);
        Ok(())
    }
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Value {
        toml::from_str(
            r#"
name = "t"
[[phases]]
name = "draw"
duration_s = 7.0
[[phases.position]]
stiffness = 400
damping = [40.0, 40.0, 40.0]
"#,
        )
        .unwrap()
    }

    #[test]
    fn paths_read_and_write_by_index_and_name() {
        let mut v = doc();
        let k = KeyPath::parse("phases[draw].position[0].stiffness").unwrap();
        assert_eq!(k.get(&v).unwrap(), 400.0);
        k.set(&mut v, 250.0).unwrap();
        assert_eq!(k.get(&v).unwrap(), 250.0);
        let d = KeyPath::parse("phases[0].position[0].damping[2]").unwrap();
        d.set(&mut v, 12.0).unwrap();
        assert_eq!(d.get(&v).unwrap(), 12.0);
        let z = KeyPath::parse("phases[draw].position[0].damping_ratio").unwrap();
        z.set(&mut v, 0.7).unwrap();
        assert_eq!(z.get(&v).unwrap(), 0.7);
    }

    #[test]
    fn bad_paths_say_why() {
        let mut v = doc();
        for (path, what) in [
            ("phases[erase].duration_s", "no entry named"),
            ("phases[3].duration_s", "index 3"),
            ("phases[0].position[0].stiffness[1]", "scalar"),
            ("name", "not a number"),
            ("phases[0].missing.x", "no `missing`"),
        ] {
            let k = KeyPath::parse(path).unwrap();
            let e = k.set(&mut v, 1.0).unwrap_err().to_string();
            assert!(e.contains(what), "{path}: {e}");
        }
        for bad in ["", "a[", "a[]", "a..b", "a[x y]"] {
            assert!(KeyPath::parse(bad).is_err(), "{bad}");
        }
    }
}
