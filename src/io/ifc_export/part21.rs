//! The writing half of STEP Part 21 (ISO 10303-21) that [`super`] needs: a
//! DATA section of numbered instances `#n=NAME(attr,…);` in creation order,
//! so an instance only refers to instances written before it and the `#n` of
//! an instance depends only on what was written before it (stable ids), and
//! the exchange-structure header around it.
//!
//! Encoding rules followed (ISO 10303-21:2016 §6.4, §12.1–12.2):
//! - REAL always has a decimal point (`5.`, `-0.25`, `1.E-05`); Rust's
//!   shortest round-trip digits are kept, so a written `f64` reads back to
//!   the same bits. Non-finite values cannot be written and are an error.
//! - STRING is apostrophe-quoted; `'` and `\` are doubled; characters outside
//!   printable ASCII are written as `\X2\hhhh…\X0\` (UTF-16 code units, upper
//!   hex), so any Unicode name survives.
//! - ENUMERATION is `.NAME.`, BOOLEAN/LOGICAL `.T.`/`.F.`, unset `$`,
//!   derived `*`, typed values (select members) `IFCLABEL('x')`.
//!
//! IFC's 22-character `GlobalId` (the base-64 compression of a 128-bit GUID
//! with the alphabet `0-9A-Za-z_$`, buildingSMART "IfcGloballyUniqueId") is
//! also here.

use crate::{Error, Result};
use std::fmt::Write;

/// A reference to a written instance, `#n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ref(pub u64);

/// One attribute value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `#n`.
    Ref(Ref),
    /// A REAL.
    Real(f64),
    /// An INTEGER.
    Int(i64),
    /// A STRING.
    Str(String),
    /// An ENUMERATION item, without the dots.
    Enum(&'static str),
    /// A BOOLEAN.
    Bool(bool),
    /// `$`.
    Unset,
    /// `*` (a value derived in a supertype).
    Derived,
    /// An aggregate `(a,b,…)`.
    List(Vec<Value>),
    /// A typed value `TYPE(value)`, e.g. a measure in a select.
    Typed(&'static str, Box<Value>),
}

impl Value {
    /// A STRING value.
    pub fn str(s: impl Into<String>) -> Value {
        Value::Str(s.into())
    }

    /// A list of REALs.
    pub fn reals(v: &[f64]) -> Value {
        Value::List(v.iter().map(|&x| Value::Real(x)).collect())
    }

    /// A list of references.
    pub fn refs(v: &[Ref]) -> Value {
        Value::List(v.iter().map(|&r| Value::Ref(r)).collect())
    }

    /// A typed value `TYPE(inner)`.
    pub fn typed(ty: &'static str, inner: Value) -> Value {
        Value::Typed(ty, Box::new(inner))
    }
}

impl From<Ref> for Value {
    fn from(r: Ref) -> Value {
        Value::Ref(r)
    }
}

/// The DATA section under construction.
#[derive(Debug, Default)]
pub struct Writer {
    data: String,
    next: u64,
}

impl Writer {
    /// An empty DATA section.
    pub fn new() -> Writer {
        Writer { data: String::new(), next: 1 }
    }

    /// Appends instance `NAME(attrs)` and returns its reference.
    ///
    /// # Errors
    /// A non-finite REAL among the attributes (named with the entity).
    pub fn add(&mut self, name: &str, attrs: &[Value]) -> Result<Ref> {
        let id = self.next;
        let mut line = format!("#{id}={name}(");
        for (i, a) in attrs.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            encode(a, &mut line).map_err(|v| Error::invalid(format!("{name} attribute {}", i + 1), v, "STEP cannot hold a non-finite number"))?;
        }
        line.push_str(");\n");
        self.data.push_str(&line);
        self.next += 1;
        Ok(Ref(id))
    }

    /// The whole exchange structure: header (FILE_DESCRIPTION, FILE_NAME,
    /// FILE_SCHEMA), the DATA section and the end marker.
    pub fn finish(self, header: &Header) -> String {
        let q = |s: &str| {
            let mut out = String::new();
            encode_str(s, &mut out);
            out
        };
        let mut out = String::with_capacity(self.data.len() + 512);
        out.push_str("ISO-10303-21;\nHEADER;\n");
        let _ = writeln!(out, "FILE_DESCRIPTION(({}),'2;1');", q(header.description));
        let _ = writeln!(
            out,
            "FILE_NAME({},{},({}),({}),{},{},'');",
            q(header.name),
            q(header.time_stamp),
            q(header.author),
            q(header.organization),
            q(header.preprocessor),
            q(header.originating_system)
        );
        let _ = writeln!(out, "FILE_SCHEMA(({}));", q(header.schema));
        out.push_str("ENDSEC;\nDATA;\n");
        out.push_str(&self.data);
        out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
        out
    }
}

