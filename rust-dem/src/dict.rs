//! A small parser for OpenFOAM dictionary files.
//!
//! Reads the syntax of `constant/transportProperties`, `system/controlDict`
//! and `constant/demProperties`: `//` and `/* */` comments, `keyword value;`
//! entries, nested `name { ... }` sub-dictionaries, words, numbers, quoted
//! strings, nested `( ... )` lists, `[0 2 -1 0 0 0 0]` dimension sets and
//! `$keyword` macros. Later duplicate keywords override earlier ones.
//! Directives such as `#include` are refused with an error.
//!
//! # Errors
//!
//! Every error is a [`DictError`] whose message names the file, the line and
//! the dictionary, so that a user can fix the input without reading the code.
//! The typed accessors ([`Dict::scalar`], [`Dict::word`], ...) fail if the
//! keyword is missing, is a sub-dictionary, or has a malformed value; their
//! `_or` variants return the default only when the keyword is absent.
//!
//! # Examples
//!
//! ```ignore
//! use rust_dem::dict::Dict;
//!
//! let text = "gravity (0 -9.81 0);\ncontact { normalModel hertz; }\n";
//! let dict = Dict::parse(text, "constant/demProperties")?;
//! assert_eq!(dict.vector("gravity")?, [0.0, -9.81, 0.0]);
//! let contact = dict.sub_dict("contact")?;
//! assert_eq!(contact.selection("normalModel", &["hertz", "linear"])?, "hertz");
//! # Ok::<(), rust_dem::dict::DictError>(())
//! ```

use std::fmt;
use std::path::Path;

/// One value token of an entry.
#[derive(Debug, Clone, PartialEq)]
pub enum Token {
    /// A bare word such as `hertzMindlin`, `on` or `inlet`.
    Word(String),
    /// A number such as `10`, `1e-3` or `-2.5`.
    Number(f64),
    /// A double-quoted string, without the quotes and with `\"` and `\\` unescaped.
    Str(String),
    /// A parenthesised list such as `(0 -9.81 0)`; lists may nest.
    List(Vec<Token>),
    /// A dimension set such as `[0 2 -1 0 0 0 0]`.
    Dimensions(Vec<f64>),
}

impl fmt::Display for Token {
    /// Writes the token back in dictionary syntax, e.g. `(0 -9.81 0)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Token::Word(w) => f.write_str(w),
            Token::Number(x) => f.write_str(&num(*x)),
            Token::Str(s) => write!(f, "{s:?}"),
            Token::List(items) => write!(f, "({})", join(items, " ")),
            Token::Dimensions(d) => write!(f, "[{}]", d.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")),
        }
    }
}

/// One entry of a [`Dict`].
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// A sub-dictionary `name { ... }`.
    Dict(Dict),
    /// A value entry `keyword tokens... ;`; `line` is the line of the keyword.
    Value {
        /// The tokens between the keyword and the `;`, with macros expanded.
        tokens: Vec<Token>,
        /// The 1-based line number of the keyword.
        line: usize,
    },
}

/// A parsed dictionary: ordered entries, the source file name and the scope.
#[derive(Debug, Clone, PartialEq)]
pub struct Dict {
    entries: Vec<(String, Entry)>,
    source: String,
    scope: String,
    line: usize,
}

/// An error from parsing a dictionary or reading one of its entries.
///
/// The message is meant for the end user and names file, line and dictionary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DictError {
    /// The complete, human-readable message.
    pub message: String,
}

impl fmt::Display for DictError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DictError {}

fn err(message: String) -> DictError {
    DictError { message }
}

fn join<T: fmt::Display>(items: &[T], sep: &str) -> String {
    items.iter().map(ToString::to_string).collect::<Vec<_>>().join(sep)
}

/// Formats `x` compactly for messages: `1e-6` rather than `0.000001`.
fn num(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e15).contains(&x.abs()) { format!("{x:e}") } else { format!("{x}") }
}

fn join_scope(parent: &str, key: &str) -> String {
    if parent.is_empty() { key.to_string() } else { format!("{parent}/{key}") }
}

/// A lexical token; the lexer pairs each one with its line number.
#[derive(Debug, Clone, PartialEq)]
enum Lex {
    Punct(char),
    Word(String),
    Num(f64),
    Str(String),
    Macro(String),
}

impl fmt::Display for Lex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Lex::Punct(c) => write!(f, "{c}"),
            Lex::Word(w) => f.write_str(w),
            Lex::Num(x) => f.write_str(&num(*x)),
            Lex::Str(s) => write!(f, "{s:?}"),
            Lex::Macro(m) => write!(f, "${m}"),
        }
    }
}

const PUNCT: &str = "{}()[];";

