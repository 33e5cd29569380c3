//! prev/next chains: each record's next's prev is itself (and back), one start and one end,
//! no cycles, timestamps increasing; sample_data chains per (scene, channel).

use std::collections::{BTreeMap, BTreeSet};

use crate::problem::{rec, Findings};

use super::schema::field_record;
use super::tables::Tables;

const CHECK_CHAIN: &str = "nuScenes prev/next chains";
const MAX_LISTED: usize = 3;

/// One record as a chain sees it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Link<'a> {
    /// Position in the JSON list.
    pub index: usize,
    /// Its token.
    pub token: &'a str,
    /// Its prev ("" at the start).
    pub prev: &'a str,
    /// Its next ("" at the end).
    pub next: &'a str,
    /// Its timestamp, when the table has them.
    pub timestamp: Option<i64>,
}

/// Which chain is checked.
pub(crate) struct Chain<'c> {
    /// Table name.
    pub table: &'static str,
    /// Table file.
    pub path: &'c str,
    /// What the chain is, for problems ("samples of scene …").
    pub label: String,
    /// Whether a token is in the table at all (to tell "other chain" from "unresolved").
    pub in_table: &'c dyn Fn(&str) -> bool,
}

fn listed(links: &[&Link<'_>]) -> String {
    let tokens: Vec<&str> = links.iter().take(MAX_LISTED).map(|l| l.token).collect();
    if tokens.is_empty() {
        String::new()
    } else {
        format!(": {}", tokens.join(", "))
    }
}

/// Checks one chain of `members`; returns their tokens in chain order from its one start
/// (empty when it has no single start).
pub(crate) fn check_chain<'a>(
    chain: &Chain<'_>,
    members: &[Link<'a>],
    f: &mut Findings,
) -> Vec<&'a str> {
    let by_token: BTreeMap<&str, &Link<'a>> = members.iter().map(|m| (m.token, m)).collect();
    let field = |m: &Link<'_>, name: &str| field_record(chain.table, m.index, name);
    for m in members {
        if !m.next.is_empty() {
            match by_token.get(m.next) {
                Some(n) => {
                    if n.prev != m.token {
                        f.add(
                            CHECK_CHAIN,
                            chain.path,
                            field(m, "next"),
                            format!("a record whose prev is this one ({})", m.token),
                            format!("{}[{}] whose prev is '{}'", chain.table, n.index, n.prev),
                        );
                    }
                    if let (Some(a), Some(b)) = (m.timestamp, n.timestamp) {
                        if b <= a {
                            f.add(
                                CHECK_CHAIN,
                                chain.path,
                                field(m, "next"),
                                format!("a later record (after {a})"),
                                format!("timestamp {b}"),
                            );
                        }
                    }
                }
                None if (chain.in_table)(m.next) => f.add(
                    CHECK_CHAIN,
                    chain.path,
                    field(m, "next"),
                    format!("a record of the same chain ({})", chain.label),
                    format!("'{}' of another chain", m.next),
                ),
                None => {}
            }
        }
        if !m.prev.is_empty() {
            match by_token.get(m.prev) {
                Some(p) if p.next != m.token => f.add(
                    CHECK_CHAIN,
                    chain.path,
                    field(m, "prev"),
                    format!("a record whose next is this one ({})", m.token),
                    format!("{}[{}] whose next is '{}'", chain.table, p.index, p.next),
                ),
                Some(_) => {}
                None if (chain.in_table)(m.prev) => f.add(
                    CHECK_CHAIN,
                    chain.path,
                    field(m, "prev"),
                    format!("a record of the same chain ({})", chain.label),
                    format!("'{}' of another chain", m.prev),
                ),
                None => {}
            }
        }
    }
    let heads: Vec<&Link<'a>> = members.iter().filter(|m| m.prev.is_empty()).collect();
    let tails: Vec<&Link<'a>> = members.iter().filter(|m| m.next.is_empty()).collect();
    if heads.len() != 1 {
        f.add(
            CHECK_CHAIN,
            chain.path,
            rec(chain.label.clone()),
            "one chain start (prev \"\")",
            format!("{} starts{}", heads.len(), listed(&heads)),
        );
    }
    if tails.len() != 1 {
        f.add(
            CHECK_CHAIN,
            chain.path,
            rec(chain.label.clone()),
            "one chain end (next \"\")",
            format!("{} ends{}", tails.len(), listed(&tails)),
        );
    }
    let [head] = heads.as_slice() else {
        return Vec::new();
    };
    let mut order = Vec::new();
    let mut seen = BTreeSet::new();
    let mut current: &Link<'a> = head;
    while seen.insert(current.token) {
        order.push(current.token);
        match by_token.get(current.next) {
            Some(next) => current = next,
            None => break,
        }
    }
    if order.len() < members.len() {
        f.add(
            CHECK_CHAIN,
            chain.path,
            rec(chain.label.clone()),
            format!(
                "all {} records reachable from the start through next",
                members.len()
            ),
            format!("{} reached (a cycle or a break)", order.len()),
        );
    }
    order
}

/// sample_data chains: one per (scene, channel).
pub(crate) fn check_sample_data_chains(t: &Tables, f: &mut Findings) {
    let mut groups: BTreeMap<(&str, &str), Vec<Link<'_>>> = BTreeMap::new();
    for sd in &t.sample_data.records {
        let (Some(token), Some(prev), Some(next)) =
            (sd.token.as_deref(), sd.prev.as_deref(), sd.next.as_deref())
        else {
            continue;
        };
        let (Some(scene), Some(channel)) = (
            t.scene_of(sd),
            t.sensor_of(sd).and_then(|s| s.channel.as_deref()),
        ) else {
            continue;
        };
        let link = Link {
            index: sd.index,
            token,
            prev,
            next,
            timestamp: sd.timestamp,
        };
        groups.entry((scene, channel)).or_default().push(link);
    }
    let in_table = |token: &str| t.sample_data.has(token);
    for ((scene, channel), members) in &groups {
        let chain = Chain {
            table: t.sample_data.name,
            path: &t.sample_data.path,
            label: format!("sample_data chain of scene {scene}, channel {channel}"),
            in_table: &in_table,
        };
        check_chain(&chain, members, f);
    }
}
