//! `needlesteer replay FILE`: replay a link journal (`headless --journal`, or a linked app
//! session's `link.jsonl.gz`) through the controller side with no connection, check that every
//! command it sends equals the one the live run sent, and print what the run did.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use serde_json::json;

use crate::events::{Event, Trace};
use crate::link::journal::read_journal;
use crate::link::{LinkRecord, LinkedRun, NeedleCommand};

/// Arguments of `replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The journal (JSON lines, gzip-compressed when it starts with gzip's magic bytes).
    pub journal: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn bits(c: &NeedleCommand) -> (u64, u64, u64) {
    (c.seq, c.speed.to_bits(), c.roll.to_bits())
}

/// Run `replay`.
pub fn replay(args: ReplayArgs) -> Result<()> {
    let records = read_journal(&args.journal).map_err(anyhow::Error::msg)?;
    let Some(LinkRecord::Started {
        scenario, resume, ..
    }) = records.first()
    else {
        bail!(
            "{}: not a link journal (its first record is not `started`)",
            args.journal.display()
        );
    };
    let mut run = LinkedRun::replayer(scenario, *resume);
    let mut trace = Trace::default();
    let mut recorded = Vec::new();
    let mut replayed = Vec::new();
    for r in &records {
        if let LinkRecord::Sent { command, .. } = r {
            recorded.push(bits(command));
        }
        replayed.extend(run.replay(r, &mut trace).iter().map(bits));
    }
    // A run ends with a finish (the target depth, the time limit, a stop from outside) or a
    // stop of the motion (the app's run left): a journal that holds neither was cut short.
    let complete = run.finish().is_some()
        || matches!(
            records.last(),
            Some(LinkRecord::StopMotion { .. } | LinkRecord::Halt { .. })
        );
    // A journal cut short may end between an input and the command it caused: the replay's
    // commands past the last one recorded are not a difference then.
    let cut_after_input = !complete && replayed.len() > recorded.len();
    let first_difference = recorded
        .iter()
        .zip(&replayed)
        .position(|(a, b)| a != b)
        .or((recorded.len() != replayed.len() && !cut_after_input)
            .then(|| recorded.len().min(replayed.len())));
    let flips = run.steering().flips();
    let final_error = run
        .last_sample()
        .map(|s| s.position.y - scenario.target.deflection);
    let alarms = trace
        .events
        .iter()
        .filter(|e| matches!(e, Event::Alarm { .. }))
        .count();
    if args.json {
        println!(
            "{}",
            json!({
                "scenario": scenario.name,
                "records": records.len(),
                "duration_s": records.iter().map(LinkRecord::time).fold(0.0, f64::max),
                "commands_recorded": recorded.len(),
                "commands_replayed": replayed.len(),
                "commands_past_the_end": if cut_after_input {
                    replayed.len() - recorded.len()
                } else {
                    0
                },
                "first_difference": first_difference,
                "complete": complete,
                "finish": run.finish(),
                "rotations": flips,
                "alarms": alarms,
                "final_measured_error_mm": final_error,
            })
        );
    } else {
        for e in &trace.events {
            if !matches!(e, Event::Dropout { .. }) {
                eprintln!("  {}", e.describe());
            }
        }
        eprintln!(
            "replay of {} ({} records, {:.1} s): {} rotations, {} alarms, measured error {} mm; {} of {} commands replayed{}",
            scenario.name,
            records.len(),
            records.iter().map(LinkRecord::time).fold(0.0, f64::max),
            flips,
            alarms,
            final_error.map_or("?".into(), |e| format!("{e:+.3}")),
            if cut_after_input {
                recorded.len()
            } else {
                replayed.len()
            },
            recorded.len(),
            match first_difference {
                None if cut_after_input => format!(
                    ", all equal to the live run's ({} more past the journal's end)",
                    replayed.len() - recorded.len()
                ),
                None => ", all equal to the live run's".to_string(),
                Some(i) => format!(", the first difference at command {}", i + 1),
            }
        );
    }
    if !complete {
        eprintln!(
            "warning: {} ends before the run did (no finish, no stop: cut short by a crash or a \
             full disk?); the replay covers the {:.1} s it holds",
            args.journal.display(),
            records.iter().map(LinkRecord::time).fold(0.0, f64::max)
        );
    }
    if let Some(i) = first_difference {
        bail!(
            "the replay differs from the live run at command {}: was the journal written by another version of needlesteer?",
            i + 1
        );
    }
    Ok(())
}