fn lex(text: &str, source: &str) -> Result<Vec<(Lex, usize)>, DictError> {
    let chars: Vec<char> = text.chars().collect();
    let (mut i, mut line, mut out) = (0, 1, Vec::new());
    let comment_at = |i: usize| chars[i] == '/' && matches!(chars.get(i + 1), Some('/' | '*'));
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            line += usize::from(c == '\n');
            i += 1;
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let start = line;
            i += 2;
            while !(chars.get(i) == Some(&'*') && chars.get(i + 1) == Some(&'/')) {
                match chars.get(i) {
                    None => return Err(err(format!("{source} line {line}: unexpected end of file, missing '*/' for comment opened at line {start}"))),
                    Some('\n') => line += 1,
                    _ => {}
                }
                i += 1;
            }
            i += 2;
        } else if c == '"' {
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None | Some('\n') => return Err(err(format!("{source} line {line}: unterminated string, missing closing '\"' on the same line"))),
                    Some('"') => break,
                    Some('\\') if matches!(chars.get(i + 1), Some('"' | '\\')) => {
                        s.push(chars[i + 1]);
                        i += 1;
                    }
                    Some(&ch) => s.push(ch),
                }
                i += 1;
            }
            i += 1;
            out.push((Lex::Str(s), line));
        } else if PUNCT.contains(c) {
            out.push((Lex::Punct(c), line));
            i += 1;
        } else {
            let start = i;
            while i < chars.len() && !chars[i].is_whitespace() && !PUNCT.contains(chars[i]) && chars[i] != '"' && !comment_at(i) {
                i += 1;
            }
            let word: String = chars[start..i].iter().collect();
            out.push((classify(word, source, line)?, line));
        }
    }
    Ok(out)
}

/// Turns a run of word characters into a directive error, macro, number or word.
fn classify(word: String, source: &str, line: usize) -> Result<Lex, DictError> {
    if word.starts_with('#') {
        return Err(err(format!("directive {word} is not supported in {source} line {line}")));
    }
    if let Some(name) = word.strip_prefix('$') {
        return Ok(Lex::Macro(name.to_string()));
    }
    let b = word.as_bytes();
    let numeric = b[0].is_ascii_digit() || (b"+-.".contains(&b[0]) && b.get(1).is_some_and(|c| c.is_ascii_digit() || *c == b'.'));
    Ok(match word.parse::<f64>() {
        Ok(x) if numeric => Lex::Num(x),
        _ => Lex::Word(word),
    })
}

/// Looks `name` up in the innermost scope first, then in the enclosing ones.
fn lookup<'a>(scopes: &[&'a Dict], name: &str) -> Option<&'a Entry> {
    scopes.iter().rev().find_map(|d| d.get(name))
}

fn rescope(dict: &mut Dict, scope: String) {
    for (key, entry) in &mut dict.entries {
        if let Entry::Dict(child) = entry {
            rescope(child, join_scope(&scope, key));
        }
    }
    dict.scope = scope;
}

struct Parser<'a> {
    toks: Vec<(Lex, usize)>,
    pos: usize,
    source: &'a str,
    eof_line: usize,
}

