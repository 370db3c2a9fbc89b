use super::value::{ParamKind, ParamValue};
use bevy_ecs::prelude::*;
use std::fmt;
use std::path::Path;

/// What values a key allows beyond its type.
#[derive(Clone, Copy, Debug)]
pub enum Check {
    None,
    IntAtLeast(i64),
    /// Inclusive range.
    IntRange(i64, i64),
    /// An even integer in an inclusive range.
    EvenIntRange(i64, i64),
    /// Allowed strings.
    StrOneOf(&'static [&'static str]),
    /// Allowed integers, and a description of them for the error message.
    IntOneOf(&'static [i64], &'static str),
    FloatAbove(f64),
    FloatAtLeast(f64),
    /// Inclusive range.
    FloatRange(f64, f64),
    /// lo < value ≤ hi.
    FloatAboveAtMost(f64, f64),
    NonEmptyStr,
}

impl Check {
    /// The values it allows, as the parameter reference states them.
    pub fn allowed(&self, kind: ParamKind) -> String {
        let quoted = |set: &[&str]| {
            set.iter()
                .map(|s| format!("\"{s}\""))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match *self {
            Check::None if kind == ParamKind::Bool => "true, false".into(),
            Check::None => String::new(),
            Check::IntAtLeast(m) => format!("≥ {m}"),
            Check::IntRange(lo, hi) => format!("{lo} … {hi}"),
            Check::EvenIntRange(lo, hi) => format!("even, {lo} … {hi}"),
            Check::StrOneOf(set) => quoted(set),
            Check::IntOneOf(_, desc) => desc.into(),
            Check::FloatAbove(m) => format!("> {m}"),
            Check::FloatAtLeast(m) => format!("≥ {m}"),
            Check::FloatRange(lo, hi) => format!("[{lo}, {hi}]"),
            Check::FloatAboveAtMost(lo, hi) => format!("({lo}, {hi}]"),
            Check::NonEmptyStr => "non-empty".into(),
        }
    }

    fn apply(&self, v: &ParamValue) -> Result<(), String> {
        let bad = |what: String| Err(what);
        match (*self, v) {
            (Check::None, _) => Ok(()),
            (Check::IntAtLeast(m), ParamValue::Int(i)) if *i < m => bad(format!("must be ≥ {m}")),
            (Check::IntRange(lo, hi), ParamValue::Int(i)) if !(lo..=hi).contains(i) => {
                bad(format!("must lie in [{lo}, {hi}]"))
            }
            (Check::EvenIntRange(lo, hi), ParamValue::Int(i))
                if !(lo..=hi).contains(i) || i % 2 != 0 =>
            {
                bad(format!("must be an even number in [{lo}, {hi}]"))
            }
            (Check::StrOneOf(set), ParamValue::Str(s)) if !set.contains(&s.as_str()) => {
                bad(format!(
                    "is not allowed: use one of {}",
                    set.iter()
                        .map(|s| format!("\"{s}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
            (Check::IntOneOf(set, desc), ParamValue::Int(i)) if !set.contains(i) => {
                bad(format!("is not allowed: use one of {desc}"))
            }
            (Check::FloatAbove(m), ParamValue::Float(f)) if !(*f > m && f.is_finite()) => {
                bad(format!("must be a finite number > {m}"))
            }
            (Check::FloatAtLeast(m), ParamValue::Float(f)) if !(*f >= m && f.is_finite()) => {
                bad(format!("must be a finite number ≥ {m}"))
            }
            (Check::FloatRange(lo, hi), ParamValue::Float(f)) if !(*f >= lo && *f <= hi) => {
                bad(format!("must lie in [{lo}, {hi}]"))
            }
            (Check::FloatAboveAtMost(lo, hi), ParamValue::Float(f)) if !(*f > lo && *f <= hi) => {
                bad(format!("must lie in ({lo}, {hi}]"))
            }
            (Check::NonEmptyStr, ParamValue::Str(s)) if s.trim().is_empty() => {
                bad("must not be empty".to_string())
            }
            _ => Ok(()),
        }
    }
}

/// One key of `param.toml`.
#[derive(Clone, Debug)]
pub struct ParamSpec {
    pub section: &'static str,
    pub key: &'static str,
    pub default: ParamValue,
    pub doc: &'static str,
    pub check: Check,
}

impl ParamSpec {
    pub fn new(
        section: &'static str,
        key: &'static str,
        default: ParamValue,
        doc: &'static str,
    ) -> Self {
        ParamSpec {
            section,
            key,
            default,
            doc,
            check: Check::None,
        }
    }

    pub fn check(mut self, check: Check) -> Self {
        self.check = check;
        self
    }

    pub fn kind(&self) -> ParamKind {
        self.default.kind()
    }
}

/// A bad parameter file, key or value. `Display` is one line.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError(pub String);

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParamError {}

/// All keys a run knows, in print order, with the current problem's defaults.
#[derive(Clone, Debug, Default)]
pub struct ParamSchema {
    specs: Vec<ParamSpec>,
}

/// Sections print in this order; others follow in declaration order.
const SECTION_ORDER: [&str; 5] = ["Mode", "IO", "Time", "Hydro", "Problem"];

impl ParamSchema {
    pub fn new() -> Self {
        ParamSchema::default()
    }

    /// Declares a key. Declaring the same key twice is a programming error.
    pub fn declare(&mut self, spec: ParamSpec) -> &mut Self {
        assert!(
            self.find(spec.section, spec.key).is_none(),
            "parameter {}.{} declared twice",
            spec.section,
            spec.key
        );
        self.specs.push(spec);
        self
    }

    /// Replaces a declared key's default (a problem's own defaults).
    pub fn set_default(&mut self, section: &str, key: &str, value: ParamValue) -> &mut Self {
        let spec = self
            .specs
            .iter_mut()
            .find(|s| s.section == section && s.key == key)
            .unwrap_or_else(|| panic!("set_default of undeclared parameter {section}.{key}"));
        assert_eq!(
            spec.kind(),
            value.kind(),
            "default of {section}.{key} changes type"
        );
        spec.default = value;
        self
    }

    /// Every declared key, section by section in the order of a parameter file.
    pub fn specs(&self) -> Vec<&ParamSpec> {
        let sections = self.sections();
        let mut out: Vec<&ParamSpec> = self.specs.iter().collect();
        out.sort_by_key(|s| sections.iter().position(|x| *x == s.section));
        out
    }

    fn find(&self, section: &str, key: &str) -> Option<&ParamSpec> {
        self.specs
            .iter()
            .find(|s| s.section == section && s.key == key)
    }

    fn sections(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = SECTION_ORDER
            .iter()
            .copied()
            .filter(|s| self.specs.iter().any(|p| p.section == *s))
            .collect();
        for p in &self.specs {
            if !out.contains(&p.section) {
                out.push(p.section);
            }
        }
        out
    }

    /// The defaults alone.
    pub fn defaults(&self) -> Params {
        Params {
            entries: self
                .specs
                .iter()
                .map(|s| (s.clone(), s.default.clone()))
                .collect(),
            section_order: self.sections(),
        }
    }

    /// Defaults, overlaid by the file (if any), overlaid by `Section.Key=VALUE` overrides.
    pub fn resolve(&self, file: Option<&Path>, overrides: &[String]) -> Result<Params, ParamError> {
        let mut params = self.defaults();
        if let Some(path) = file {
            let text = crate::input_file::read_text(path).map_err(|e| {
                ParamError(format!(
                    "cannot read parameter file '{}': {}",
                    path.display(),
                    io_reason(&e)
                ))
            })?;
            self.apply_toml(&mut params, &text, &path.display().to_string())?;
        }
        for o in overrides {
            self.apply_override(&mut params, o)?;
        }
        Ok(params)
    }

    /// Overlays the keys of a TOML document; `origin` names it in errors.
    pub fn apply_toml(
        &self,
        params: &mut Params,
        text: &str,
        origin: &str,
    ) -> Result<(), ParamError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
            ParamError(format!(
                "{origin}:{line}:{col}: not valid TOML: {}",
                e.message().replace('\n', " ")
            ))
        })?;
        for (section, body) in &table {
            let toml::Value::Table(keys) = body else {
                return Err(ParamError(format!(
                    "{origin}: '{section}' is outside any section; keys belong in a section such as [{}]",
                    self.section_of_key(section).unwrap_or("Mode")
                )));
            };
            self.check_section(section, origin)?;
            for (key, value) in keys {
                let spec = self.lookup(section, key, origin)?;
                let v = ParamValue::from_toml(value, spec.kind())
                    .and_then(|v| spec.check.apply(&v).map(|_| v))
                    .map_err(|why| {
                        ParamError(format!("{origin}: [{section}] {key} = {value} {why}"))
                    })?;
                params.set(spec, v);
            }
        }
        Ok(())
    }

    /// Applies one `Section.Key=VALUE` override.
    pub fn apply_override(&self, params: &mut Params, text: &str) -> Result<(), ParamError> {
        let origin = format!("--set {text}");
        let Some((path, raw)) = text.split_once('=') else {
            return Err(ParamError(format!("{origin}: expected Section.Key=VALUE")));
        };
        let Some((section, key)) = path.trim().split_once('.') else {
            return Err(ParamError(format!(
                "{origin}: expected Section.Key=VALUE (e.g. Hydro.KernelEta=1.2)"
            )));
        };
        self.check_section(section, &origin)?;
        let spec = self.lookup(section, key, &origin)?;
        let raw = raw.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|t| t.get("v").cloned());
        let value = match (parsed, spec.kind()) {
            (Some(v), _) => v,
            // A bare word is a string where a string is asked: --set IO.OutDir=out
            (None, ParamKind::Str) => toml::Value::String(raw.to_string()),
            (None, kind) => {
                return Err(ParamError(format!(
                    "{origin}: '{raw}' is not {}",
                    kind.describe()
                )));
            }
        };
        let v = ParamValue::from_toml(&value, spec.kind())
            .and_then(|v| spec.check.apply(&v).map(|_| v))
            .map_err(|why| ParamError(format!("{origin}: {section}.{key} = {raw} {why}")))?;
        params.set(spec, v);
        Ok(())
    }

    fn check_section(&self, section: &str, origin: &str) -> Result<(), ParamError> {
        let sections = self.sections();
        if sections.contains(&section) {
            return Ok(());
        }
        let hint = match nearest(section, sections.iter().copied()) {
            Some(s) => format!("did you mean [{s}]? "),
            None => String::new(),
        };
        Err(ParamError(format!(
            "{origin}: unknown section [{section}]; {hint}(sections: {})",
            sections.join(", ")
        )))
    }

    fn lookup(&self, section: &str, key: &str, origin: &str) -> Result<&ParamSpec, ParamError> {
        if let Some(spec) = self.find(section, key) {
            return Ok(spec);
        }
        let keys: Vec<&str> = self
            .specs
            .iter()
            .filter(|s| s.section == section)
            .map(|s| s.key)
            .collect();
        let hint = if let Some(other) = self.specs.iter().find(|s| s.key == key) {
            format!("{key} belongs in [{}]", other.section)
        } else if let Some(k) = nearest(key, keys.iter().copied()) {
            format!("did you mean {section}.{k}?")
        } else {
            format!("keys of [{section}]: {}", keys.join(", "))
        };
        Err(ParamError(format!(
            "{origin}: unknown key {section}.{key}; {hint}"
        )))
    }

    fn section_of_key(&self, key: &str) -> Option<&'static str> {
        self.specs.iter().find(|s| s.key == key).map(|s| s.section)
    }
}

fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        std::io::ErrorKind::InvalidData => "not UTF-8 text".to_string(),
        _ => e.to_string(),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// The closest candidate by edit distance, if it is close enough to be a typo.
fn nearest<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let w = word.to_lowercase();
    candidates
        .map(|c| (strsim::levenshtein(&w, &c.to_lowercase()), c))
        .filter(|(d, c)| *d <= (c.len() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The effective parameters of a run.
#[derive(Resource, Clone, Debug)]
pub struct Params {
    entries: Vec<(ParamSpec, ParamValue)>,
    section_order: Vec<&'static str>,
}

impl Params {
    fn set(&mut self, spec: &ParamSpec, v: ParamValue) {
        let e = self
            .entries
            .iter_mut()
            .find(|(s, _)| s.section == spec.section && s.key == spec.key)
            .expect("key of the schema");
        e.1 = v;
    }

    pub fn get(&self, section: &str, key: &str) -> &ParamValue {
        self.entries
            .iter()
            .find(|(s, _)| s.section == section && s.key == key)
            .map(|(_, v)| v)
            .unwrap_or_else(|| panic!("parameter {section}.{key} was never declared"))
    }

    pub fn f64(&self, section: &str, key: &str) -> f64 {
        match self.get(section, key) {
            ParamValue::Float(f) => *f,
            ParamValue::Int(i) => *i as f64,
            other => panic!("{section}.{key} is {other}, not a number"),
        }
    }

    pub fn i64(&self, section: &str, key: &str) -> i64 {
        match self.get(section, key) {
            ParamValue::Int(i) => *i,
            other => panic!("{section}.{key} is {other}, not an integer"),
        }
    }

    pub fn usize(&self, section: &str, key: &str) -> usize {
        self.i64(section, key).max(0) as usize
    }

    pub fn str(&self, section: &str, key: &str) -> &str {
        match self.get(section, key) {
            ParamValue::Str(s) => s,
            other => panic!("{section}.{key} is {other}, not a string"),
        }
    }

    pub fn bool(&self, section: &str, key: &str) -> bool {
        match self.get(section, key) {
            ParamValue::Bool(b) => *b,
            other => panic!("{section}.{key} is {other}, not a boolean"),
        }
    }

    /// Overrides a value in code (tools such as `convergence` and `bench`).
    /// The value is checked like user input.
    pub fn with(mut self, section: &str, key: &str, v: ParamValue) -> Result<Params, ParamError> {
        let spec = self
            .entries
            .iter()
            .find(|(s, _)| s.section == section && s.key == key)
            .map(|(s, _)| s.clone())
            .ok_or_else(|| ParamError(format!("unknown key {section}.{key}")))?;
        let v = match (spec.kind(), v) {
            (ParamKind::Float, ParamValue::Int(i)) => ParamValue::Float(i as f64),
            (_, v) => v,
        };
        if v.kind() != spec.kind() {
            return Err(ParamError(format!(
                "{section}.{key}: expected {}",
                spec.kind().describe()
            )));
        }
        spec.check
            .apply(&v)
            .map_err(|why| ParamError(format!("{section}.{key} = {v} {why}")))?;
        self.set(&spec, v);
        Ok(self)
    }

    /// The complete effective `param.toml`, every key with its value and a comment.
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        for (n, section) in self.section_order.iter().enumerate() {
            if n > 0 {
                out.push('\n');
            }
            out.push_str(&format!("[{section}]\n"));
            for (spec, v) in self.entries.iter().filter(|(s, _)| s.section == *section) {
                for line in spec.doc.lines() {
                    out.push_str(&format!("  # {line}\n"));
                }
                out.push_str(&format!("  {} = {}\n", spec.key, v.to_toml_literal()));
            }
        }
        out
    }

    /// `{"Section": {"Key": value}}`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut root = serde_json::Map::new();
        for section in &self.section_order {
            let mut m = serde_json::Map::new();
            for (spec, v) in self.entries.iter().filter(|(s, _)| s.section == *section) {
                m.insert(spec.key.to_string(), v.to_json());
            }
            root.insert(section.to_string(), serde_json::Value::Object(m));
        }
        serde_json::Value::Object(root)
    }
}
