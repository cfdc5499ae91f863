//! A small reader of STEP physical files (ISO 10303-21, "Part 21"), the text
//! encoding of IFC: the header's `FILE_SCHEMA` and every data instance
//! `#id = ENTITY(args);` with its arguments as [`Value`]s (strings with `''`
//! escapes and `\X2\…\X0\` / `\X\hh` encodings, enumerations `.X.`, `$`, `*`,
//! integers, reals, references, lists, typed values such as
//! `IFCLENGTHMEASURE(1.)`, binaries). Complex (multi-leaf) instances
//! `#id = (A(…) B(…));` are kept with their leaves, unparsed further.
//!
//! Why hand-written: no Rust crate on crates.io reads IFC 4.3 alignments
//! (checked December 2026): `ifc_rs` 0.1.0-alpha.9 models IFC 4 buildings,
//! `ruststep` 0.4 generates readers from EXPRESS schemas but ships no IFC 4.3
//! one, `iso-10303` 0.5 is an unmaintained generator, and `ifc-lite-core`
//! (MPL-2.0) is a viewer's tokenizer whose copyleft licence would enter this
//! MIT/Apache crate for a few hundred lines of parsing. The subset needed here
//! is small and tested below.
//! This module knows nothing of IFC; `io::ifc` interprets the entities.

use crate::{Error, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One argument of an entity instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `$`: unset.
    Null,
    /// `*`: derived.
    Derived,
    /// An integer.
    Integer(i64),
    /// A real number.
    Real(f64),
    /// A decoded string.
    String(String),
    /// An enumeration or boolean, without the dots (`LINE`, `T`).
    Enum(String),
    /// A reference `#id`.
    Ref(u64),
    /// A list `( … )`.
    List(Vec<Value>),
    /// A typed value `NAME(value)`, name upper-case.
    Typed(String, Box<Value>),
    /// A binary `"…"` (hex digits, as written).
    Binary(String),
}

impl Value {
    /// The number of an integer or real, also inside a typed value.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Integer(i) => Some(*i as f64),
            Value::Real(r) => Some(*r),
            Value::Typed(_, v) => v.as_f64(),
            _ => None,
        }
    }

    /// The reference, if this is one.
    pub fn as_ref_id(&self) -> Option<u64> {
        match self {
            Value::Ref(id) => Some(*id),
            _ => None,
        }
    }

    /// The string or enumeration text, also inside a typed value.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) | Value::Enum(s) => Some(s),
            Value::Typed(_, v) => v.as_str(),
            _ => None,
        }
    }

    /// The elements of a list (empty for anything else).
    pub fn as_list(&self) -> &[Value] {
        match self {
            Value::List(v) => v,
            _ => &[],
        }
    }
}

/// One data instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// The instance id (`#id`).
    pub id: u64,
    /// The entity name, upper-case (`IFCALIGNMENT`); for a complex instance
    /// the leaves' names joined by `+`.
    pub entity: String,
    /// The arguments (for a complex instance, one [`Value::Typed`] per leaf).
    pub args: Vec<Value>,
    /// 1-based line where the instance starts.
    pub line: u64,
}

impl Instance {
    /// Argument `i` (0-based), `Null` when absent.
    pub fn arg(&self, i: usize) -> &Value {
        self.args.get(i).unwrap_or(&Value::Null)
    }
}

/// A parsed STEP file.
#[derive(Debug, Clone)]
pub struct StepFile {
    /// The file, for messages.
    pub path: PathBuf,
    /// The schema identifiers of `FILE_SCHEMA`, upper-case.
    pub schemas: Vec<String>,
    instances: Vec<Instance>,
    index: HashMap<u64, usize>,
}

impl StepFile {
    /// The instance `#id`.
    pub fn get(&self, id: u64) -> Option<&Instance> {
        self.index.get(&id).map(|&i| &self.instances[i])
    }

    /// All instances, in file order.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The instances of entity `name` (upper-case), in file order.
    pub fn of_type<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Instance> + 'a {
        self.instances.iter().filter(move |e| e.entity == name)
    }

    /// Follows the reference in argument `i` of `inst`.
    ///
    /// # Errors
    /// The argument is not a reference or names a missing instance; the
    /// message names `#id`, the argument and `what` it should be.
    pub fn follow(&self, inst: &Instance, i: usize, what: &str) -> Result<&Instance> {
        let id = inst
            .arg(i)
            .as_ref_id()
            .ok_or_else(|| self.error(inst, format!("argument {} ({what}) is not a reference", i + 1)))?;
        self.get(id).ok_or_else(|| self.error(inst, format!("argument {} ({what}) refers to #{id}, which does not exist", i + 1)))
    }

    /// An error naming `inst` (`#id=ENTITY`, line) in this file.
    pub fn error(&self, inst: &Instance, message: impl std::fmt::Display) -> Error {
        Error::parse(&self.path, Some(inst.line), format!("#{}={}: {message}", inst.id, inst.entity))
    }
}