impl Parser<'_> {
    fn next(&mut self) -> Option<(Lex, usize)> {
        let tok = self.toks.get(self.pos).cloned();
        self.pos += 1;
        tok
    }

    fn at(&self, line: usize) -> String {
        format!("{} line {line}", self.source)
    }

    /// Parses entries into `dict` up to its `}` (or the end of input at top level).
    fn body(&mut self, dict: &mut Dict, parents: &[&Dict]) -> Result<(), DictError> {
        loop {
            let Some((tok, line)) = self.next() else {
                if parents.is_empty() {
                    return Ok(());
                }
                return Err(err(format!("{}: unexpected end of file, missing '}}' for dictionary '{}' opened at line {}", self.at(self.eof_line), dict.scope, dict.line)));
            };
            let key = match tok {
                Lex::Word(w) => w,
                Lex::Punct(';') => continue,
                // `$name;` in keyword position merges the entries of the
                // dictionary `name` (OpenFOAM's dictionary expansion).
                Lex::Macro(name) => {
                    let mut chain = parents.to_vec();
                    chain.push(dict);
                    match lookup(&chain, &name) {
                        Some(Entry::Dict(found)) => {
                            let entries = found.entries.clone();
                            if self.toks.get(self.pos).is_some_and(|t| t.0 == Lex::Punct(';')) {
                                self.pos += 1;
                            }
                            for (k, mut e) in entries {
                                if let Entry::Dict(child) = &mut e {
                                    rescope(child, join_scope(&dict.scope, &k));
                                }
                                dict.set(k, e);
                            }
                            continue;
                        }
                        _ => return Err(err(format!("{}: ${name} in keyword position must name a dictionary defined earlier", self.at(line)))),
                    }
                }
                Lex::Punct('}') if !parents.is_empty() => return Ok(()),
                Lex::Punct('}') => return Err(err(format!("{}: unmatched '}}', no dictionary is open", self.at(line)))),
                other => return Err(err(format!("{}: expected a keyword, found '{other}'", self.at(line)))),
            };
            let mut chain = parents.to_vec();
            chain.push(dict);
            let entry = if self.toks.get(self.pos).is_some_and(|t| t.0 == Lex::Punct('{')) {
                self.pos += 1;
                let scope = join_scope(&dict.scope, &key);
                let mut child = Dict { entries: Vec::new(), source: dict.source.clone(), scope, line };
                self.body(&mut child, &chain)?;
                Entry::Dict(child)
            } else {
                self.value(&key, line, &chain)?
            };
            dict.set(key, entry);
        }
    }

    /// Parses the tokens of entry `key` up to and including its `;`.
    fn value(&mut self, key: &str, line: usize, scopes: &[&Dict]) -> Result<Entry, DictError> {
        let whole_dict = match (self.toks.get(self.pos), self.toks.get(self.pos + 1)) {
            (Some((Lex::Macro(name), _)), Some((Lex::Punct(';'), _))) => match lookup(scopes, name) {
                Some(Entry::Dict(found)) => Some(found.clone()),
                _ => None,
            },
            _ => None,
        };
        if let Some(mut copy) = whole_dict {
            rescope(&mut copy, join_scope(&scopes[scopes.len() - 1].scope, key));
            copy.line = line;
            self.pos += 2;
            return Ok(Entry::Dict(copy));
        }
        let mut tokens = Vec::new();
        loop {
            match self.next() {
                None => return Err(err(format!("{}: unexpected end of file, missing ';' after entry '{key}' started at line {line}", self.at(self.eof_line)))),
                Some((Lex::Punct(';'), _)) => return Ok(Entry::Value { tokens, line }),
                Some((Lex::Punct(c @ ('{' | '}')), l)) => return Err(err(format!("{}: unexpected '{c}' in entry '{key}' started at line {line} (missing ';'?)", self.at(l)))),
                Some((tok, l)) => self.token(tok, l, scopes, &mut tokens)?,
            }
        }
    }

    /// Converts one lexical token (reading a whole list or dimension set) into `out`.
    fn token(&mut self, tok: Lex, line: usize, scopes: &[&Dict], out: &mut Vec<Token>) -> Result<(), DictError> {
        match tok {
            Lex::Word(w) => out.push(Token::Word(w)),
            Lex::Num(x) => out.push(Token::Number(x)),
            Lex::Str(s) => out.push(Token::Str(s)),
            Lex::Macro(name) => match lookup(scopes, &name) {
                Some(Entry::Value { tokens, .. }) => out.extend(tokens.iter().cloned()),
                Some(Entry::Dict(_)) => return Err(err(format!("{}: macro ${name} names a dictionary, which can only be used as a whole entry, e.g. key ${name};", self.at(line)))),
                None => return Err(err(format!("{}: macro ${name} is undefined (no keyword '{name}' earlier in this or an enclosing dictionary)", self.at(line)))),
            },
            Lex::Punct('(') => {
                let mut items = Vec::new();
                loop {
                    match self.next() {
                        None => return Err(err(format!("{}: unexpected end of file, missing ')' for list opened at line {line}", self.at(self.eof_line)))),
                        Some((Lex::Punct(')'), _)) => break,
                        Some((Lex::Punct(c @ (';' | '{' | '}')), l)) => return Err(err(format!("{}: unexpected '{c}' inside list opened at line {line} (missing ')'?)", self.at(l)))),
                        Some((t, l)) => self.token(t, l, scopes, &mut items)?,
                    }
                }
                out.push(Token::List(items));
            }
            Lex::Punct('[') => {
                let mut dims = Vec::new();
                loop {
                    match self.next() {
                        None => return Err(err(format!("{}: unexpected end of file, missing ']' for dimension set opened at line {line}", self.at(self.eof_line)))),
                        Some((Lex::Punct(']'), _)) => break,
                        Some((Lex::Num(x), _)) => dims.push(x),
                        Some((t, l)) => return Err(err(format!("{}: dimension set opened at line {line} may only contain numbers, found '{t}' (e.g. [0 2 -1 0 0 0 0])", self.at(l)))),
                    }
                }
                out.push(Token::Dimensions(dims));
            }
            Lex::Punct(c) => return Err(err(format!("{}: unmatched '{c}'", self.at(line)))),
        }
        Ok(())
    }
}

/// Whether `t` is or contains `nan`/`inf`, as a number or a word.
fn non_finite(t: &Token) -> bool {
    match t {
        Token::Number(x) => !x.is_finite(),
        Token::Word(w) => matches!(w.to_lowercase().trim_start_matches(['-', '+']), "nan" | "inf" | "infinity"),
        Token::List(items) => items.iter().any(non_finite),
        _ => false,
    }
}

fn finite(t: &Token) -> Option<f64> {
    match t {
        Token::Number(x) if x.is_finite() => Some(*x),
        _ => None,
    }
}

/// Skips a leading `[dims]` or `name [dims]` (old dimensioned form).
fn strip_dims(t: &[Token]) -> &[Token] {
    match t {
        [Token::Word(_), Token::Dimensions(_), rest @ ..] | [Token::Dimensions(_), rest @ ..] => rest,
        _ => t,
    }
}

