//! Lists the chunks of a `.rrd` file: entity, rows, step range, and their
//! uncompressed Arrow size; then the size per entity, largest first. A
//! debugging aid (where a recording's bytes go).
//!
//! cargo run --example rrd_chunks -- FILE.rrd [--totals]
//!
//! The sizes per entity are given twice: the Arrow IPC stream of its
//! messages (uncompressed: what the file writer compresses) and the bytes
//! they take in the file (compressed, as written).

use std::io::BufReader;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::TimelineName;

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: rrd_chunks FILE.rrd"))?;
    let totals_only = std::env::args().any(|a| a == "--totals");
    let mut per_entity: std::collections::BTreeMap<String, usize> = Default::default();
    let mut on_disk: std::collections::BTreeMap<String, usize> = Default::default();
    let frames = arrow_frame_lengths(&std::fs::read(&path)?);
    let mut arrow_msgs = 0;
    let mut it = DecoderApp::decode_lazy(BufReader::new(std::fs::File::open(&path)?));
    for msg in &mut it {
        match msg {
            Err(e) => {
                println!("error: {e}");
                break;
            }
            Ok(LogMsg::ArrowMsg(store, arrow)) => {
                let bytes = ipc_bytes(&arrow.batch);
                let chunk = Chunk::from_arrow_msg(&arrow)?;
                *on_disk.entry(chunk.entity_path().to_string()).or_default() +=
                    frames.get(arrow_msgs).copied().unwrap_or(0);
                arrow_msgs += 1;
                *per_entity
                    .entry(chunk.entity_path().to_string())
                    .or_default() += bytes;
                if totals_only {
                    continue;
                }
                let steps = chunk.timelines().get(&TimelineName::from("step")).map(|c| {
                    (
                        c.times_raw().first().copied(),
                        c.times_raw().last().copied(),
                    )
                });
                println!(
                    "{:?} {} rows={} steps={steps:?} bytes={bytes}",
                    store.kind(),
                    chunk.entity_path(),
                    chunk.num_rows()
                );
            }
            Ok(other) => println!(
                "{}",
                match other {
                    LogMsg::SetStoreInfo(_) => "SetStoreInfo",
                    _ => "other",
                }
            ),
        }
    }
    print_sizes("uncompressed Arrow IPC bytes per entity", per_entity, 20);
    print_sizes("bytes in the file per entity (compressed)", on_disk, 30);
    println!(
        "footer: {}",
        it.rrd_manifests().map(|m| !m.is_empty()).unwrap_or(false)
    );
    Ok(())
}

/// The length of each Arrow-message frame (kind 2) of an `.rrd` stream, in
/// file order: a 12-byte stream header, then frames of a 16-byte header
/// (kind, length, both u64 little-endian) and the body; kind 0 ends it.
fn arrow_frame_lengths(bytes: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut at = 12;
    while bytes.len() >= at + 16 {
        let word = |k: usize| u64::from_le_bytes(bytes[at + k..at + k + 8].try_into().unwrap());
        let (kind, len) = (word(0), word(8) as usize);
        if kind == 0 {
            break;
        }
        if kind == 2 {
            out.push(16 + len);
        }
        at += 16 + len;
    }
    out
}

/// The bytes of a record batch as an Arrow IPC stream.
fn ipc_bytes(batch: &rerun::external::arrow::array::RecordBatch) -> usize {
    let mut out = Vec::new();
    let written =
        rerun::external::arrow::ipc::writer::StreamWriter::try_new(&mut out, &batch.schema())
            .and_then(|mut w| {
                w.write(batch)?;
                w.finish()
            });
    written.map_or(0, |()| out.len())
}

/// The `top` largest entities of `sizes`, largest first, under `title` with the total.
fn print_sizes(title: &str, sizes: std::collections::BTreeMap<String, usize>, top: usize) {
    let mut sizes: Vec<_> = sizes.into_iter().collect();
    sizes.sort_by_key(|s| std::cmp::Reverse(s.1));
    let total: usize = sizes.iter().map(|s| s.1).sum();
    println!("{title} (total {:.1} MB):", total as f64 / 1e6);
    for (entity, bytes) in sizes.iter().take(top) {
        println!("  {:>9.2} MB  {entity}", *bytes as f64 / 1e6);
    }
}
