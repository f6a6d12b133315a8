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

/// A place in a format-preserving TOML document: a table's entry, an element of an inline
/// array, or a table of an array of tables.
enum Node<'a> {
    Item(&'a mut toml_edit::Item),
    Value(&'a mut toml_edit::Value),
    Table(&'a mut toml_edit::Table),
}

impl<'a> Node<'a> {
    fn table_like(self) -> Option<&'a mut dyn toml_edit::TableLike> {
        match self {
            Node::Item(i) => i.as_table_like_mut(),
            Node::Value(v) => v
                .as_inline_table_mut()
                .map(|t| t as &mut dyn toml_edit::TableLike),
            Node::Table(t) => Some(t as &mut dyn toml_edit::TableLike),
        }
    }

    fn value(self) -> Option<&'a mut toml_edit::Value> {
        match self {
            Node::Item(i) => i.as_value_mut(),
            Node::Value(v) => Some(v),
            Node::Table(_) => None,
        }
    }
}

/// `v` replaced by `new`, its comments and spacing kept.
pub(crate) fn replace_kept(v: &mut toml_edit::Value, new: toml_edit::Value) {
    let decor = v.decor().clone();
    *v = new;
    *v.decor_mut() = decor;
}

fn put(v: &mut toml_edit::Value, x: f64) {
    replace_kept(v, toml_edit::Value::from(x));
}

fn is_number(v: &toml_edit::Value) -> bool {
    v.as_float().is_some() || v.as_integer().is_some()
}

impl KeyPath {
    /// [`KeyPath::set`] on the task file's text as a document that keeps its comments,
    /// ordering and spacing: only the number at this path changes (a key the file left out is
    /// added to its table, a table it left out is added too).
    pub fn set_in(&self, doc: &mut toml_edit::DocumentMut, x: f64) -> Result<(), KeyError> {
        if !x.is_finite() {
            return Err(self.error(format!("{x} is not a finite number")));
        }
        let last = self.steps.len() - 1;
        let mut node = Node::Item(doc.as_item_mut());
        for (k, step) in self.steps.iter().enumerate() {
            let table = node
                .table_like()
                .ok_or_else(|| self.error(format!("`{}` is not under a table", step.key)))?;
            if k == last && step.selectors.is_empty() {
                match table.get_mut(&step.key).map(|i| i.as_value_mut()) {
                    Some(Some(v)) if is_number(v) => put(v, x),
                    Some(_) => return Err(self.error("is not a number (a scalar gain or value)")),
                    None => {
                        table.insert(&step.key, toml_edit::value(x));
                    }
                }
                return Ok(());
            }
            if table.get(&step.key).is_none() && step.selectors.is_empty() {
                let mut t = toml_edit::Table::new();
                t.set_implicit(true);
                table.insert(&step.key, toml_edit::Item::Table(t));
            }
            node = Node::Item(
                table
                    .get_mut(&step.key)
                    .ok_or_else(|| self.error(format!("no `{}` here", step.key)))?,
            );
            for s in &step.selectors {
                node = self.select_in(node, s)?;
            }
        }
        match node.value() {
            Some(v) if is_number(v) => {
                put(v, x);
                Ok(())
            }
            _ => Err(self.error("is not a number")),
        }
    }

    /// The element `s` selects in an array (inline, or of tables).
    fn select_in<'a>(&self, node: Node<'a>, s: &Selector) -> Result<Node<'a>, KeyError> {
        let named = |t: &dyn toml_edit::TableLike, n: &str| {
            t.get("name").and_then(|i| i.as_str()) == Some(n)
        };
        match node {
            Node::Item(toml_edit::Item::ArrayOfTables(a)) => {
                let n = a.len();
                let found = match s {
                    Selector::Index(i) => a.get_mut(*i),
                    Selector::Name(name) => a.iter_mut().find(|t| named(*t, name)),
                };
                found
                    .map(Node::Table)
                    .ok_or_else(|| self.error(format!("no entry {s:?} in a list of {n}")))
            }
            other => {
                let v = other
                    .value()
                    .ok_or_else(|| self.error("a selector on something that is not a list"))?;
                if is_number(v) {
                    return Err(self.error(
                        "a scalar here: write it as a list in the task file to vary one entry",
                    ));
                }
                let a = v
                    .as_array_mut()
                    .ok_or_else(|| self.error("a selector on something that is not a list"))?;
                let n = a.len();
                let found = match s {
                    Selector::Index(i) => a.get_mut(*i),
                    Selector::Name(name) => a.iter_mut().find(|v| {
                        v.as_inline_table()
                            .is_some_and(|t| named(t as &dyn toml_edit::TableLike, name))
                    }),
                };
                found
                    .map(Node::Value)
                    .ok_or_else(|| self.error(format!("no entry {s:?} in a list of {n}")))
            }
        }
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

    /// Set on the text as a document: the same values as on the TOML value, and every comment
    /// and the order of the keys kept.
    #[test]
    fn paths_set_in_a_document_keep_its_comments() {
        let text = r#"# a task
name = "t"
[[phases]]
name = "draw"   # the first phase
duration_s = 7.0
[[phases.position]]
stiffness = 400          # K_p
damping = [40.0, 40.0, 40.0]
trajectory = [{ type = "constant", position_m = [0.5, 0.0, 0.3] }]
"#;
        let mut edit: toml_edit::DocumentMut = text.parse().unwrap();
        let mut v = doc();
        for (path, x) in [
            ("phases[draw].position[0].stiffness", 250.0),
            ("phases[0].position[0].damping[2]", 12.0),
            ("phases[draw].position[0].damping_ratio", 0.7),
            ("phases[0].position[0].trajectory[0].position_m[1]", 0.05),
            ("environment.table.height_m", 0.1),
        ] {
            let k = KeyPath::parse(path).unwrap();
            k.set_in(&mut edit, x).unwrap();
            let read: Value = toml::from_str(&edit.to_string()).unwrap();
            assert_eq!(k.get(&read).unwrap(), x, "{path}");
            if !path.contains("trajectory") && !path.starts_with("environment") {
                k.set(&mut v, x).unwrap();
            }
        }
        let out = edit.to_string();
        for kept in [
            "# a task",
            "# the first phase",
            "stiffness = 250.0          # K_p",
        ] {
            assert!(out.contains(kept), "{kept} in\n{out}");
        }
        assert!(
            out.find("name = \"t\"") < out.find("[[phases]]"),
            "the order kept"
        );
        for (path, what) in [
            ("phases[erase].duration_s", "no entry"),
            ("phases[0].position[0].stiffness[1]", "scalar"),
            ("name", "not a number"),
        ] {
            let e = KeyPath::parse(path)
                .unwrap()
                .set_in(&mut edit, 1.0)
                .unwrap_err();
            assert!(e.to_string().contains(what), "{path}: {e}");
        }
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