fn single_word(t: &[Token]) -> Option<String> {
    match t {
        [Token::Word(w)] => Some(w.clone()),
        _ => None,
    }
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

fn did_you_mean(word: &str, candidates: &[&str]) -> String {
    suggest(word, candidates).map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default()
}

impl Dict {
    /// Parses dictionary `text`; `source` is the file name used in error messages.
    ///
    /// # Errors
    ///
    /// Returns an error naming `source` and the line for unterminated
    /// dictionaries, lists, strings and comments, a missing `;`, unmatched
    /// brackets, undefined `$macros` and unsupported `#directives`.
    pub fn parse(text: &str, source: &str) -> Result<Dict, DictError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let toks = lex(text, source)?;
        let eof_line = text.lines().count().max(1);
        let mut parser = Parser { toks, pos: 0, source, eof_line };
        let mut dict = Dict { entries: Vec::new(), source: source.to_string(), scope: String::new(), line: 1 };
        parser.body(&mut dict, &[])?;
        Ok(dict)
    }

    /// Reads and parses the dictionary file at `path`.
    ///
    /// # Errors
    ///
    /// Returns an error naming `path` if the file cannot be read, or any error of [`Dict::parse`].
    pub fn read_file(path: &Path) -> Result<Dict, DictError> {
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read dictionary file {}: {e}", path.display())))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The file name given to [`Dict::parse`] or [`Dict::read_file`].
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The path of this dictionary inside its file, e.g. `"contact"` or
    /// `"contact/wall"`; `""` for the top level.
    pub fn scope(&self) -> &str {
        &self.scope
    }

    /// The keywords of this dictionary, in the order of first appearance.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(k, _)| k.as_str())
    }

    /// Returns `true` if this dictionary has an entry `key`.
    pub fn contains(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    /// The entry `key`, if present.
    pub fn get(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, e)| e)
    }

    /// The sub-dictionary `key`.
    pub fn sub_dict(&self, key: &str) -> Result<&Dict, DictError> {
        match self.get(key) {
            Some(Entry::Dict(d)) => Ok(d),
            None => Err(self.missing(key, "a sub-dictionary", "{ ... }")),
            Some(Entry::Value { tokens, line }) => Err(self.bad(key, *line, tokens, "a sub-dictionary", "{ ... }")),
        }
    }

    /// The sub-dictionary `key`, or `None` if it is missing or is a value entry.
    pub fn sub_dict_opt(&self, key: &str) -> Option<&Dict> {
        match self.get(key) {
            Some(Entry::Dict(d)) => Some(d),
            _ => None,
        }
    }

    /// The finite number `key`, skipping a leading dimension set (`nu [0 2 -1 0 0 0 0] 1e-06;`).
    pub fn scalar(&self, key: &str) -> Result<f64, DictError> {
        self.convert(key, None, "a scalar", "1e5;", scalar_of)
    }

    /// Like [`Dict::scalar`], but returns `default` if `key` is absent.
    pub fn scalar_or(&self, key: &str, default: f64) -> Result<f64, DictError> {
        self.convert(key, Some(default), "a scalar", "1e5;", scalar_of)
    }

    /// The integer `key`; integer-valued numbers such as `1e3` are accepted.
    pub fn label(&self, key: &str) -> Result<i64, DictError> {
        self.convert(key, None, "an integer", "10;", label_of)
    }

    /// Like [`Dict::label`], but returns `default` if `key` is absent.
    pub fn label_or(&self, key: &str, default: i64) -> Result<i64, DictError> {
        self.convert(key, Some(default), "an integer", "10;", label_of)
    }

    /// The single word `key`, e.g. `hertzMindlin`.
    pub fn word(&self, key: &str) -> Result<String, DictError> {
        self.convert(key, None, "a word", "name;", single_word)
    }

    /// Like [`Dict::word`], but returns `default` if `key` is absent.
    pub fn word_or(&self, key: &str, default: &str) -> Result<String, DictError> {
        self.convert(key, Some(default.to_string()), "a word", "name;", single_word)
    }

    /// The switch `key`: `on`, `yes`, `true`, `y` are `true`; `off`, `no`, `false`, `n`, `none` are `false`.
    pub fn switch(&self, key: &str) -> Result<bool, DictError> {
        self.convert(key, None, SWITCH, "on;", switch_of)
    }

    /// Like [`Dict::switch`], but returns `default` if `key` is absent.
    pub fn switch_or(&self, key: &str, default: bool) -> Result<bool, DictError> {
        self.convert(key, Some(default), SWITCH, "on;", switch_of)
    }

    /// The vector `key`, written `(x y z)`; a leading dimension set is skipped.
    pub fn vector(&self, key: &str) -> Result<[f64; 3], DictError> {
        self.convert(key, None, "a vector", "(0 0 0);", vector_of)
    }

    /// Like [`Dict::vector`], but returns `default` if `key` is absent.
    pub fn vector_or(&self, key: &str, default: [f64; 3]) -> Result<[f64; 3], DictError> {
        self.convert(key, Some(default), "a vector", "(0 0 0);", vector_of)
    }

    /// The list of words `key`, written `(a b c)`.
    pub fn words(&self, key: &str) -> Result<Vec<String>, DictError> {
        self.convert(key, None, "a list of words", "(inlet outlet);", |t| match t {
            [Token::List(items)] => items.iter().map(|i| single_word(std::slice::from_ref(i))).collect(),
            _ => None,
        })
    }

    /// The table `key`, written `((x0 y0) (x1 y1) ...)`.
    pub fn scalar_pairs(&self, key: &str) -> Result<Vec<(f64, f64)>, DictError> {
        self.convert(key, None, "a list of (x y) pairs", "((0 1) (10 2));", |t| match t {
            [Token::List(items)] => items
                .iter()
                .map(|p| match p {
                    Token::List(xy) if xy.len() == 2 => Some((finite(&xy[0])?, finite(&xy[1])?)),
                    _ => None,
                })
                .collect(),
            _ => None,
        })
    }

    /// The raw tokens of value entry `key`.
    pub fn tokens(&self, key: &str) -> Result<&[Token], DictError> {
        let found = self.find_value(key, "a value", "...;")?;
        found.map(|(t, _)| t).ok_or_else(|| self.missing(key, "a value", "...;"))
    }

    /// Select one of `allowed` by keyword: an unknown word gives an error listing the allowed values.
    pub fn selection(&self, key: &str, allowed: &[&str]) -> Result<String, DictError> {
        self.select(key, allowed, None)
    }

    /// Like [`Dict::selection`], but returns `default` if `key` is absent.
    pub fn selection_or(&self, key: &str, allowed: &[&str], default: &str) -> Result<String, DictError> {
        self.select(key, allowed, Some(default))
    }

    /// Refuse keywords not in `allowed` (catches misspellings); message names file, scope, the bad keyword,
    /// the closest allowed keyword if one is within edit distance 2-3, and the full allowed list.
    ///
    /// The `FoamFile` header is always accepted at the top level.
    pub fn check_keys(&self, allowed: &[&str]) -> Result<(), DictError> {
        for (key, entry) in &self.entries {
            if allowed.contains(&key.as_str()) || (self.scope.is_empty() && key == "FoamFile") {
                continue;
            }
            let line = match entry {
                Entry::Dict(d) => d.line,
                Entry::Value { line, .. } => *line,
            };
            let scope = if self.scope.is_empty() { "the top-level dictionary".to_string() } else { format!("dictionary '{}'", self.scope) };
            return Err(err(format!(
                "{} line {line}: unknown keyword '{key}' in {scope}{}; allowed keywords: {}",
                self.source,
                did_you_mean(key, allowed),
                allowed.join(", ")
            )));
        }
        Ok(())
    }

    fn set(&mut self, key: String, entry: Entry) {
        match self.entries.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = entry,
            None => self.entries.push((key, entry)),
        }
    }

    /// The location prefix of messages: `FILE[ line N][, dictionary 'scope']`.
    fn place(&self, line: Option<usize>) -> String {
        let line = line.map(|l| format!(" line {l}")).unwrap_or_default();
        let scope = if self.scope.is_empty() { String::new() } else { format!(", dictionary '{}'", self.scope) };
        format!("{}{line}{scope}", self.source)
    }

    fn missing(&self, key: &str, what: &str, example: &str) -> DictError {
        err(format!("{}: keyword '{key}' is missing (expected {what}, e.g. {key} {example})", self.place(None)))
    }

    fn bad(&self, key: &str, line: usize, tokens: &[Token], what: &str, example: &str) -> DictError {
        let found = if tokens.is_empty() { "no value".to_string() } else { format!("value '{}'", join(tokens, " ")) };
        let note = if tokens.iter().any(non_finite) { " (nan and inf are not allowed)" } else { "" };
        err(format!("{}: keyword '{key}' has {found} but expected {what}{note}, e.g. {key} {example}", self.place(Some(line))))
    }

    fn find_value(&self, key: &str, what: &str, example: &str) -> Result<Option<(&[Token], usize)>, DictError> {
        match self.get(key) {
            None => Ok(None),
            Some(Entry::Value { tokens, line }) => Ok(Some((tokens, *line))),
            Some(Entry::Dict(d)) => Err(err(format!("{}: keyword '{key}' is a sub-dictionary but expected {what}, e.g. {key} {example}", self.place(Some(d.line))))),
        }
    }

    fn convert<T>(&self, key: &str, default: Option<T>, what: &str, example: &str, conv: impl FnOnce(&[Token]) -> Option<T>) -> Result<T, DictError> {
        match (self.find_value(key, what, example)?, default) {
            (Some((tokens, line)), _) => conv(tokens).ok_or_else(|| self.bad(key, line, tokens, what, example)),
            (None, Some(default)) => Ok(default),
            (None, None) => Err(self.missing(key, what, example)),
        }
    }

    fn select(&self, key: &str, allowed: &[&str], default: Option<&str>) -> Result<String, DictError> {
        let list = allowed.join(", ");
        let example = format!("{};", allowed.first().copied().unwrap_or("name"));
        let value = self.convert(key, default.map(String::from), &format!("one of: {list}"), &example, single_word)?;
        if allowed.contains(&value.as_str()) {
            return Ok(value);
        }
        let line = match self.get(key) {
            Some(Entry::Value { line, .. }) => Some(*line),
            _ => None,
        };
        let hint = did_you_mean(&value, allowed);
        Err(err(format!("{}: keyword '{key}' has unknown value '{value}'{hint}; allowed values: {list}", self.place(line))))
    }
}