/// The header entities' values.
#[derive(Debug, Clone, Copy)]
pub struct Header<'a> {
    /// FILE_DESCRIPTION.description (the model view definition for IFC).
    pub description: &'a str,
    /// FILE_NAME.name.
    pub name: &'a str,
    /// FILE_NAME.time_stamp, ISO 8601.
    pub time_stamp: &'a str,
    /// FILE_NAME.author.
    pub author: &'a str,
    /// FILE_NAME.organization.
    pub organization: &'a str,
    /// FILE_NAME.preprocessor_version.
    pub preprocessor: &'a str,
    /// FILE_NAME.originating_system.
    pub originating_system: &'a str,
    /// FILE_SCHEMA, e.g. `IFC4X3_ADD2`.
    pub schema: &'a str,
}

/// Encodes `v`; on a non-finite REAL returns it as the error.
fn encode(v: &Value, out: &mut String) -> std::result::Result<(), f64> {
    match v {
        Value::Ref(r) => {
            let _ = write!(out, "#{}", r.0);
        }
        Value::Real(x) => encode_real(*x, out)?,
        Value::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Value::Str(s) => encode_str(s, out),
        Value::Enum(e) => {
            let _ = write!(out, ".{e}.");
        }
        Value::Bool(b) => out.push_str(if *b { ".T." } else { ".F." }),
        Value::Unset => out.push('$'),
        Value::Derived => out.push('*'),
        Value::List(items) => {
            out.push('(');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                encode(item, out)?;
            }
            out.push(')');
        }
        Value::Typed(ty, inner) => {
            out.push_str(ty);
            out.push('(');
            encode(inner, out)?;
            out.push(')');
        }
    }
    Ok(())
}

/// A REAL in Part 21 form from Rust's shortest round-trip digits: `1.0` →
/// `1.`, `1e-5` → `1.E-5`, `2.5e20` → `2.5E20`.
fn encode_real(x: f64, out: &mut String) -> std::result::Result<(), f64> {
    if !x.is_finite() {
        return Err(x);
    }
    let s = format!("{x:?}");
    let (mantissa, exponent) = match s.split_once('e') {
        Some((m, e)) => (m, Some(e)),
        None => (s.as_str(), None),
    };
    let mantissa = mantissa.strip_suffix(".0").unwrap_or(mantissa);
    out.push_str(mantissa);
    if !mantissa.contains('.') {
        out.push('.');
    }
    if let Some(e) = exponent {
        out.push('E');
        out.push_str(e);
    }
    Ok(())
}

/// A STRING: quoted, `'` and `\` doubled, non-printable-ASCII as `\X2\…\X0\`.
fn encode_str(s: &str, out: &mut String) {
    out.push('\'');
    let mut wide: Vec<u16> = Vec::new();
    let flush = |wide: &mut Vec<u16>, out: &mut String| {
        if !wide.is_empty() {
            out.push_str("\\X2\\");
            for u in wide.drain(..) {
                let _ = write!(out, "{u:04X}");
            }
            out.push_str("\\X0\\");
        }
    };
    for c in s.chars() {
        if (' '..='~').contains(&c) {
            flush(&mut wide, out);
            match c {
                '\'' => out.push_str("''"),
                '\\' => out.push_str("\\\\"),
                _ => out.push(c),
            }
        } else {
            let mut buf = [0u16; 2];
            wide.extend_from_slice(c.encode_utf16(&mut buf));
        }
    }
    flush(&mut wide, out);
    out.push('\'');
}

/// The IFC base-64 alphabet of `IfcGloballyUniqueId`.
const GUID_ALPHABET: &[u8; 64] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";

/// The 22-character IFC `GlobalId` of a 128-bit value: the first character
/// holds the top 2 bits, each further one 6 bits, most significant first.
pub fn global_id(value: u128) -> String {
    let mut out = String::with_capacity(22);
    out.push(GUID_ALPHABET[(value >> 126) as usize] as char);
    for k in (0..21).rev() {
        out.push(GUID_ALPHABET[((value >> (6 * k)) & 63) as usize] as char);
    }
    out
}