/// Reads and parses `path`.
///
/// # Errors
/// The file cannot be read or is not valid Part 21 (the message names the line).
pub fn read_step(path: &Path) -> Result<StepFile> {
    parse_step(&super::read_text(path)?, path)
}

/// Parses Part 21 `text`; `path` labels errors.
///
/// # Errors
/// As [`read_step`].
pub fn parse_step(text: &str, path: &Path) -> Result<StepFile> {
    let mut p = Parser { s: text.as_bytes(), pos: 0, line: 1, path };
    p.skip_ws()?;
    if !p.eat_keyword("ISO-10303-21") {
        return Err(p.err("not a STEP file: it must start with `ISO-10303-21;`"));
    }
    p.expect(b';')?;
    p.skip_ws()?;
    if !p.eat_keyword("HEADER") {
        return Err(p.err("expected `HEADER;`"));
    }
    p.expect(b';')?;
    let mut schemas = Vec::new();
    loop {
        p.skip_ws()?;
        if p.eat_keyword("ENDSEC") {
            p.expect(b';')?;
            break;
        }
        let name = p.keyword()?;
        let args = p.arguments()?;
        p.expect(b';')?;
        if name == "FILE_SCHEMA" {
            schemas = args
                .iter()
                .flat_map(|a| a.as_list().iter().filter_map(|s| s.as_str().map(str::to_ascii_uppercase)))
                .collect();
        }
    }
    p.skip_ws()?;
    if !p.eat_keyword("DATA") {
        return Err(p.err("expected `DATA;`"));
    }
    p.skip_ws()?;
    if p.peek() == Some(b'(') {
        p.arguments()?;
    }
    p.expect(b';')?;
    let mut instances = Vec::new();
    let mut index = HashMap::new();
    loop {
        p.skip_ws()?;
        if p.eat_keyword("ENDSEC") {
            p.expect(b';')?;
            break;
        }
        let line = p.line;
        p.expect(b'#')?;
        let id = p.digits()?;
        p.skip_ws()?;
        p.expect(b'=')?;
        p.skip_ws()?;
        let (entity, args) = if p.peek() == Some(b'(') {
            // Complex instance: a list of leaves `NAME(args)`.
            p.pos += 1;
            let mut leaves = Vec::new();
            let mut names = Vec::new();
            loop {
                p.skip_ws()?;
                if p.peek() == Some(b')') {
                    p.pos += 1;
                    break;
                }
                let name = p.keyword()?;
                let args = p.arguments()?;
                names.push(name.clone());
                leaves.push(Value::Typed(name, Box::new(Value::List(args))));
            }
            (names.join("+"), leaves)
        } else {
            let name = p.keyword()?;
            (name, p.arguments()?)
        };
        p.skip_ws()?;
        p.expect(b';')?;
        if index.insert(id, instances.len()).is_some() {
            return Err(Error::parse(path, Some(line), format!("instance #{id} is defined twice")));
        }
        instances.push(Instance { id, entity, args, line });
    }
    Ok(StepFile { path: path.to_path_buf(), schemas, instances, index })
}

struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    line: u64,
    path: &'a Path,
}

