use std::fmt;

/// The type a key takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    Int,
    Float,
    Str,
    Bool,
}

impl ParamKind {
    pub fn describe(self) -> &'static str {
        match self {
            ParamKind::Int => "an integer",
            ParamKind::Float => "a number",
            ParamKind::Str => "a string",
            ParamKind::Bool => "true or false",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Int(i64),
    Float(f64),
    Str(String),
    Bool(bool),
}

impl ParamValue {
    pub fn kind(&self) -> ParamKind {
        match self {
            ParamValue::Int(_) => ParamKind::Int,
            ParamValue::Float(_) => ParamKind::Float,
            ParamValue::Str(_) => ParamKind::Str,
            ParamValue::Bool(_) => ParamKind::Bool,
        }
    }

    /// Converts a TOML value to `kind`; integers are accepted where a number is asked.
    pub fn from_toml(v: &toml::Value, kind: ParamKind) -> Result<ParamValue, String> {
        match (kind, v) {
            (ParamKind::Int, toml::Value::Integer(i)) => Ok(ParamValue::Int(*i)),
            (ParamKind::Float, toml::Value::Float(f)) => Ok(ParamValue::Float(*f)),
            (ParamKind::Float, toml::Value::Integer(i)) => Ok(ParamValue::Float(*i as f64)),
            (ParamKind::Str, toml::Value::String(s)) => Ok(ParamValue::Str(s.clone())),
            (ParamKind::Bool, toml::Value::Boolean(b)) => Ok(ParamValue::Bool(*b)),
            _ => Err(format!(
                "has the wrong type ({}): expected {}",
                toml_type_name(v),
                kind.describe()
            )),
        }
    }

    /// The value as a TOML literal, e.g. `1.0`, `"out"`, `true`.
    pub fn to_toml_literal(&self) -> String {
        match self {
            ParamValue::Int(i) => i.to_string(),
            ParamValue::Float(f) => {
                let v = toml::Value::Float(*f);
                v.to_string()
            }
            ParamValue::Str(s) => toml::Value::String(s.clone()).to_string(),
            ParamValue::Bool(b) => b.to_string(),
        }
    }

    pub fn to_json(&self) -> serde_json::Value {
        match self {
            ParamValue::Int(i) => serde_json::json!(i),
            ParamValue::Float(f) => serde_json::json!(f),
            ParamValue::Str(s) => serde_json::json!(s),
            ParamValue::Bool(b) => serde_json::json!(b),
        }
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_toml_literal())
    }
}

fn toml_type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}
