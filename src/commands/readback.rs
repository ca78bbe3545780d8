//! `larson events` and `larson inspect`: what a recording holds.

use std::process::ExitCode;

use larson::physics::events::Event;
use larson::record::Recording;

use crate::cli::{EventKind, EventsArgs, InspectArgs, SpectrumArgs};

fn warn_if_truncated(rec: &Recording) {
    if !rec.complete {
        note!(
            "warning: {}: {}; showing {} steps to t = {:.4} t_ff",
            rec.path.display(),
            rec.problem.as_deref().unwrap_or("incomplete"),
            rec.steps.len(),
            rec.steps.last().map_or(0.0, |s| s.time_tff)
        );
    }
}

pub fn events(args: EventsArgs) -> anyhow::Result<ExitCode> {
    let rec = Recording::open(&args.file)?;
    warn_if_truncated(&rec);
    let chosen: Vec<&Event> = rec
        .events
        .iter()
        .filter(|e| match args.kind {
            None => true,
            Some(EventKind::Merge) => matches!(e, Event::Merge(_)),
            Some(EventKind::Formed) => matches!(e, Event::Formed(_)),
        })
        .collect();
    if args.json {
        out!("{}", serde_json::to_string_pretty(&chosen)?);
        return Ok(ExitCode::SUCCESS);
    }
    // Times in full (they round-trip: pasted into --at they give the step);
    // --step takes the step number itself.
    out!(
        "{:>7} {:<20}  {:<6}  ids and masses",
        "step",
        "t/t_ff",
        "kind"
    );
    for e in chosen {
        let what = match e {
            Event::Merge(m) => format!(
                "{} (m = {:.4}) + {} (m = {:.4}) -> {} particles",
                m.survivor, m.survivor_mass, m.absorbed, m.absorbed_mass, m.particles
            ),
            Event::Formed(f) => format!(
                "{} formed with {} particles (m = {:.4})",
                f.id, f.particles, f.mass
            ),
        };
        out!(
            "{:>7} {:<20}  {:<6}  {what}",
            e.step(),
            e.time_tff(),
            e.kind()
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn inspect(args: InspectArgs) -> anyhow::Result<ExitCode> {
    let rec = Recording::open(&args.file)?;
    warn_if_truncated(&rec);
    let view = match args.step {
        Some(step) => rec.inspect_step(step)?,
        None => rec.inspect(
            args.at
                .unwrap_or_else(|| rec.steps.last().map_or(0.0, |s| s.time_tff)),
        )?,
    };
    if args.json {
        out!("{}", serde_json::to_string_pretty(&view)?);
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(p) = &view.params {
        let (q, c) = (&p.params, &p.calibration);
        out!(
            "{}: N = {}, alpha = {}, beta = {}, k = {}, seed {}, Q = {}, r_c = {}, min particles {} (larson {})",
            p.label, c.n, q.alpha, q.beta, q.neighbours, q.seed, q.q, q.capture_radius, q.min_particles, p.larson_version
        );
        out!(
            "realised alpha = {:.4}, beta = {:.4}; C^2 = {:.4e} (factor {}), C/c = {:.3}; {:.2} neighbours per particle",
            c.alpha, c.beta, c.c2, c.pressure_calibration, c.c_over_sound_speed, c.mean_neighbours
        );
    }
    out!(
        "at t = {} t_ff (step {}{}): {} objects, largest share {:.3}; {} gas particles, {} merged bodies",
        view.time_tff,
        view.step,
        match args.step {
            Some(_) => String::new(),
            None => format!(", requested {}", view.requested_tff),
        },
        view.object_count,
        view.largest_share,
        view.gas,
        view.merged_bodies
    );
    super::print::objects(
        view.objects
            .iter()
            .map(|o| (o.id, o.particles, o.mass_share, &o.position)),
    )?;
    for w in &view.warnings {
        out!("recorded warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn spectrum(args: SpectrumArgs) -> anyhow::Result<ExitCode> {
    use larson::analysis::spectrum::{power_law_masses, spectrum};
    // Every merged body's particle count, and each gas particle as a 1.
    let mut counts: Vec<u32> = Vec::new();
    let mut steps = Vec::new();
    for path in &args.files {
        let rec = Recording::open(path)?;
        warn_if_truncated(&rec);
        let step = match args.at {
            Some(t) => rec.at(t)?,
            None => rec.steps.last().expect("an opened recording holds a step"),
        };
        counts.extend(std::iter::repeat_n(1, step.gas));
        counts.extend(step.bodies.iter().map(|b| b.particles));
        steps.push(serde_json::json!({
            "file": path.display().to_string(),
            "step": step.step,
            "time_tff": step.time_tff,
        }));
    }
    let s = spectrum(&counts, args.fit_from);
    let fitted_bins: Vec<u64> = s
        .bins
        .iter()
        .filter(|b| b.from >= args.fit_from.next_power_of_two())
        .map(|b| b.particles)
        .collect();
    let first_bin = args.fit_from.next_power_of_two().trailing_zeros();
    let at_x = |x: f64| power_law_masses(x, first_bin, &fitted_bins);
    if args.json {
        let mut json = serde_json::to_value(&s)?;
        json["recordings"] = serde_json::Value::Array(steps);
        if let Some(x) = s.exponent {
            json["power_law_masses"] = serde_json::to_value(at_x(x))?;
        }
        json["x1_masses"] = serde_json::to_value(at_x(1.0))?;
        out!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(ExitCode::SUCCESS);
    }
    out!(
        "{} recording(s), {} bodies (gas particles count as 1)",
        args.files.len(),
        counts.len()
    );
    out!("{:>11} {:>8} {:>10}", "particles", "objects", "mass");
    for b in &s.bins {
        out!(
            "{:>5}–{:<5} {:>8} {:>10}",
            b.from,
            b.to,
            b.objects,
            b.particles
        );
    }
    match (s.exponent, s.exponent_error) {
        (Some(x), Some(e)) => {
            out!(
                "power law dN/dlog m ~ m^-x from {} particles: x = {x:.2} ± {e:.2} ({} objects, maximum likelihood)",
                s.fit_from, s.fitted
            );
            let show = |v: Vec<f64>| {
                v.iter()
                    .map(|m| format!("{m:.0}"))
                    .collect::<Vec<_>>()
                    .join(" / ")
            };
            out!(
                "mass per bin from {} up: observed {}; x = {x:.2} predicts {}; x = 1 predicts {}",
                1u32 << first_bin,
                fitted_bins
                    .iter()
                    .map(|m| m.to_string())
                    .collect::<Vec<_>>()
                    .join(" / "),
                show(at_x(x)),
                show(at_x(1.0))
            );
        }
        _ => out!(
            "power law: not fitted (fewer than two objects of {} or more particles)",
            s.fit_from
        ),
    }
    Ok(ExitCode::SUCCESS)
}