impl Parser<'_> {
    fn err(&self, message: impl Into<String>) -> Error {
        Error::parse(self.path, Some(self.line), message)
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    /// Skips white space and `/* … */` comments, counting lines.
    fn skip_ws(&mut self) -> Result<()> {
        while let Some(c) = self.peek() {
            if c == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if c.is_ascii_whitespace() {
                self.pos += 1;
            } else if c == b'/' && self.s.get(self.pos + 1) == Some(&b'*') {
                let start = self.line;
                self.pos += 2;
                loop {
                    match self.peek() {
                        None => return Err(Error::parse(self.path, Some(start), "unterminated comment")),
                        Some(b'*') if self.s.get(self.pos + 1) == Some(&b'/') => {
                            self.pos += 2;
                            break;
                        }
                        Some(c) => {
                            if c == b'\n' {
                                self.line += 1;
                            }
                            self.pos += 1;
                        }
                    }
                }
            } else {
                break;
            }
        }
        Ok(())
    }

    fn expect(&mut self, c: u8) -> Result<()> {
        self.skip_ws()?;
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            let found = self.peek().map(|b| format!("`{}`", b as char)).unwrap_or_else(|| "end of file".into());
            Err(self.err(format!("expected `{}`, found {found}", c as char)))
        }
    }

    fn eat_keyword(&mut self, word: &str) -> bool {
        let end = self.pos + word.len();
        if self.s.get(self.pos..end).is_some_and(|w| w.eq_ignore_ascii_case(word.as_bytes()))
            && !self.s.get(end).is_some_and(|&c| c.is_ascii_alphanumeric() || c == b'_')
        {
            self.pos = end;
            true
        } else {
            false
        }
    }

    fn keyword(&mut self) -> Result<String> {
        self.skip_ws()?;
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_' || c == b'-') {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.err("expected an entity name"));
        }
        Ok(String::from_utf8_lossy(&self.s[start..self.pos]).to_ascii_uppercase())
    }

    fn digits(&mut self) -> Result<u64> {
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        std::str::from_utf8(&self.s[start..self.pos])
            .ok()
            .and_then(|d| d.parse().ok())
            .ok_or_else(|| self.err("expected an instance number after `#`"))
    }

    /// `( value, value, … )`.
    fn arguments(&mut self) -> Result<Vec<Value>> {
        self.expect(b'(')?;
        let mut out = Vec::new();
        self.skip_ws()?;
        if self.peek() == Some(b')') {
            self.pos += 1;
            return Ok(out);
        }
        loop {
            out.push(self.value()?);
            self.skip_ws()?;
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b')') => {
                    self.pos += 1;
                    return Ok(out);
                }
                _ => return Err(self.err("expected `,` or `)` in an argument list")),
            }
        }
    }

    fn value(&mut self) -> Result<Value> {
        self.skip_ws()?;
        let c = self.peek().ok_or_else(|| self.err("unexpected end of file in an argument list"))?;
        match c {
            b'$' => {
                self.pos += 1;
                Ok(Value::Null)
            }
            b'*' => {
                self.pos += 1;
                Ok(Value::Derived)
            }
            b'#' => {
                self.pos += 1;
                Ok(Value::Ref(self.digits()?))
            }
            b'\'' => self.string().map(Value::String),
            b'"' => {
                self.pos += 1;
                let start = self.pos;
                while self.peek().is_some_and(|c| c != b'"') {
                    self.pos += 1;
                }
                let hex = String::from_utf8_lossy(&self.s[start..self.pos]).into_owned();
                self.expect(b'"')?;
                Ok(Value::Binary(hex))
            }
            b'.' => {
                self.pos += 1;
                let start = self.pos;
                while self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_') {
                    self.pos += 1;
                }
                let name = String::from_utf8_lossy(&self.s[start..self.pos]).to_ascii_uppercase();
                if self.peek() != Some(b'.') || name.is_empty() {
                    return Err(self.err("malformed enumeration (expected `.NAME.`)"));
                }
                self.pos += 1;
                Ok(Value::Enum(name))
            }
            b'(' => self.arguments().map(Value::List),
            b'-' | b'+' | b'0'..=b'9' => self.number(),
            c if c.is_ascii_alphabetic() => {
                let name = self.keyword()?;
                let mut args = self.arguments()?;
                let inner = if args.len() == 1 { args.pop().unwrap_or(Value::Null) } else { Value::List(args) };
                Ok(Value::Typed(name, Box::new(inner)))
            }
            other => Err(self.err(format!("unexpected `{}` in an argument list", other as char))),
        }
    }

    fn number(&mut self) -> Result<Value> {
        let start = self.pos;
        if matches!(self.peek(), Some(b'-' | b'+')) {
            self.pos += 1;
        }
        let mut real = false;
        while let Some(c) = self.peek() {
            match c {
                b'0'..=b'9' => {}
                b'.' | b'E' | b'e' => real = true,
                b'-' | b'+' if matches!(self.s[self.pos - 1], b'E' | b'e') => {}
                _ => break,
            }
            self.pos += 1;
        }
        let text = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("");
        let bad = || self.err(format!("`{text}` is not a number"));
        if real {
            // Part 21 allows `1.` and `1.E-3`, which Rust parses once a 0 follows the dot.
            let fixed = text.replacen(".E", ".0E", 1).replacen(".e", ".0e", 1);
            fixed.parse::<f64>().map(Value::Real).map_err(|_| bad())
        } else {
            text.parse::<i64>().map(Value::Integer).map_err(|_| bad())
        }
    }

    /// A quoted string with `''` escapes and the `\X2\…\X0\`, `\X\hh` and
    /// `\\` encodings decoded.
    fn string(&mut self) -> Result<String> {
        let start_line = self.line;
        self.pos += 1;
        let mut raw = Vec::new();
        loop {
            match self.peek() {
                None => return Err(Error::parse(self.path, Some(start_line), "unterminated string")),
                Some(b'\'') if self.s.get(self.pos + 1) == Some(&b'\'') => {
                    raw.push(b'\'');
                    self.pos += 2;
                }
                Some(b'\'') => {
                    self.pos += 1;
                    break;
                }
                Some(c) => {
                    if c == b'\n' {
                        self.line += 1;
                    }
                    raw.push(c);
                    self.pos += 1;
                }
            }
        }
        Ok(decode_string(&String::from_utf8_lossy(&raw)))
    }
}

