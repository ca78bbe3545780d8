//! Lists the chunks of a `.rrd` file: entity, rows, step range. A debugging aid.
//!
//! cargo run --example rrd_chunks -- FILE.rrd

use std::io::BufReader;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::TimelineName;

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: rrd_chunks FILE.rrd"))?;
    let mut it = DecoderApp::decode_lazy(BufReader::new(std::fs::File::open(&path)?));
    for msg in &mut it {
        match msg {
            Err(e) => {
                println!("error: {e}");
                break;
            }
            Ok(LogMsg::ArrowMsg(store, arrow)) => {
                let chunk = Chunk::from_arrow_msg(&arrow)?;
                let steps = chunk.timelines().get(&TimelineName::from("step")).map(|c| {
                    (
                        c.times_raw().first().copied(),
                        c.times_raw().last().copied(),
                    )
                });
                println!(
                    "{:?} {} rows={} steps={steps:?}",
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
    println!(
        "footer: {}",
        it.rrd_manifests().map(|m| !m.is_empty()).unwrap_or(false)
    );
    Ok(())
}