/// A deterministic 128-bit identifier of `key` within `seed` (two FNV-1a
/// 64-bit hashes with different offsets, each finished by the SplitMix64
/// mixer), so the same model exports with the same GlobalIds every time
/// and distinct keys get distinct ids with overwhelming probability.
pub fn stable_id(seed: u64, key: &str) -> u128 {
    let fnv = |offset: u64| {
        let mut h = offset ^ seed;
        for b in key.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        splitmix(h)
    };
    (u128::from(fnv(0xcbf2_9ce4_8422_2325)) << 64) | u128::from(fnv(0x84222325_cbf29ce4))
}

/// SplitMix64's output function (Steele, Lea & Flood 2014).
pub fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn enc(v: Value) -> String {
        let mut s = String::new();
        encode(&v, &mut s).unwrap();
        s
    }

    #[test]
    fn reals_have_a_decimal_point_and_round_trip() {
        assert_eq!(enc(Value::Real(5.0)), "5.");
        assert_eq!(enc(Value::Real(-0.25)), "-0.25");
        assert_eq!(enc(Value::Real(1e-5)), "1.E-5");
        assert_eq!(enc(Value::Real(2.5e20)), "2.5E20");
        assert_eq!(enc(Value::Real(0.0)), "0.");
        for x in [500_000.123_456_789_f64, 0.1 + 0.2, -1.0 / 3.0, 6.02e-23, 4_000_000.000_000_001] {
            let s = enc(Value::Real(x));
            assert_eq!(s.replace(".E", ".0E").parse::<f64>().unwrap(), x, "{s}");
        }
        assert!(encode(&Value::Real(f64::NAN), &mut String::new()).is_err());
    }

    #[test]
    fn strings_escape_quotes_backslashes_and_unicode() {
        assert_eq!(enc(Value::str("it's")), "'it''s'");
        assert_eq!(enc(Value::str("a\\b")), "'a\\\\b'");
        assert_eq!(enc(Value::str("Tunnel Ü1")), "'Tunnel \\X2\\00DC\\X0\\1'");
        assert_eq!(enc(Value::str("😀")), "'\\X2\\D83DDE00\\X0\\'");
    }

    #[test]
    fn lists_typed_values_and_enums() {
        let v = Value::List(vec![Value::Ref(Ref(3)), Value::Unset, Value::Derived, Value::Enum("T"), Value::typed("IFCLABEL", Value::str("x")), Value::Int(-7)]);
        assert_eq!(enc(v), "(#3,$,*,.T.,IFCLABEL('x'),-7)");
    }

    #[test]
    fn instances_are_numbered_in_order_and_non_finite_is_named() {
        let mut w = Writer::new();
        assert_eq!(w.add("IFCCARTESIANPOINT", &[Value::reals(&[0.0, 1.0])]).unwrap(), Ref(1));
        assert_eq!(w.add("IFCDIRECTION", &[Value::reals(&[1.0, 0.0])]).unwrap(), Ref(2));
        let e = w.add("IFCDIRECTION", &[Value::reals(&[f64::INFINITY])]).unwrap_err().to_string();
        assert!(e.contains("IFCDIRECTION attribute 1"), "{e}");
        let h = Header { description: "d", name: "n", time_stamp: "t", author: "", organization: "", preprocessor: "p", originating_system: "o", schema: "IFC4X3_ADD2" };
        let text = w.finish(&h);
        assert!(text.starts_with("ISO-10303-21;\nHEADER;\n"));
        assert!(text.contains("#1=IFCCARTESIANPOINT((0.,1.));\n#2=IFCDIRECTION((1.,0.));\nENDSEC;"));
        assert!(text.contains("FILE_SCHEMA(('IFC4X3_ADD2'));"));
        assert!(text.ends_with("END-ISO-10303-21;\n"));
    }

    #[test]
    fn global_ids_are_22_chars_from_the_ifc_alphabet() {
        assert_eq!(global_id(0), "0000000000000000000000");
        assert_eq!(global_id(u128::MAX), "3$$$$$$$$$$$$$$$$$$$$$");
        let a = global_id(stable_id(1, "unit/1"));
        let b = global_id(stable_id(1, "unit/2"));
        assert_ne!(a, b);
        assert_eq!(a, global_id(stable_id(1, "unit/1")));
        assert!(a.len() == 22 && a.bytes().all(|c| GUID_ALPHABET.contains(&c)));
    }
}
