//! Policy files: the APPL/SARSOP `.policy` XML format, and a JSON form.
//!
//! The XML form is the one `pomdpsol` writes and `pomdpsim`/`pomdpeval` read:
//!
//! ```text
//! <?xml version="1.0" encoding="ISO-8859-1"?>
//! <Policy version="0.1" type="value" model="tiger.pomdp" ...>
//! <AlphaVector vectorLength="2" numObsValue="1" numVectors="3">
//! <Vector action="0" obsValue="0">-81.5 3.4 </Vector>
//! ...
//! </AlphaVector>
//! </Policy>
//! ```
//!
//! The reader also takes `<SparseVector action=".." obsValue="..">` with `<Entry>index value</Entry>`
//! children. Errors give the line and column.

use std::io::Write;
use std::path::Path;

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Location, ParseError, Result};
use crate::policy::{AlphaVector, AlphaVectorPolicy};

/// Reads a `.policy` XML document. `file` names it in error messages.
pub fn read_policy_xml(src: &str, file: Option<&str>) -> Result<AlphaVectorPolicy> {
    XmlPolicyReader { src, file }.read()
}

/// Writes `policy` as `.policy` XML (full precision numbers).
pub fn write_policy_xml<W: Write>(policy: &AlphaVectorPolicy, mut w: W) -> std::io::Result<()> {
    writeln!(w, "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>")?;
    let model = policy.model.as_deref().map(xml_escape).unwrap_or_default();
    writeln!(
        w,
        "<Policy version=\"0.1\" type=\"value\" model=\"{model}\" \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xsi:noNamespaceSchemaLocation=\"policyx.xsd\">"
    )?;
    writeln!(
        w,
        "<AlphaVector vectorLength=\"{}\" numObsValue=\"1\" numVectors=\"{}\">",
        policy.n_states(),
        policy.len()
    )?;
    for v in policy.vectors() {
        write!(w, "<Vector action=\"{}\" obsValue=\"0\">", v.action)?;
        for x in &v.values {
            write!(w, "{x:?} ")?;
        }
        writeln!(w, "</Vector>")?;
    }
    writeln!(w, "</AlphaVector>")?;
    writeln!(w, "</Policy>")?;
    Ok(())
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Most values the reader allocates for sparse vectors (8 bytes each).
const MAX_POLICY_VALUES: usize = 64_000_000;

struct XmlPolicyReader<'a> {
    src: &'a str,
    file: Option<&'a str>,
}

