//! Tokens: 32 lowercase hex, unique within their table.

use std::collections::btree_map::{BTreeMap, Entry};

use crate::problem::{rec, Findings};

const CHECK_UNIQUE: &str = "nuScenes unique tokens";
const TOKEN_LEN: usize = 32;

/// Whether `s` is a token as real nuScenes data has them.
pub(crate) fn is_token(s: &str) -> bool {
    s.len() == TOKEN_LEN
        && s.bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// A table record with a token.
pub(crate) trait Keyed {
    /// Its token, when well formed.
    fn token(&self) -> Option<&str>;
    /// Its position in the JSON list.
    fn index(&self) -> usize;
}

/// Maps each token to the position of its record in `records`, reporting repeated tokens.
pub(crate) fn index_tokens<T: Keyed>(
    table: &str,
    path: &str,
    records: &[T],
    findings: &mut Findings,
) -> BTreeMap<String, usize> {
    let mut by_token = BTreeMap::new();
    for (position, record) in records.iter().enumerate() {
        let Some(token) = record.token() else {
            continue;
        };
        match by_token.entry(token.to_string()) {
            Entry::Vacant(slot) => {
                slot.insert(position);
            }
            Entry::Occupied(first) => findings.add(
                CHECK_UNIQUE,
                path,
                rec(format!("token {token}")),
                format!("a token unique in {table}"),
                format!(
                    "{table}[{}] and {table}[{}]",
                    records[*first.get()].index(),
                    record.index()
                ),
            ),
        }
    }
    by_token
}
