//! `larson scenes`.

use std::process::ExitCode;

use larson::physics::scenes::SCENES;

use crate::cli::ScenesArgs;

pub fn scenes(args: ScenesArgs) -> anyhow::Result<ExitCode> {
    if args.json {
        out!("{}", serde_json::to_string_pretty(&SCENES)?);
        return Ok(ExitCode::SUCCESS);
    }
    for s in SCENES {
        let times: Vec<String> = s.times_tff.iter().map(|t| format!("{t}")).collect();
        let seeds: Vec<String> = s.seeds.iter().map(|t| t.to_string()).collect();
        out!(
            "{}: N = {}, alpha = {}, beta = {}, M/M_J = {:.1}, k = {} neighbour(s), t = {} t_ff, seed {}",
            s.name,
            s.n,
            s.alpha,
            s.beta,
            (2.0 * s.alpha).powf(-1.5),
            s.neighbours,
            times.join(", "),
            seeds.join(" / "),
        );
        out!("    the paper saw: {}", s.paper_saw);
    }
    Ok(ExitCode::SUCCESS)
}
