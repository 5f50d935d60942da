//! Finite spaces of states, actions or observations, with optional names.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A finite space `0..len`, optionally with a name for each element.
///
/// Names follow the `.pomdp` identifier rule (a letter, then letters, digits, `_` or `-`), so that every
/// model can be written back to a file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Space {
    len: usize,
    names: Option<Vec<String>>,
}

impl Space {
    /// A space of `len` unnamed elements, referred to by index.
    pub fn indexed(len: usize) -> Self {
        Space { len, names: None }
    }

    /// A space with one element per name. Names must be valid identifiers and distinct.
    pub fn named<S: Into<String>>(names: impl IntoIterator<Item = S>) -> Result<Self> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        for name in &names {
            if !is_identifier(name) {
                return Err(Error::param(
                    "names",
                    format!(
                        "`{name}` is not a valid name: use a letter followed by letters, digits, `_` or `-`"
                    ),
                ));
            }
            if !seen.insert(name.as_str()) {
                return Err(Error::param("names", format!("`{name}` appears twice; names must be distinct")));
            }
        }
        Ok(Space { len: names.len(), names: Some(names) })
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the space has no element.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The names, if the space has them.
    pub fn names(&self) -> Option<&[String]> {
        self.names.as_deref()
    }

    /// The display name of element `i`: its name, or its index.
    pub fn name(&self, i: usize) -> String {
        match &self.names {
            Some(names) if i < names.len() => names[i].clone(),
            _ => i.to_string(),
        }
    }

    /// The index of the element with this name (or this decimal index).
    pub fn index_of(&self, name: &str) -> Option<usize> {
        if let Some(names) = &self.names
            && let Some(i) = names.iter().position(|n| n == name)
        {
            return Some(i);
        }
        name.parse::<usize>().ok().filter(|&i| i < self.len)
    }
}

/// True for a valid `.pomdp` identifier: a letter, then letters, digits, `_` or `-`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked() {
        assert!(Space::named(["a", "b-1", "c_2"]).is_ok());
        assert!(Space::named(["1a"]).is_err());
        assert!(Space::named(["a", "a"]).is_err());
        assert!(Space::named(["a b"]).is_err());
        let s = Space::named(["left", "right"]).unwrap();
        assert_eq!(s.index_of("right"), Some(1));
        assert_eq!(s.index_of("1"), Some(1));
        assert_eq!(s.index_of("2"), None);
        assert_eq!(Space::indexed(3).name(2), "2");
    }
}