fn scalar_of(t: &[Token]) -> Option<f64> {
    match strip_dims(t) {
        [x] => finite(x),
        _ => None,
    }
}

fn label_of(t: &[Token]) -> Option<i64> {
    match t {
        [Token::Number(x)] if x.fract() == 0.0 && x.abs() < 9.0e15 => Some(*x as i64),
        _ => None,
    }
}

fn switch_of(t: &[Token]) -> Option<bool> {
    match single_word(t)?.as_str() {
        "on" | "yes" | "true" | "y" => Some(true),
        "off" | "no" | "false" | "n" | "none" => Some(false),
        _ => None,
    }
}

fn vector_of(t: &[Token]) -> Option<[f64; 3]> {
    match strip_dims(t) {
        [Token::List(v)] if v.len() == 3 => Some([finite(&v[0])?, finite(&v[1])?, finite(&v[2])?]),
        _ => None,
    }
}

const SWITCH: &str = "a switch (on/off, yes/no, true/false)";

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "constant/demProperties";

    const DEM: &str = r#"/*--------------------------------*- C++ -*----------------------------------*\
  =========                 |
  \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      demProperties;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

gravity     (0 -9.81 0);   // trailing comment; with { braces }
patches     (inlet outlet);
table       ((0 -1.1) (100 -0.6));
nested      (1 (2 (3 "s")) word);
nu          [0 2 -1 0 0 0 0] 1e-06;
nuOld       nu [0 2 -1 0 0 0 0] 2.5e-3;
/* block comment
   spanning lines; } */
