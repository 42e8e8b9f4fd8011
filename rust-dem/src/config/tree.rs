//! An OpenFOAM dictionary as OpenFOAM read it, and serde on top of it.
//!
//! rust-dem does not parse dictionary files itself: OpenFOAM's reader does
//! (`#include`, `$var`, `#eval`, merged sub-dictionaries ...), and the
//! converter `openfoam-solver/dictToJson` hands over the expanded tree as
//! JSON, each entry with its keyword, file and line. The solver passes that
//! text through the C ABI; the `rust-dem` command gets it from the
//! `demDictToJson` utility ([`Dict::read_file`]).
//!
//! [`Dict::deserialize`] builds any serde type from the tree. Its
//! deserializer refuses keywords a struct does not have (with the closest
//! one and the full list), picks enum variants by keyword (with the allowed
//! values), and prefixes every message with the file, line and dictionary of
//! the entry at fault:
//!
//! ```text
//! /case/constant/demProperties line 27, dictionary 'contact': keyword 'normalModel' has unknown value 'hertzz' (did you mean 'hertz'?); allowed values: hertz, linear
//! ```
//!
//! A sub-model given as a dictionary is an enum whose variant is named by the
//! dictionary's `model` keyword: `lubrication { model joseph; ... }`.

use crate::error::{DemError, Result};
use serde::Deserialize;
use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The keyword naming the variant of a sub-model dictionary.
const MODEL_KEY: &str = "model";

/// The converter utility built by `./Allwmake`.
const CONVERTER: &str = "demDictToJson";

/// One entry of a dictionary as the converter writes it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Entry {
    /// The keyword ("" for the top level).
    pub keyword: String,
    /// The file the entry was read from (an `#include`d file for its entries).
    pub file: String,
    /// The line of the keyword in `file` (0: unknown).
    pub line: usize,
    /// Whether the keyword is a regular expression (`"(a|b)" 1;`).
    #[serde(default)]
    pub pattern: bool,
    /// The tokens of a value entry.
    pub value: Option<Vec<Token>>,
    /// The entries of a sub-dictionary.
    pub dict: Option<Vec<Entry>>,
}

/// One token of a value entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Token {
    /// A number.
    Number(f64),
    /// A word or a quoted string (`nan` and `inf` arrive as words).
    Word(String),
    /// A `( ... )` list.
    List(Vec<Token>),
    /// A `[ ... ]` dimension set.
    Dimensions {
        /// Its contents.
        dimensions: Vec<Token>,
    },
}

impl fmt::Display for Token {
    /// The token in dictionary syntax, e.g. `(0 -9.81 0)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Token::Number(x) if *x != 0.0 && !(1e-4..1e15).contains(&x.abs()) => write!(f, "{x:e}"),
            Token::Number(x) => write!(f, "{x}"),
            Token::Word(w) => f.write_str(w),
            Token::List(items) => write!(f, "({})", join(items)),
            Token::Dimensions { dimensions } => write!(f, "[{}]", join(dimensions)),
        }
    }
}

fn join(tokens: &[Token]) -> String {
    tokens.iter().map(ToString::to_string).collect::<Vec<_>>().join(" ")
}

/// Where a message points: `FILE[ line N][, dictionary 'scope']`.
fn place(file: &str, line: usize, scope: &str) -> String {
    let line = if line > 0 { format!(" line {line}") } else { String::new() };
    let scope = if scope.is_empty() { String::new() } else { format!(", dictionary '{scope}'") };
    format!("{file}{line}{scope}")
}

fn join_scope(parent: &str, key: &str) -> String {
    if parent.is_empty() { key.to_string() } else { format!("{parent}/{key}") }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (diag + usize::from(ca != *cb)).min(row[j] + 1).min(up + 1);
            diag = up;
        }
    }
    row[b.len()]
}

/// The closest candidate to `word` (case-insensitively), if it is close enough.
fn suggest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let word = word.to_lowercase();
    let limit = match word.chars().count() {
        0..=3 => 1,
        4..=6 => 2,
        _ => 3,
    };
    let scored = candidates.iter().map(|c| (edit_distance(&word, &c.to_lowercase()), *c));
    scored.filter(|(d, _)| *d <= limit).min_by_key(|(d, _)| *d).map(|(_, c)| c)
}

