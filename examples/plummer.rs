//! Writes a Plummer sphere (Hénon units) as an IC file for
//! `larson run --ic` and `larson bench precision --ic`:
//!
//!   cargo run --example plummer -- N SEED OUT.csv

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [n, seed, out] = args.as_slice() else {
        anyhow::bail!("usage: plummer N SEED OUT.csv");
    };
    let n: usize = n
        .parse()
        .map_err(|_| anyhow::anyhow!("N = {n} is not accepted: an integer >= 2"))?;
    anyhow::ensure!(n >= 2, "N = {n} is not accepted: an integer >= 2");
    let seed: u64 = seed
        .parse()
        .map_err(|_| anyhow::anyhow!("SEED = {seed} is not accepted: an unsigned integer"))?;
    let bodies = larson::physics::initial::plummer(n, seed);
    larson::physics::initial::write_csv(&PathBuf::from(out), &bodies)?;
    println!("wrote {out}: {n} bodies, Plummer sphere, Hénon units, seed {seed}");
    Ok(())
}
