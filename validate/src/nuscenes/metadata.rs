//! irispath's optional `log_metadata.json`: one record per log, `token` = the log's token.

use std::collections::BTreeSet;

use crate::problem::{rec, Findings};
use crate::tree::Tree;

use super::json::for_each_record;
use super::schema::describe;
use super::tables::Tables;
use super::tokens::is_token;

const CHECK_METADATA: &str = "irispath log_metadata";
const TABLE: &str = "log_metadata";

/// Checks `<version>/log_metadata.json` when it is there.
pub(crate) fn check_log_metadata(tree: &Tree, version: &str, t: &Tables, f: &mut Findings) {
    let path = format!("{version}/{TABLE}.json");
    if tree.kind(&path).is_none() {
        return;
    }
    let mut seen = BTreeSet::new();
    let result = for_each_record(tree, &path, |index, value| {
        f.records_checked += 1;
        let record = rec(format!("{TABLE}[{index}].token"));
        let token = value
            .get("token")
            .and_then(|v| v.as_str())
            .filter(|s| is_token(s));
        let Some(token) = token else {
            let found = value
                .get("token")
                .map_or_else(|| describe(&value), describe);
            return f.add(
                CHECK_METADATA,
                &path,
                record,
                "a log token (32 lowercase hex)",
                found,
            );
        };
        if !seen.insert(token.to_string()) {
            f.add(
                CHECK_METADATA,
                &path,
                record.clone(),
                "one record per log",
                format!("'{token}' again"),
            );
        }
        if t.log.loaded && !t.log.has(token) {
            f.add(
                CHECK_METADATA,
                &path,
                record,
                "a token of log.json",
                format!("'{token}', in no log record"),
            );
        }
    });
    match result {
        Ok(_) => f.files_checked += 1,
        Err(e) => f.add(
            CHECK_METADATA,
            &path,
            None,
            "a JSON list of log_metadata records",
            e.to_string(),
        ),
    }
}