/// ` (did you mean 'x'?)` when a candidate is close to `word`, else "".
pub(crate) fn did_you_mean(word: &str, candidates: &[&str]) -> String {
    suggest(word, candidates).map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default()
}

/// An error of the deserializer: a message still without its place, a
/// missing keyword, or a finished message.
#[derive(Debug)]
pub enum Error {
    /// From a `Deserialize` impl (a range check, serde's own): the entry's
    /// place, keyword and value are put in front of it.
    Custom(String),
    /// A struct field is missing: the dictionary's place is put in front.
    Missing(String),
    /// A complete message.
    Placed(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Custom(m) | Error::Placed(m) => f.write_str(m),
            Error::Missing(k) => write!(f, "keyword '{k}' is missing"),
        }
    }
}

impl std::error::Error for Error {}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error::Custom(msg.to_string())
    }
    fn missing_field(field: &'static str) -> Self {
        Error::Missing(field.to_string())
    }
}

/// Skips a leading `[dims]` or `name [dims]` (`nu [0 2 -1 0 0 0 0] 1e-06;`).
fn strip_dims(t: &[Token]) -> &[Token] {
    match t {
        [Token::Word(_), Token::Dimensions { .. }, rest @ ..] | [Token::Dimensions { .. }, rest @ ..] => rest,
        _ => t,
    }
}

fn non_finite(t: &Token) -> bool {
    match t {
        Token::Word(w) => matches!(w.to_lowercase().trim_start_matches(['-', '+']), "nan" | "inf" | "infinity"),
        Token::List(items) => items.iter().any(non_finite),
        _ => false,
    }
}

/// A parsed dictionary file (or a sub-dictionary of one).
#[derive(Debug, Clone, PartialEq)]
pub struct Dict {
    entry: Entry,
    scope: String,
}

impl Dict {
    /// The tree from the converter's JSON text.
    pub fn from_json(text: &str) -> Result<Dict> {
        let entry: Entry = serde_json::from_str(text)
            .map_err(|e| DemError::Input(format!("the settings handed over as JSON are not the converter's tree ({e})")))?;
        if entry.dict.is_none() {
            return Err(DemError::Input("the settings handed over as JSON are not a dictionary".into()));
        }
        Ok(Dict { entry, scope: String::new() })
    }

    /// Read the dictionary file at `path` with OpenFOAM's reader (the
    /// `demDictToJson` utility).
    pub fn read_file(path: &Path) -> Result<Dict> {
        if !path.is_file() {
            return Err(DemError::Input(format!("cannot read dictionary file {}: no such file", path.display())));
        }
        let exe = converter()?;
        let mut cmd = Command::new(&exe);
        if std::env::var_os("WM_PROJECT_DIR").is_none() {
            // OpenFOAM needs its etc/controlDict before main(): where Debian's
            // package installs it, as etc/bashrc sets (for a caller that has
            // not sourced it).
            cmd.env("WM_PROJECT_DIR", "/usr/share/openfoam");
        }
        if let Ok(dir) = std::env::current_dir() {
            // OpenFOAM warns when PWD is not the working directory (a caller
            // that changed directory without updating it).
            cmd.env("PWD", dir);
        }
        let out = cmd
            .arg(path)
            .output()
            .map_err(|e| DemError::Io(format!("cannot run {}: {e}", exe.display())))?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        if !out.status.success() {
            return Err(DemError::Input(stderr.trim().to_string()));
        }
        if !stderr.trim().is_empty() {
            // OpenFOAM's warnings while reading
            crate::diagnostics::messages::warning(stderr.trim_end());
        }
        Self::from_json(&String::from_utf8_lossy(&out.stdout))
    }

