//! `irispath cat`: decoded messages as JSON lines.

use super::ReadArgs;
use crate::exit;
use irispath_ingest::codec::{decode, message_json};
use irispath_ingest::IngestError;
use std::io::Write;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub read: ReadArgs,
    /// The topic to print (repeat for several).
    #[arg(long, required = true)]
    pub topic: Vec<String>,
    /// Stop after this many messages.
    #[arg(long)]
    pub limit: Option<usize>,
    /// JSON lines (the only output format; accepted for symmetry with inspect).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let rec = args.read.open()?;
    let mut wanted = Vec::new();
    for t in &args.topic {
        let conns = rec.topic_connections(t);
        if conns.is_empty() {
            let mut known: Vec<&str> = rec
                .connections()
                .iter()
                .map(|c| c.info.topic.as_str())
                .collect();
            known.sort();
            known.dedup();
            return Err(IngestError::Usage(format!(
                "no topic `{t}` in the recording (topics: {})",
                known.join(", ")
            ))
            .into());
        }
        wanted.extend(conns);
    }
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut messages = rec.messages(Some(&wanted));
    for (printed, m) in messages.by_ref().enumerate() {
        if args.limit.is_some_and(|l| printed >= l) {
            break;
        }
        let m = m?;
        let c = m.connection;
        let schema = c.schema.as_ref().map_err(|e| {
            anyhow::anyhow!(
                "{}: topic {}: {e}",
                rec.files()[c.file].path().display(),
                c.info.topic
            )
        })?;
        let value =
            decode(schema, &m.data, c.info.encoding).map_err(|source| IngestError::Decode {
                path: rec.files()[c.file].path().to_path_buf(),
                place: m.place.clone(),
                topic: c.info.topic.clone(),
                source: Box::new(source),
            })?;
        let line = message_json(schema, &value, m.log_time_ns)?;
        if writeln!(out, "{line}").is_err() {
            // A closed pipe (`| head`) ends the output quietly.
            return Ok(exit::SUCCESS);
        }
    }
    out.flush().ok();
    if !messages.losses().is_empty() {
        for l in messages.losses() {
            eprintln!("lost: {}: {}: {}", l.path.display(), l.place, l.what);
        }
        return Ok(exit::DATA_LOST);
    }
    Ok(exit::SUCCESS)
}
