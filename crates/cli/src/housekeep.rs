//! `cocotamp housekeep`: the Housekeep placement values of an object.

use crate::exit;
use anyhow::{bail, Result};
use clap::Args;
use world::Housekeep;

/// Arguments of `cocotamp housekeep`.
#[derive(Args)]
pub struct HousekeepArgs {
    /// Object type, e.g. `toaster`.
    object: String,
    /// Room type, e.g. `kitchen`; without it, the best receptacle of every room.
    #[arg(long)]
    room: Option<String>,
    /// How many receptacles to show.
    #[arg(long, default_value_t = 10)]
    top: usize,
}

/// Runs `cocotamp housekeep`.
pub fn run(args: HousekeepArgs) -> Result<u8> {
    let h = Housekeep::embedded();
    if !h.objects().contains(&args.object.as_str()) {
        bail!(
            "unknown object `{}`: {}the Housekeep data has {} object types (e.g. toaster, apple, laptop)",
            args.object,
            cocotamp::did_you_mean(&args.object, &h.objects()),
            h.objects().len()
        );
    }
    match &args.room {
        Some(room) => {
            if !h.rooms().any(|r| r == room) {
                let rooms: Vec<&str> = h.rooms().collect();
                bail!(
                    "unknown room `{room}`: {}expected one of {}",
                    cocotamp::did_you_mean(room, &rooms),
                    rooms.join(", ")
                );
            }
            println!("{} in {room}: p(receptacle | room, object), score S over 10 annotators, implausible votes", args.object);
            for (rec, p) in h
                .surface_distribution(room, &args.object)
                .into_iter()
                .take(args.top)
            {
                let e = h.entry(room, rec, &args.object).expect("listed");
                println!(
                    "  {rec:16} p = {p:.3}   S = {:4}   implausible {}/10",
                    e.score, e.implausible
                );
            }
            let dropped: Vec<&str> = h
                .receptacles(room)
                .filter(|r| h.entry(room, r, &args.object).is_some_and(|e| e.dropped))
                .collect();
            if !dropped.is_empty() {
                println!(
                    "  dropped (more than half implausible): {}",
                    dropped.join(", ")
                );
            }
        }
        None => {
            println!(
                "{}: the most likely receptacle in each room type",
                args.object
            );
            for room in h.rooms() {
                if let Some((rec, p)) = h.surface_distribution(room, &args.object).first() {
                    println!("  {room:16} {rec:16} p = {p:.3}");
                }
            }
        }
    }
    Ok(exit::OK)
}