    /// Parse dictionary `text` (through a scratch file and [`Dict::read_file`]);
    /// messages name `source`.
    pub fn parse(text: &str, source: &str) -> Result<Dict> {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!("rust-dem-dict-{}-{}", std::process::id(), COUNT.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&dir).map_err(|e| DemError::Io(format!("cannot create {}: {e}", dir.display())))?;
        let file = dir.join(Path::new(source).file_name().unwrap_or("dictionary".as_ref()));
        // A text without its FoamFile header gets one (OpenFOAM's reader
        // wants it in a file), on its first line so that line numbers hold.
        let text = if text.contains("FoamFile") {
            text.to_string()
        } else {
            format!("FoamFile {{ version 2.0; format ascii; class dictionary; object dictionary; }} {text}")
        };
        let read = std::fs::write(&file, text)
            .map_err(|e| DemError::Io(format!("cannot write {}: {e}", file.display())))
            .and_then(|()| Self::read_file(&file));
        let _ = std::fs::remove_dir_all(&dir);
        let scratch = file.display().to_string();
        match read {
            Ok(mut d) => {
                rename_file(&mut d.entry, &scratch, source);
                Ok(d)
            }
            Err(DemError::Input(m)) => Err(DemError::Input(m.replace(&scratch, source))),
            Err(e) => Err(e),
        }
    }

    /// The file the dictionary was read from.
    pub fn file(&self) -> &str {
        &self.entry.file
    }

    /// The path of this dictionary in its file, e.g. `contact/temperature`
    /// ("" for the top level).
    pub fn scope(&self) -> &str {
        &self.scope
    }

    fn entries(&self) -> &[Entry] {
        self.entry.dict.as_deref().unwrap_or_default()
    }

    /// The entry `key` (literal keywords first, then the last matching pattern).
    fn get(&self, key: &str) -> Option<&Entry> {
        let entries = self.entries();
        entries.iter().find(|e| !e.pattern && e.keyword == key).or_else(|| entries.iter().rev().find(|e| e.pattern && matches(&e.keyword, key)))
    }

    /// The sub-dictionary `key`, if there is one.
    pub fn sub_dict(&self, key: &str) -> Option<Dict> {
        let e = self.get(key).filter(|e| e.dict.is_some())?;
        Some(Dict { entry: Entry { keyword: key.into(), ..e.clone() }, scope: join_scope(&self.scope, key) })
    }

    /// Where messages about this dictionary point: `FILE line N, dictionary 'scope'`.
    pub fn place(&self) -> String {
        place(&self.entry.file, self.entry.line, &self.scope)
    }

    /// Where messages about the entry `key` point (the dictionary's place if absent).
    pub fn place_of(&self, key: &str) -> String {
        match self.get(key) {
            Some(e) => place(&e.file, e.line, &self.scope),
            None => place(&self.entry.file, 0, &self.scope),
        }
    }

    /// Build `T` from the whole dictionary (a struct refuses unknown keywords).
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T> {
        let de = De { entry: self.entry.clone(), tokens: Vec::new(), scope: parent_scope(&self.scope), top: self.scope.is_empty() };
        T::deserialize(de).map_err(|e| self.finish(e))
    }

    /// The value of entry `key` as a `T` (`None` when absent).
    pub fn value_opt<T: DeserializeOwned>(&self, key: &str) -> Result<Option<T>> {
        let Some(e) = self.get(key) else { return Ok(None) };
        let e = Entry { keyword: key.into(), ..e.clone() };
        let tokens = e.value.clone().unwrap_or_default();
        let de = De { entry: e.clone(), tokens, scope: self.scope.clone(), top: false };
        T::deserialize(de).map(Some).map_err(|err| DemError::Input(place_error(err, &e, &self.scope).to_string()))
    }

    /// The value of entry `key` as a `T`; a missing keyword is an error.
    pub fn value<T: DeserializeOwned>(&self, key: &str) -> Result<T> {
        self.value_opt(key)?.ok_or_else(|| DemError::Input(format!("{}: keyword '{key}' is missing", place(&self.entry.file, 0, &self.scope))))
    }

    fn finish(&self, e: Error) -> DemError {
        DemError::Input(match e {
            Error::Placed(m) => m,
            Error::Missing(k) => format!("{}: keyword '{k}' is missing", place(&self.entry.file, 0, &self.scope)),
            Error::Custom(m) => format!("{}: {m}", self.place()),
        })
    }
}

fn parent_scope(scope: &str) -> String {
    scope.rsplit_once('/').map(|(p, _)| p.to_string()).unwrap_or_default()
}