impl XmlPolicyReader<'_> {
    fn location(&self, offset: u64) -> Location {
        let offset = (offset as usize).min(self.src.len());
        let before = self.src.get(..offset).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |k| k + 1);
        let column = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        Location { file: self.file.map(str::to_string), line, column }
    }

    fn error(&self, offset: u64, found: impl Into<String>, expected: impl Into<String>) -> Error {
        Error::Parse(ParseError {
            location: self.location(offset),
            found: found.into(),
            expected: expected.into(),
            hint: None,
        })
    }

    fn attr(&self, e: &BytesStart<'_>, name: &str, offset: u64) -> Result<Option<String>> {
        for a in e.attributes() {
            let a = a.map_err(|err| {
                self.error(offset, format!("a malformed attribute ({err})"), "name=\"value\"")
            })?;
            if a.key.as_ref() == name {
                let v = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .map_err(|err| self.error(offset, err.to_string(), "an attribute value"))?;
                return Ok(Some(v.into_owned()));
            }
        }
        Ok(None)
    }

    fn usize_attr(&self, e: &BytesStart<'_>, name: &str, offset: u64) -> Result<Option<usize>> {
        match self.attr(e, name, offset)? {
            None => Ok(None),
            Some(v) => v.trim().parse::<usize>().map(Some).map_err(|_| {
                self.error(offset, format!("{name}=\"{v}\""), format!("a non-negative integer in `{name}`"))
            }),
        }
    }

    fn read(&self) -> Result<AlphaVectorPolicy> {
        let mut reader = Reader::from_str(self.src);
        let mut model = None;
        let mut length: Option<usize> = None;
        let mut declared: Option<usize> = None;
        let mut vectors: Vec<AlphaVector> = Vec::new();
        // The vector being read: (action, values, sparse?, offset).
        let mut current: Option<(usize, Vec<f64>, bool, u64)> = None;
        let mut in_entry = false;
        let mut allocated = 0usize;
        let mut saw_policy = false;
        let mut text = String::new();
        loop {
            let offset = reader.buffer_position();
            let event = reader.read_event().map_err(|e| {
                self.error(reader.error_position(), format!("malformed XML ({e})"), "well-formed XML")
            })?;
            match event {
                Event::Start(ref e) | Event::Empty(ref e) => {
                    let is_empty = matches!(event, Event::Empty(_));
                    let name = e.name().as_ref().to_string();
                    match name.as_str() {
                        "Policy" => {
                            saw_policy = true;
                            model = self.attr(e, "model", offset)?;
                        }
                        "AlphaVector" => {
                            length = self.usize_attr(e, "vectorLength", offset)?;
                            declared = self.usize_attr(e, "numVectors", offset)?;
                            if let Some(n) = self.usize_attr(e, "numObsValue", offset)?
                                && n != 1
                            {
                                return Err(self.error(
                                    offset,
                                    format!("numObsValue=\"{n}\""),
                                    "numObsValue=\"1\" (policies of factored models with observed state variables \
                                     are not supported)",
                                ));
                            }
                            if let Some(n) = length
                                && n > 50_000_000
                            {
                                return Err(self.error(
                                    offset,
                                    format!("vectorLength=\"{n}\""),
                                    "a vector length below 50000000",
                                ));
                            }
                        }
                        "Vector" | "SparseVector" => {
                            if current.is_some() {
                                return Err(self.error(
                                    offset,
                                    format!("<{name}> inside a vector"),
                                    "</Vector>",
                                ));
                            }
                            let action = self.usize_attr(e, "action", offset)?.ok_or_else(|| {
                                self.error(
                                    offset,
                                    format!("<{name}> without `action`"),
                                    "an `action` attribute",
                                )
                            })?;
                            let sparse = name == "SparseVector";
                            let values = if sparse {
                                let n = length.ok_or_else(|| {
                                    self.error(
                                        offset,
                                        "<SparseVector> before any vectorLength",
                                        "<AlphaVector vectorLength=...>",
                                    )
                                })?;
                                // Dense values of sparse vectors are bounded in total: a tiny file must not
                                // make the reader allocate gigabytes.
                                allocated = allocated.saturating_add(n);
                                if allocated > MAX_POLICY_VALUES {
                                    return Err(self.error(
                                        offset,
                                        format!("more than {MAX_POLICY_VALUES} values"),
                                        "a policy within the reader's limit",
                                    ));
                                }
                                vec![0.0; n]
                            } else {
                                Vec::new()
                            };
                            if is_empty {
                                // `<Vector .../>` holds no values: only valid for a model without states.
                                if length.unwrap_or(0) != 0 && !sparse {
                                    return Err(self.error(
                                        offset,
                                        format!("an empty <{name}/>"),
                                        "a vector of values",
                                    ));
                                }
                                vectors.push(AlphaVector { action, values });
                            } else {
                                current = Some((action, values, sparse, offset));
                            }
                            text.clear();
                        }
                        "Entry" if !is_empty => {
                            in_entry = true;
                            text.clear();
                        }
                        _ => {}
                    }
                }
                Event::Text(t) if current.is_some() => text.push_str(&t.xml10_content()),
                Event::End(e) => {
                    let name = e.name().as_ref().to_string();
                    match name.as_str() {
                        "Entry" if in_entry => {
                            in_entry = false;
                            let Some((_, values, _, _)) = current.as_mut() else { continue };
                            let mut it = text.split_whitespace();
                            let (Some(i), Some(v), None) = (it.next(), it.next(), it.next()) else {
                                return Err(self.error(
                                    offset,
                                    format!("<Entry>{}</Entry>", text.trim()),
                                    "`index value`",
                                ));
                            };
                            let i: usize = i
                                .parse()
                                .map_err(|_| self.error(offset, format!("`{i}`"), "a state index"))?;
                            let v: f64 = parse_value(v)
                                .ok_or_else(|| self.error(offset, format!("`{v}`"), "a number"))?;
                            let len = values.len();
                            let slot = values.get_mut(i).ok_or_else(|| {
                                self.error(
                                    offset,
                                    format!("state index {i}"),
                                    format!("an index below {len}"),
                                )
                            })?;
                            *slot = v;
                            text.clear();
                        }
                        "Vector" | "SparseVector" => {
                            let Some((action, mut values, sparse, start)) = current.take() else { continue };
                            if !sparse {
                                for tok in text.split_whitespace() {
                                    let v = parse_value(tok).ok_or_else(|| {
                                        self.error(start, format!("`{tok}` in a vector"), "a number")
                                    })?;
                                    values.push(v);
                                }
                            }
                            if let Some(n) = length
                                && values.len() != n
                            {
                                return Err(self.error(
                                    start,
                                    format!("a vector of {} values", values.len()),
                                    format!("{n} values (vectorLength)"),
                                ));
                            }
                            vectors.push(AlphaVector { action, values });
                            text.clear();
                        }
                        _ => {}
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !saw_policy {
            return Err(self.error(
                0,
                "no <Policy> element",
                "a SARSOP/APPL policy file (<Policy> ... </Policy>)",
            ));
        }
        if let Some(n) = declared
            && n != vectors.len()
        {
            return Err(self.error(
                self.src.len() as u64,
                format!("{} vectors", vectors.len()),
                format!("{n} vectors (numVectors)"),
            ));
        }
        let n_states = length.or_else(|| vectors.first().map(|v| v.values.len())).unwrap_or(0);
        let n_actions = vectors.iter().map(|v| v.action + 1).max().unwrap_or(1);
        let mut policy = AlphaVectorPolicy::new(n_states, n_actions, vectors)?;
        policy.model = model.filter(|m| !m.is_empty());
        Ok(policy)
    }
}

fn parse_value(tok: &str) -> Option<f64> {
    tok.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[derive(Serialize, Deserialize)]
struct JsonPolicy {
    format: String,
    version: u32,
    #[serde(default)]
    model: Option<String>,
    n_states: usize,
    n_actions: usize,
    vectors: Vec<AlphaVector>,
}

const JSON_FORMAT: &str = "hri-pomdp-alpha-vectors";

/// The policy as a JSON document (`{"format": "hri-pomdp-alpha-vectors", "version": 1, ...}`).
pub fn policy_to_json(policy: &AlphaVectorPolicy) -> String {
    let doc = JsonPolicy {
        format: JSON_FORMAT.into(),
        version: 1,
        model: policy.model.clone(),
        n_states: policy.n_states(),
        n_actions: policy.n_actions(),
        vectors: policy.vectors().to_vec(),
    };
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}

/// Reads the JSON form written by [`policy_to_json`].
pub fn policy_from_json(src: &str) -> Result<AlphaVectorPolicy> {
    let doc: JsonPolicy =
        serde_json::from_str(src).map_err(|source| Error::Json { what: "policy", source })?;
    if doc.format != JSON_FORMAT {
        return Err(Error::Mismatch {
            what: "policy JSON `format`".into(),
            expected: JSON_FORMAT.into(),
            found: doc.format,
        });
    }
    let mut p = AlphaVectorPolicy::new(doc.n_states, doc.n_actions, doc.vectors)?;
    p.model = doc.model;
    Ok(p)
}

impl AlphaVectorPolicy {
    /// Reads a policy file: JSON when it starts with `{`, else `.policy` XML.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io_read(path, e))?;
        let text = String::from_utf8_lossy(&bytes);
        if text.trim_start().starts_with('{') {
            policy_from_json(&text)
        } else {
            read_policy_xml(&text, Some(&path.display().to_string()))
        }
    }

    /// Writes the policy: JSON when the path ends in `.json`, else `.policy` XML.
    pub fn write_path(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let f = std::fs::File::create(path).map_err(|e| Error::io_write(path, e))?;
        let mut w = std::io::BufWriter::new(f);
        let res = if path.extension().is_some_and(|e| e == "json") {
            w.write_all(policy_to_json(self).as_bytes())
        } else {
            write_policy_xml(self, &mut w)
        };
        res.and_then(|_| w.flush()).map_err(|e| Error::io_write(path, e))
    }

    /// The policy as `.policy` XML text.
    pub fn to_xml_string(&self) -> String {
        let mut buf = Vec::new();
        let _ = write_policy_xml(self, &mut buf);
        String::from_utf8_lossy(&buf).into_owned()
    }

    /// Fixes the number of actions after reading a file that does not record it.
    pub fn with_n_actions(mut self, n: usize) -> Result<Self> {
        if let Some(v) = self.vectors().iter().find(|v| v.action >= n) {
            return Err(Error::OutOfRange { space: "action", index: v.action, len: n });
        }
        self.set_n_actions(n);
        Ok(self)
    }
}