/// Decodes the Part 21 string encodings `\X2\hhhh…\X0\` (UTF-16),
/// `\X4\hhhhhhhh…\X0\` (UTF-32), `\X\hh` (ISO 8859-1) and `\\`.
fn decode_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find('\\') {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        let hex_run = |body: &str, width: usize| -> Option<(Vec<u32>, usize)> {
            let end = body.find("\\X0\\")?;
            let digits = &body[..end];
            if digits.len() % width != 0 {
                return None;
            }
            let units = (0..digits.len() / width)
                .map(|k| u32::from_str_radix(&digits[k * width..(k + 1) * width], 16).ok())
                .collect::<Option<Vec<u32>>>()?;
            Some((units, end + 4))
        };
        if let Some(body) = rest.strip_prefix("\\X2\\") {
            if let Some((units, used)) = hex_run(body, 4) {
                let u16s: Vec<u16> = units.iter().map(|&u| u as u16).collect();
                out.push_str(&String::from_utf16_lossy(&u16s));
                rest = &body[used..];
                continue;
            }
        } else if let Some(body) = rest.strip_prefix("\\X4\\") {
            if let Some((units, used)) = hex_run(body, 8) {
                out.extend(units.iter().filter_map(|&u| char::from_u32(u)));
                rest = &body[used..];
                continue;
            }
        } else if let Some(body) = rest.strip_prefix("\\X\\") {
            if let Some(c) = body.get(..2).and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(c as char);
                rest = &body[2..];
                continue;
            }
        } else if let Some(body) = rest.strip_prefix("\\\\") {
            out.push('\\');
            rest = body;
            continue;
        }
        out.push('\\');
        rest = &rest[1..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [x]'),'2;1');\n\
        FILE_SCHEMA(('IFC4X3_ADD2'));\nENDSEC;\nDATA;\n/* a comment */\n\
        #1=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n\
        #2=IFCPROPERTYSINGLEVALUE('Station',$,IFCLENGTHMEASURE(-153.1),$);\n\
        #3=IFCCARTESIANPOINT((1.,2.5E-1,-3.E2));\n\
        #4=IFCALIGNMENT('g',$,'It''s \\X2\\00E9\\X0\\',$,$,#3,(#1,#2),.T.);\n\
        #5=(IFCA(1)IFCB('x'));\nENDSEC;\nEND-ISO-10303-21;\n";

    #[test]
    fn parses_values_of_every_kind() {
        let f = parse_step(SAMPLE, Path::new("s.ifc")).unwrap();
        assert_eq!(f.schemas, vec!["IFC4X3_ADD2"]);
        let u = f.get(1).unwrap();
        assert_eq!(u.args[0], Value::Derived);
        assert_eq!(u.args[1], Value::Enum("LENGTHUNIT".into()));
        assert_eq!(u.args[2], Value::Null);
        assert_eq!(f.get(2).unwrap().args[2].as_f64(), Some(-153.1));
        let p = f.get(3).unwrap();
        let c: Vec<f64> = p.args[0].as_list().iter().filter_map(Value::as_f64).collect();
        assert_eq!(c, vec![1.0, 0.25, -300.0]);
        let a = f.get(4).unwrap();
        assert_eq!(a.args[2].as_str(), Some("It's é"));
        assert_eq!(a.args[6].as_list().len(), 2);
        assert_eq!(a.line, 11);
        assert_eq!(f.get(5).unwrap().entity, "IFCA+IFCB");
        assert_eq!(f.of_type("IFCALIGNMENT").count(), 1);
    }

    #[test]
    fn malformed_input_names_the_line() {
        let bad = SAMPLE.replace("#3=IFCCARTESIANPOINT((1.,", "#3=IFCCARTESIANPOINT((1.;");
        let e = parse_step(&bad, Path::new("s.ifc")).unwrap_err().to_string();
        assert!(e.contains("s.ifc, line 10"), "{e}");
        let e = parse_step("<xml/>", Path::new("s.ifc")).unwrap_err().to_string();
        assert!(e.contains("not a STEP file"), "{e}");
        let e = parse_step(&SAMPLE.replace("'Station'", "'Station"), Path::new("s.ifc")).unwrap_err().to_string();
        assert!(e.contains("line"), "{e}");
    }
}