fn rename_file(e: &mut Entry, from: &str, to: &str) {
    if e.file == from {
        e.file = to.to_string();
    }
    for child in e.dict.iter_mut().flatten() {
        rename_file(child, from, to);
    }
}

/// Whether the regular-expression keyword `pattern` matches all of `key`
/// (OpenFOAM matches whole keywords).
fn matches(pattern: &str, key: &str) -> bool {
    regex_lite::Regex::new(&format!("^(?:{pattern})$")).is_ok_and(|r| r.is_match(key))
}

/// The file this library was loaded from (the executable when linked
/// statically): the mapping of /proc/self/maps that holds this function.
fn library_file() -> Option<PathBuf> {
    let here = library_file as *const () as usize;
    let maps = std::fs::read_to_string("/proc/self/maps").ok()?;
    maps.lines().find_map(|line| {
        let mut fields = line.split_whitespace();
        let (lo, hi) = fields.next()?.split_once('-')?;
        let (lo, hi) = (usize::from_str_radix(lo, 16).ok()?, usize::from_str_radix(hi, 16).ok()?);
        let path = fields.nth(4)?;
        (lo <= here && here < hi && path.starts_with('/')).then(|| PathBuf::from(path))
    })
}

/// The `demDictToJson` utility: on `PATH`, or in `platforms/<options>/bin`
/// next to or above the running executable or this library (the rust-dem
/// command in `platforms/<options>/bin` or `target/release`, a test in
/// `target/release/deps`, the library in `platforms/<options>/lib`).
fn converter() -> Result<PathBuf> {
    let on_path = std::env::var_os("PATH").into_iter().flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>()).map(|d| d.join(CONVERTER));
    let files = [std::env::current_exe().ok(), library_file()];
    let near_exe = files.iter().flatten().flat_map(|e| e.ancestors().skip(1)).flat_map(|dir| {
        let platforms = std::fs::read_dir(dir.join("platforms")).into_iter().flatten().flatten().map(|p| p.path().join("bin").join(CONVERTER));
        std::iter::once(dir.join(CONVERTER)).chain(platforms).collect::<Vec<_>>()
    });
    on_path.chain(near_exe).find(|p| p.is_file()).ok_or_else(|| {
        DemError::Input(format!(
            "cannot find {CONVERTER}, the OpenFOAM dictionary reader that rust-dem reads case files with: build it with \
             ./Allwmake at the top of the repository (it goes to platforms/<options>/bin) and put that folder on PATH \
             (. etc/bashrc)"
        ))
    })
}

/// Put the place, keyword and value of `entry` (in dictionary `scope`) in
/// front of a message that has none yet.
fn place_error(err: Error, entry: &Entry, scope: &str) -> Error {
    match err {
        Error::Custom(m) => match &entry.value {
            Some(tokens) => Error::Placed(format!("{}: '{} {}' {m}", place(&entry.file, entry.line, scope), entry.keyword, join(tokens))),
            None => Error::Placed(format!("{}: {m}", place(&entry.file, entry.line, &join_scope(scope, &entry.keyword)))),
        },
        other => other,
    }
}

/// The deserializer of one entry (or of one item of a list entry).
struct De {
    /// The entry (for a list item, the list's entry: its place).
    entry: Entry,
    /// The tokens being read.
    tokens: Vec<Token>,
    /// The scope of the dictionary holding the entry.
    scope: String,
    /// Whether the entry is the top-level dictionary.
    top: bool,
}

const SWITCH: &str = "a switch (on/off, yes/no, true/false)";

impl De {
    fn own_scope(&self) -> String {
        if self.top { String::new() } else { join_scope(&self.scope, &self.entry.keyword) }
    }