nParticles  1000;
dt          -2.5;
name        "my case";
contact
{
    normalModel   hertzz;
    youngsModulus 1e5;
    wall { friction 0.3; }
}
dt          0.1;
"#;

    fn dem() -> Dict {
        Dict::parse(DEM, FILE).unwrap()
    }

    fn parse_err(text: &str) -> String {
        Dict::parse(text, FILE).unwrap_err().message
    }

    #[test]
    fn header_comments_and_nesting() {
        let d = dem();
        assert_eq!(d.source(), FILE);
        assert_eq!(d.scope(), "");
        assert_eq!(d.sub_dict("FoamFile").unwrap().word("format").unwrap(), "ascii");
        assert_eq!(d.sub_dict("FoamFile").unwrap().scalar("version").unwrap(), 2.0);
        let keys: Vec<_> = d.keys().collect();
        assert_eq!(keys, ["FoamFile", "gravity", "patches", "table", "nested", "nu", "nuOld", "nParticles", "dt", "name", "contact"]);
        let wall = d.sub_dict("contact").unwrap().sub_dict("wall").unwrap();
        assert_eq!(wall.scope(), "contact/wall");
        assert_eq!(wall.source(), FILE);
        assert_eq!(wall.scalar("friction").unwrap(), 0.3);
        assert!(d.contains("contact") && !d.contains("wall"));
        assert!(d.sub_dict_opt("gravity").is_none() && d.sub_dict_opt("contact").is_some());
    }

    #[test]
    fn lists_numbers_and_strings() {
        let d = dem();
        assert_eq!(d.vector("gravity").unwrap(), [0.0, -9.81, 0.0]);
        assert_eq!(d.words("patches").unwrap(), ["inlet", "outlet"]);
        assert_eq!(d.scalar_pairs("table").unwrap(), [(0.0, -1.1), (100.0, -0.6)]);
        let inner = Token::List(vec![Token::Number(2.0), Token::List(vec![Token::Number(3.0), Token::Str("s".into())])]);
        assert_eq!(d.tokens("nested").unwrap(), [Token::List(vec![Token::Number(1.0), inner, Token::Word("word".into())])]);
        assert_eq!(d.tokens("name").unwrap(), [Token::Str("my case".into())]);
        assert_eq!(d.label("nParticles").unwrap(), 1000);
        let t = Dict::parse(r#"s "a \"q\" \\ b"; w a.b:c-d_1; n .5; m -.5e1;"#, FILE).unwrap();
        assert_eq!(t.tokens("s").unwrap(), [Token::Str(r#"a "q" \ b"#.into())]);
        assert_eq!(t.word("w").unwrap(), "a.b:c-d_1");
        assert_eq!((t.scalar("n").unwrap(), t.scalar("m").unwrap()), (0.5, -5.0));
        assert_eq!(d.tokens("nu").unwrap()[0].to_string(), "[0 2 -1 0 0 0 0]");
        assert_eq!(d.tokens("nested").unwrap()[0].to_string(), r#"(1 (2 (3 "s")) word)"#);
        assert_eq!(d.tokens("nu").unwrap()[1].to_string(), "1e-6");
        assert!(Dict::parse("\u{feff}a 1e300 2;", FILE).unwrap().scalar("a").unwrap_err().message.contains("value '1e300 2'"));
    }

    #[test]
    fn dimensioned_scalar_and_override() {
        let d = dem();
        assert_eq!(d.scalar("nu").unwrap(), 1e-6);
        assert_eq!(d.scalar("nuOld").unwrap(), 2.5e-3);
        assert!(matches!(d.tokens("nu").unwrap()[0], Token::Dimensions(ref v) if v.len() == 7));
        assert_eq!(d.scalar("dt").unwrap(), 0.1);
        assert_eq!(d.keys().filter(|k| *k == "dt").count(), 1);
        let e = Dict::parse("a 1;\nb { x 1; }\nb 2;\n", FILE).unwrap();
        assert_eq!(e.scalar("b").unwrap(), 2.0);
    }

    #[test]
    fn scalar_errors() {
        let d = dem();
        let c = d.sub_dict("contact").unwrap();
        let m = c.scalar("poisson").unwrap_err().message;
        assert_eq!(m, "constant/demProperties, dictionary 'contact': keyword 'poisson' is missing (expected a scalar, e.g. poisson 1e5;)");
        let m = d.scalar("patches").unwrap_err().message;
        assert!(m.starts_with("constant/demProperties line 15: keyword 'patches' has value '(inlet outlet)'"), "{m}");
        let m = d.scalar("contact").unwrap_err().message;
        assert!(m.contains("line 25") && m.contains("'contact' is a sub-dictionary"), "{m}");
        let e = Dict::parse("a 1e999;\nb nan;\nc inf;\nd;\n", FILE).unwrap();
        for k in ["a", "b", "c"] {
            let m = e.scalar(k).unwrap_err().message;
            assert!(m.contains("nan and inf are not allowed") && m.contains(&format!("'{k}'")), "{m}");
        }
        assert!(e.scalar("d").unwrap_err().message.contains("keyword 'd' has no value"));
        assert_eq!(d.scalar_or("absent", 4.0).unwrap(), 4.0);
        assert_eq!(d.scalar_or("dt", 4.0).unwrap(), 0.1);
        assert!(d.scalar_or("patches", 4.0).is_err());
    }

    #[test]
    fn label_word_switch() {
        let d = Dict::parse("n 10;\nk 1e3;\nf 2.5;\nw hertz;\nl (a);\ns1 on;\ns2 maybe;\n", FILE).unwrap();
        assert_eq!((d.label("n").unwrap(), d.label("k").unwrap()), (10, 1000));
        let m = d.label("f").unwrap_err().message;
        assert!(m.contains("line 3") && m.contains("'f' has value '2.5' but expected an integer"), "{m}");
        assert_eq!((d.label_or("x", 7).unwrap(), d.label_or("n", 7).unwrap()), (7, 10));
        assert!(d.label_or("f", 7).is_err());
        assert_eq!(d.word("w").unwrap(), "hertz");
        assert!(d.word("l").unwrap_err().message.contains("expected a word, e.g. l name;"));
        assert_eq!((d.word_or("x", "dflt").unwrap(), d.word_or("w", "dflt").unwrap()), ("dflt".into(), "hertz".into()));
        assert!(d.word_or("n", "dflt").is_err());
        for (w, v) in [("on", true), ("off", false), ("yes", true), ("no", false), ("true", true), ("false", false), ("y", true), ("n", false), ("none", false)] {
            assert_eq!(Dict::parse(&format!("s {w};"), FILE).unwrap().switch("s").unwrap(), v, "{w}");
        }
        let m = d.switch("s2").unwrap_err().message;
        assert!(m.contains("line 7") && m.contains("'maybe'") && m.contains("on/off, yes/no, true/false"), "{m}");
        assert!(d.switch("x").unwrap_err().message.contains("keyword 'x' is missing"));
        assert_eq!((d.switch_or("x", true).unwrap(), d.switch_or("s1", false).unwrap()), (true, true));
        assert!(d.switch_or("s2", true).is_err());
    }

    #[test]
    fn vector_words_pairs_tokens_errors() {
        let d = Dict::parse("v2 (1 2);\nvn (1 nan 0);\nw (a 1);\np ((0 1) (2));\ng [0 1 -2 0 0 0 0] (0 0 -9.81);\n", FILE).unwrap();
        let m = d.vector("v2").unwrap_err().message;
        assert!(m.contains("line 1") && m.contains("expected a vector, e.g. v2 (0 0 0);"), "{m}");
        assert!(d.vector("vn").unwrap_err().message.contains("nan and inf are not allowed"));
        assert_eq!(d.vector("g").unwrap(), [0.0, 0.0, -9.81]);
        assert_eq!(d.vector_or("x", [1.0; 3]).unwrap(), [1.0; 3]);
        assert!(d.vector_or("v2", [1.0; 3]).is_err());
        assert!(d.words("w").unwrap_err().message.contains("'w' has value '(a 1)' but expected a list of words"));
        assert!(d.scalar_pairs("p").unwrap_err().message.contains("line 4"));
        assert!(d.tokens("x").unwrap_err().message.contains("keyword 'x' is missing"));
        let m = d.sub_dict("x").unwrap_err().message;
        assert!(m.contains("expected a sub-dictionary, e.g. x { ... }"), "{m}");
        assert!(d.sub_dict("w").unwrap_err().message.contains("line 3"));
    }

    #[test]
    fn selection() {
        let d = dem();
        let c = d.sub_dict("contact").unwrap();
        let m = c.selection("normalModel", &["hertz", "linear"]).unwrap_err().message;
        assert_eq!(m, "constant/demProperties line 27, dictionary 'contact': keyword 'normalModel' has unknown value 'hertzz' (did you mean 'hertz'?); allowed values: hertz, linear");
        let w = c.sub_dict("wall").unwrap();
        assert!(w.selection("model", &["a", "b"]).unwrap_err().message.contains("dictionary 'contact/wall': keyword 'model' is missing (expected one of: a, b, e.g. model a;)"));
        assert_eq!(c.selection("normalModel", &["linear", "hertzz"]).unwrap(), "hertzz");
        assert_eq!(c.selection_or("tangential", &["mindlin", "none"], "none").unwrap(), "none");
        assert!(c.selection_or("normalModel", &["x"], "x").is_err());
    }

    #[test]
    fn check_keys() {
        let d = Dict::parse("FoamFile { version 2.0; }\ngravity (0 0 0);\n\ngravty (0 0 0);\n", FILE).unwrap();
        let allowed = ["gravity", "particles", "contact"];
        let m = d.check_keys(&allowed).unwrap_err().message;
        assert_eq!(m, "constant/demProperties line 4: unknown keyword 'gravty' in the top-level dictionary (did you mean 'gravity'?); allowed keywords: gravity, particles, contact");
        assert!(d.check_keys(&["gravity", "gravty"]).is_ok());
        let c = dem();
        let c = c.sub_dict("contact").unwrap();
        let m = c.check_keys(&["youngsModulus", "normalModel"]).unwrap_err().message;
        assert!(m.contains("line 29: unknown keyword 'wall' in dictionary 'contact'; allowed"), "{m}");
        assert!(!m.contains("did you mean"));
        let e = Dict::parse("YoungsModulus 1;", FILE).unwrap();
        assert!(e.check_keys(&["youngsModulus"]).unwrap_err().message.contains("did you mean 'youngsModulus'?"));
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(suggest("normalModl", &["normalModel", "tangentialModel"]), Some("normalModel"));
        assert_eq!(suggest("abc", &["xyz"]), None);
    }

    #[test]
    fn unterminated_and_malformed_input() {
        let m = parse_err("a 1;\ncontact\n{\n  x 1;\n  y { z 2; }\n\n");
        assert_eq!(m, "constant/demProperties line 6: unexpected end of file, missing '}' for dictionary 'contact' opened at line 2");
        let m = parse_err("a (1 2\n (3 4)\n");
        assert_eq!(m, "constant/demProperties line 2: unexpected end of file, missing ')' for list opened at line 1");
        assert!(parse_err("a 1;\nb \"abc;\nc 2;\n").contains("line 2: unterminated string"));
        let m = parse_err("a 1;\n/* open\n\n");
        assert!(m.contains("missing '*/' for comment opened at line 2"), "{m}");
        let m = parse_err("d {\n  a 1\n}\n");
        assert_eq!(m, "constant/demProperties line 3: unexpected '}' in entry 'a' started at line 2 (missing ';'?)");
        assert!(parse_err("a 1;\nb 2").contains("line 2: unexpected end of file, missing ';' after entry 'b'"));
        assert!(parse_err("a 1;\n}\n").contains("line 2: unmatched '}'"));
        assert!(parse_err("a 1);\n").contains("line 1: unmatched ')'"));
        assert!(parse_err("a (1; 2);").contains("unexpected ';' inside list opened at line 1"));
        assert!(parse_err("(1 2);").contains("expected a keyword, found '('"));
        assert!(parse_err("nu [0 m 1] 1;").contains("dimension set opened at line 1 may only contain numbers, found 'm'"));
        assert!(parse_err("nu [0 2").contains("missing ']'"));
        let m = parse_err("a 1;\n#include \"other\"\n");
        assert_eq!(m, "directive #include is not supported in constant/demProperties line 2");
    }

    #[test]
    fn macros() {
        let text = "rho 2500;\ng (0 -9.81 0);\nsub { r $rho; v (1 $rho 3); inner { x $r; } }\ncopy $sub;\n";
        let d = Dict::parse(text, FILE).unwrap();
        let sub = d.sub_dict("sub").unwrap();
        assert_eq!(sub.scalar("r").unwrap(), 2500.0);
        assert_eq!(sub.vector("v").unwrap(), [1.0, 2500.0, 3.0]);
        assert_eq!(sub.sub_dict("inner").unwrap().scalar("x").unwrap(), 2500.0);
        let inner = d.sub_dict("copy").unwrap().sub_dict("inner").unwrap();
        assert_eq!((inner.scope(), inner.scalar("x").unwrap()), ("copy/inner", 2500.0));
        assert!(parse_err("a 1;\nb $c;\n").contains("line 2: macro $c is undefined"));
        assert!(parse_err("a $b;\nb 1;\n").contains("macro $b is undefined"));
        assert!(parse_err("s { x 1; }\nv (1 $s);\n").contains("macro $s names a dictionary"));
    }

    #[test]
    fn read_file_and_error_trait() {
        let missing = Path::new("/nonexistent/constant/demProperties");
        let e = Dict::read_file(missing).unwrap_err();
        assert!(e.message.starts_with("cannot read dictionary file /nonexistent/constant/demProperties"), "{e}");
        let path = std::env::temp_dir().join(format!("dict_rs_test_{}", std::process::id()));
        std::fs::write(&path, "x 1;\ny (;\n").unwrap();
        let e: Box<dyn std::error::Error> = Box::new(Dict::read_file(&path).unwrap_err());
        assert!(e.to_string().contains(&format!("{} line 2", path.display())), "{e}");
        std::fs::write(&path, "x 1;\n").unwrap();
        assert_eq!(Dict::read_file(&path).unwrap().label("x").unwrap(), 1);
        std::fs::remove_file(&path).unwrap();
    }
}