    /// "keyword 'k' has value 'v' but expected WHAT, e.g. k EXAMPLE".
    fn bad(&self, what: &str, example: &str) -> Error {
        let key = &self.entry.keyword;
        let at = place(&self.entry.file, self.entry.line, &self.scope);
        match &self.entry.value {
            None => Error::Placed(format!("{at}: keyword '{key}' is a sub-dictionary but expected {what}, e.g. {key} {example}")),
            Some(tokens) => {
                let found = if tokens.is_empty() { "no value".to_string() } else { format!("value '{}'", join(tokens)) };
                let note = if tokens.iter().any(non_finite) { " (nan and inf are not allowed)" } else { "" };
                Error::Placed(format!("{at}: keyword '{key}' has {found} but expected {what}{note}, e.g. {key} {example}"))
            }
        }
    }

    /// Whether this is a sub-dictionary (not a value or a list item).
    fn is_dict(&self) -> bool {
        self.entry.dict.is_some() && self.tokens.is_empty()
    }

    /// The entry that names an enum's variant: this one (`normalModel
    /// hertz;`) or, for a sub-model dictionary, its `model` entry.
    fn tag(&self, allowed: &str) -> std::result::Result<De, Error> {
        if !self.is_dict() {
            return Ok(De { entry: self.entry.clone(), tokens: self.tokens.clone(), scope: self.scope.clone(), top: false });
        }
        let scope = self.own_scope();
        match self.entry.dict.iter().flatten().find(|e| e.keyword == MODEL_KEY) {
            Some(model) => Ok(De { entry: model.clone(), tokens: model.value.clone().unwrap_or_default(), scope, top: false }),
            None => Err(Error::Placed(format!("{}: keyword '{MODEL_KEY}' is missing (one of: {allowed})", place(&self.entry.file, 0, &scope)))),
        }
    }

    fn item(&self, token: &Token) -> De {
        De { entry: self.entry.clone(), tokens: vec![token.clone()], scope: self.scope.clone(), top: false }
    }

    /// The entries of this dictionary for a struct with `fields`: unknown
    /// keywords refused; a field without a literal entry takes the last
    /// pattern entry that matches it.
    fn struct_entries(&self, fields: &[&str], skip: &[&str]) -> std::result::Result<Vec<Entry>, Error> {
        let entries = self.entry.dict.as_deref().unwrap_or_default();
        let scope = self.own_scope();
        let mut out = Vec::new();
        for e in entries {
            if skip.contains(&e.keyword.as_str()) || (self.top && e.keyword == "FoamFile") {
                continue;
            }
            let known = if e.pattern { fields.iter().any(|f| matches(&e.keyword, f)) } else { fields.contains(&e.keyword.as_str()) };
            if !known {
                let within = if scope.is_empty() { "the top-level dictionary".to_string() } else { format!("dictionary '{scope}'") };
                return Err(Error::Placed(format!(
                    "{}: unknown keyword '{}' in {within}{}; allowed keywords: {}",
                    place(&e.file, e.line, ""),
                    e.keyword,
                    did_you_mean(&e.keyword, fields),
                    fields.join(", ")
                )));
            }
            if !e.pattern {
                out.push(e.clone());
            }
        }
        for f in fields {
            if !out.iter().any(|e| e.keyword == *f) {
                if let Some(p) = entries.iter().rev().find(|e| e.pattern && matches(&e.keyword, f)) {
                    out.push(Entry { keyword: f.to_string(), pattern: false, ..p.clone() });
                }
            }
        }
        Ok(out)
    }

    fn visit_struct<'de, V: Visitor<'de>>(self, fields: &'static [&'static str], skip: &[&str], visitor: V) -> std::result::Result<V::Value, Error> {
        if self.entry.dict.is_none() {
            return Err(self.bad("a sub-dictionary", "{ ... }"));
        }
        let entries = self.struct_entries(fields, skip)?;
        let scope = self.own_scope();
        let map = Map { entries: entries.into_iter(), scope: scope.clone(), current: None };
        visitor.visit_map(map).map_err(|e| match e {
            Error::Missing(k) => Error::Placed(format!("{}: keyword '{k}' is missing", place(&self.entry.file, 0, &scope))),
            Error::Custom(m) => Error::Placed(format!("{}: {m}", place(&self.entry.file, self.entry.line, &scope))),
            placed => placed,
        })
    }

    fn integer(&self) -> Option<i64> {
        match self.tokens.as_slice() {
            [Token::Number(x)] if x.fract() == 0.0 && x.abs() < 9.0e15 => Some(*x as i64),
            _ => None,
        }
    }
}

macro_rules! integers {
    ($($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
            match self.integer() {
                Some(n) => visitor.visit_i64(n),
                None => Err(self.bad("an integer", "10;")),
            }
        }
    )*};
}

impl<'de> de::Deserializer<'de> for De {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        if self.is_dict() {
            return self.deserialize_map(visitor);
        }
        match self.tokens.as_slice() {
            [] => visitor.visit_unit(),
            [Token::Number(x)] => visitor.visit_f64(*x),
            [Token::Word(w)] => visitor.visit_str(w),
            [Token::List(items)] => visitor.visit_seq(Seq { items: items.iter().map(|t| self.item(t)).collect::<Vec<_>>().into_iter() }),
            many => visitor.visit_seq(Seq { items: many.iter().map(|t| self.item(t)).collect::<Vec<_>>().into_iter() }),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        match strip_dims(&self.tokens) {
            [Token::Number(x)] => visitor.visit_f64(*x),
            _ => Err(self.bad("a scalar", "1e5;")),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        self.deserialize_f64(visitor)
    }

    integers!(deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64);

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        match self.tokens.as_slice() {
            [Token::Word(w)] => match w.as_str() {
                "on" | "yes" | "true" | "y" => visitor.visit_bool(true),
                "off" | "no" | "false" | "n" | "none" => visitor.visit_bool(false),
                _ => Err(self.bad(SWITCH, "on;")),
            },
            _ => Err(self.bad(SWITCH, "on;")),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        match self.tokens.as_slice() {
            [Token::Word(w)] => visitor.visit_str(w),
            _ => Err(self.bad("a word", "name;")),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        self.deserialize_str(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(self, _name: &'static str, visitor: V) -> std::result::Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        match strip_dims(&self.tokens) {
            [Token::List(items)] => visitor.visit_seq(Seq { items: items.iter().map(|t| self.item(t)).collect::<Vec<_>>().into_iter() }),
            _ => Err(self.bad("a list", "(a b);")),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, _len: usize, visitor: V) -> std::result::Result<V::Value, Error> {
        self.deserialize_seq(visitor)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(self, _name: &'static str, _len: usize, visitor: V) -> std::result::Result<V::Value, Error> {
        self.deserialize_seq(visitor)
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        let Some(entries) = self.entry.dict.clone() else { return Err(self.bad("a sub-dictionary", "{ ... }")) };
        visitor.visit_map(Map { entries: entries.into_iter(), scope: self.own_scope(), current: None })
    }

    fn deserialize_struct<V: Visitor<'de>>(self, _name: &'static str, fields: &'static [&'static str], visitor: V) -> std::result::Result<V::Value, Error> {
        self.visit_struct(fields, &[], visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(self, _name: &'static str, variants: &'static [&'static str], visitor: V) -> std::result::Result<V::Value, Error> {
        let allowed = variants.join(", ");
        let tag = self.tag(&allowed)?;
        let [Token::Word(name)] = tag.tokens.as_slice() else {
            return Err(tag.bad(&format!("one of: {allowed}"), &format!("{};", variants[0])));
        };
        if !variants.contains(&name.as_str()) {
            return Err(Error::Placed(format!(
                "{}: keyword '{}' has unknown value '{name}'{}; allowed values: {allowed}",
                place(&tag.entry.file, tag.entry.line, &tag.scope),
                tag.entry.keyword,
                did_you_mean(name, variants),
            )));
        }
        visitor.visit_enum(Variant { name: name.clone(), de: self })
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        self.deserialize_str(visitor)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        visitor.visit_unit()
    }

    fn deserialize_unit<V: Visitor<'de>>(self, visitor: V) -> std::result::Result<V::Value, Error> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! { i128 u128 char bytes byte_buf unit_struct }
}

/// The items of a list entry.
struct Seq {
    items: std::vec::IntoIter<De>,
}

impl<'de> de::SeqAccess<'de> for Seq {
    type Error = Error;

    fn next_element_seed<T: de::DeserializeSeed<'de>>(&mut self, seed: T) -> std::result::Result<Option<T::Value>, Error> {
        self.items.next().map(|de| seed.deserialize(de)).transpose()
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}

/// The entries of a dictionary.
struct Map {
    entries: std::vec::IntoIter<Entry>,
    /// The scope of the dictionary.
    scope: String,
    current: Option<Entry>,
}

impl<'de> de::MapAccess<'de> for Map {
    type Error = Error;

    fn next_key_seed<K: de::DeserializeSeed<'de>>(&mut self, seed: K) -> std::result::Result<Option<K::Value>, Error> {
        let Some(e) = self.entries.next() else { return Ok(None) };
        let key = seed.deserialize(e.keyword.as_str().into_deserializer())?;
        self.current = Some(e);
        Ok(Some(key))
    }

    fn next_value_seed<V: de::DeserializeSeed<'de>>(&mut self, seed: V) -> std::result::Result<V::Value, Error> {
        let e = self.current.take().expect("next_value_seed before next_key_seed");
        let tokens = e.value.clone().unwrap_or_default();
        let de = De { entry: e.clone(), tokens, scope: self.scope.clone(), top: false };
        seed.deserialize(de).map_err(|err| place_error(err, &e, &self.scope))
    }
}

/// The variant of an enum: a word, or the `model` of a sub-dictionary.
struct Variant {
    name: String,
    de: De,
}

impl<'de> de::EnumAccess<'de> for Variant {
    type Error = Error;
    type Variant = De;

    fn variant_seed<V: de::DeserializeSeed<'de>>(self, seed: V) -> std::result::Result<(V::Value, De), Error> {
        let v = seed.deserialize(self.name.as_str().into_deserializer())?;
        Ok((v, self.de))
    }
}

impl<'de> de::VariantAccess<'de> for De {
    type Error = Error;

    /// A sub-model without coefficients: `model` is its dictionary's only keyword.
    fn unit_variant(self) -> std::result::Result<(), Error> {
        if self.is_dict() {
            self.struct_entries(&[MODEL_KEY], &[])?;
        }
        Ok(())
    }

    fn newtype_variant_seed<T: de::DeserializeSeed<'de>>(self, seed: T) -> std::result::Result<T::Value, Error> {
        seed.deserialize(self)
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> std::result::Result<V::Value, Error> {
        de::Deserializer::deserialize_seq(self, visitor)
    }

    /// The sub-model's coefficients: the dictionary's entries but `model`.
    fn struct_variant<V: Visitor<'de>>(self, fields: &'static [&'static str], visitor: V) -> std::result::Result<V::Value, Error> {
        if self.entry.dict.is_none() {
            let mut wanted = fields.to_vec();
            wanted.insert(0, MODEL_KEY);
            return Err(self.bad(&format!("a sub-dictionary with {}", wanted.join(", ")), "{ model ...; }"));
        }
        let mut allowed = fields.to_vec();
        allowed.push(MODEL_KEY);
        let entries = self.struct_entries(&allowed, &[])?;
        let scope = self.own_scope();
        let entries: Vec<Entry> = entries.into_iter().filter(|e| e.keyword != MODEL_KEY).collect();
        let file = self.entry.file.clone();
        visitor.visit_map(Map { entries: entries.into_iter(), scope: scope.clone(), current: None }).map_err(|e| match e {
            Error::Missing(k) => Error::Placed(format!("{}: keyword '{k}' is missing", place(&file, 0, &scope))),
            other => other,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree as the converter writes it, without running it.
    fn tree(entries: &str) -> Dict {
        Dict::from_json(&format!(r#"{{"keyword": "", "file": "F", "line": 1, "dict": [{entries}]}}"#)).unwrap()
    }

    fn value(key: &str, line: usize, value: &str) -> String {
        format!(r#"{{"keyword": "{key}", "file": "F", "line": {line}, "value": {value}}}"#)
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "camelCase")]
    struct Small {
        youngs_modulus: f64,
        on: Option<bool>,
        model: Option<Kind>,
        pair: Option<(f64, f64)>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "camelCase")]
    enum Kind {
        Hertz,
        Linear,
    }

    #[test]
    fn struct_fields_types_and_the_dimensioned_form() {
        let d = tree(&[value("youngsModulus", 2, r#"[{"dimensions": [1, -1, -2, 0, 0, 0, 0]}, 1e5]"#), value("on", 3, r#"["yes"]"#), value("pair", 4, "[[1, 2]]")].join(","));
        let s: Small = d.deserialize().unwrap();
        assert_eq!(s, Small { youngs_modulus: 1e5, on: Some(true), model: None, pair: Some((1.0, 2.0)) });
    }

    #[test]
    fn unknown_keyword_names_line_scope_the_closest_and_the_allowed() {
        let d = tree(&value("YoungsModulus", 7, "[1]"));
        let m = d.deserialize::<Small>().unwrap_err().to_string();
        assert_eq!(m, "F line 7: unknown keyword 'YoungsModulus' in the top-level dictionary (did you mean 'youngsModulus'?); allowed keywords: youngsModulus, on, model, pair");
    }

    #[test]
    fn bad_values_and_unknown_variants_name_the_entry() {
        let both = |e: &str| tree(&[value("youngsModulus", 2, "[1]"), e.to_string()].join(","));
        let m = both(&value("model", 5, r#"["hertzz"]"#)).deserialize::<Small>().unwrap_err().to_string();
        assert_eq!(m, "F line 5: keyword 'model' has unknown value 'hertzz' (did you mean 'hertz'?); allowed values: hertz, linear");
        let m = both(&value("on", 3, r#"["maybe"]"#)).deserialize::<Small>().unwrap_err().to_string();
        assert!(m.starts_with("F line 3: keyword 'on' has value 'maybe' but expected a switch"), "{m}");
        let m = tree(&value("youngsModulus", 2, r#"["nan"]"#)).deserialize::<Small>().unwrap_err().to_string();
        assert!(m.contains("nan and inf are not allowed"), "{m}");
        let m = tree(&value("on", 2, r#"["yes"]"#)).deserialize::<Small>().unwrap_err().to_string();
        assert_eq!(m, "F: keyword 'youngsModulus' is missing");
    }

    #[test]
    fn integers_and_single_values() {
        let d = tree(&[value("n", 2, "[1e3]"), value("f", 3, "[2.5]"), value("g", 4, r#"[{"dimensions": [0, 1, -2, 0, 0, 0, 0]}, [0, 0, -9.81]]"#)].join(","));
        assert_eq!(d.value::<usize>("n").unwrap(), 1000);
        let m = d.value::<i64>("f").unwrap_err().to_string();
        assert_eq!(m, "F line 3: keyword 'f' has value '2.5' but expected an integer, e.g. f 10;");
        assert_eq!(d.value::<[f64; 3]>("g").unwrap(), [0.0, 0.0, -9.81]);
        assert_eq!(d.value_opt::<f64>("absent").unwrap(), None);
        assert_eq!(d.value::<f64>("absent").unwrap_err().to_string(), "F: keyword 'absent' is missing");
    }

    #[test]
    fn switches_take_openfoams_words() {
        for (w, v) in [("on", true), ("off", false), ("yes", true), ("no", false), ("true", true), ("false", false), ("y", true), ("n", false), ("none", false)] {
            assert_eq!(tree(&value("s", 1, &format!(r#"["{w}"]"#))).value::<bool>("s").unwrap(), v, "{w}");
        }
        assert!(tree(&value("s", 1, "[1]")).value::<bool>("s").is_err());
    }

    #[test]
    fn pattern_keywords_supply_the_fields_they_match() {
        let d = tree(r#"{"keyword": "(youngsModulus|x)", "file": "F", "line": 2, "pattern": true, "value": [3]}"#);
        assert_eq!(d.deserialize::<Small>().unwrap().youngs_modulus, 3.0);
        let d = tree(r#"{"keyword": "z.*", "file": "F", "line": 2, "pattern": true, "value": [3]}"#);
        assert!(d.deserialize::<Small>().unwrap_err().to_string().contains("unknown keyword 'z.*'"));
    }

    #[test]
    fn closest_keyword() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(suggest("normalModl", &["normalModel", "tangentialModel"]), Some("normalModel"));
        assert_eq!(suggest("abc", &["xyz"]), None);
    }
}
