//! `cocotamp run`: one episode of the CoCo-TAMP agent in a generated household, with
//! a readable trace, a JSON-lines record and a final top-down image.

use crate::exit;
use crate::llm::BackendArgs;
use agent::executive::EpisodeRecord;
use anyhow::{Context, Result};
use clap::Args;
use cocotamp::{
    advise, base_params, episode_watched, parse_method, Advice, Line, Method, ModelPool, Settings,
};
use std::io::Write;
use std::path::PathBuf;
use world::Household;

/// Arguments of `cocotamp run`.
#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    generate: crate::household::GenerateArgs,
    /// A scripted household instead of a generated one: appendix-k (the CoCo-TAMP
    /// paper's real-world experiment: fetch the apple hidden behind two boxes on the kitchen
    /// table to the coffee table).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(world::scenario::SCENARIOS))]
    scenario: Option<String>,
    /// The method.
    #[arg(long, default_value = "mcqa+co-model", value_parser = parse_method)]
    method: Method,
    /// Seed of the episode (belief, samplers, detector noise).
    #[arg(long, default_value_t = 0)]
    episode_seed: u64,
    /// Append the episode record (one JSON line) to this file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Draw the final state and the robot's path (PNG or SVG).
    #[arg(long, value_parser = crate::image_path)]
    render: Option<PathBuf>,
    /// Replan cap (default: the setup's, 100 realistic, 300 paper).
    #[arg(long)]
    max_replans: Option<usize>,
    /// Pose particles per surface kept in each step's belief (for `cocotamp view`).
    #[arg(long, default_value_t = 40)]
    snapshot_particles: usize,
    /// Change an episode parameter, by its name in the record (repeatable), e.g.
    /// `--set belief.detect_cost_base=10 --set sim.robot.linear_speed=0.5`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// The co-location model's offset for the embedder (the cosine that maps to no
    /// co-location), instead of calibrating it on 30 object types' descriptions (a
    /// study file keeps the one it used under `[colocation]`).
    #[arg(long, value_parser = offset)]
    colocation_offset: Option<f64>,
    /// Print the episode's record (one JSON line, as `--record` writes it) on standard
    /// output, and the steps and summary on standard error.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    backend: BackendArgs,
}

/// A cosine offset: a number from -1 to 1.
fn offset(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| (-1.0..=1.0).contains(v))
        .ok_or_else(|| format!("`{s}`: an offset is a cosine, a number from -1 to 1"))
}

/// Runs `cocotamp run`.
pub fn run(args: RunArgs) -> Result<u8> {
    if args.json {
        crate::say::human_to_stderr();
    }
    let mut overrides = experiments::Overrides::default();
    for a in &args.set {
        overrides.set(a)?;
    }
    let setup = args.generate.setup;
    let base = base_params(setup, &overrides)?;
    let h = match &args.scenario {
        Some(name) => world::scenario::by_name(name).expect("checked by clap"),
        None => args.generate.generate()?,
    };
    crate::human!(
        "{}: fetch {} to {} with {}",
        match &args.scenario {
            Some(name) => format!("scenario {name}"),
            None => format!("{} seed {}", h.params.layout, h.params.seed),
        },
        h.target,
        h.goal_surface,
        args.method.name
    );
    let (advice, model) = advice_for(&args, &h)?;
    print_prior(&h, &cocotamp::initial_belief(&h, &args.method, &advice));
    let settings = Settings {
        seed: args.episode_seed,
        max_replans: args.max_replans.unwrap_or(setup.max_replans()),
        snapshot_particles: args.snapshot_particles,
        base,
    };
    let mut shown = 0;
    let mut show = |s: &agent::executive::StepRecord| {
        shown += 1;
        print_step(shown, s);
        if crate::say::verbose() {
            print_step_detail(&h, s);
        }
    };
    let played = episode_watched(
        &h,
        &args.method,
        &settings,
        &advice,
        model.as_ref(),
        Some(&mut show),
    );
    let (r, end) = (&played.record, &played.end);
    print_summary(r);
    let scenario = args.scenario.as_deref();
    let line = Line::new(&h, setup, scenario, &args.method, &advice, &played);
    if let Some(path) = &args.record {
        append_line(path, &line)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&line)?);
    }
    if let Some(path) = &args.render {
        draw(end, r, path)?;
    }
    Ok(if r.success {
        exit::OK
    } else {
        exit::EPISODE_FAILED
    })
}

/// The method's advice on `h` and the model its LGBU consults (none for a method
/// without a language model).
fn advice_for(args: &RunArgs, h: &Household) -> Result<(Advice, Option<ModelPool>)> {
    if !args.method.needs_llm() {
        return Ok((Advice::default(), None));
    }
    crate::note!(
        "asking {} for {} (minutes on one thread; cached answers replay at once)",
        args.backend.describe(),
        if args.method.colocation {
            "the prior and the co-location strengths"
        } else {
            "the prior"
        }
    );
    let mut model = crate::say::watched_model(|| args.backend.language_model())?;
    let mut embedder = args.backend.embedder()?;
    let reading = args.backend.spec().resolve(cocotamp::PriorReading::Auto);
    let colocation = args
        .colocation_offset
        .map(|offset| experiments::Colocation {
            embedder: embedder.model_id(),
            offset,
        });
    let advice = advise(
        h,
        &[&args.method],
        reading,
        &mut model,
        embedder.as_mut(),
        colocation.as_ref(),
    )?;
    Ok((advice, Some(ModelPool::one(model.into_inner()))))
}

/// The prior, most likely rooms first, each with its surfaces most likely first.
fn print_prior(h: &Household, p: &agent::executive::Priors) {
    let uniform = agent::executive::Priors::uniform(h);
    if *p == uniform {
        crate::human!("prior: uniform");
        return;
    }
    let mut rooms: Vec<usize> = (0..h.rooms.len()).collect();
    rooms.sort_by(|&a, &b| p.rooms[b].total_cmp(&p.rooms[a]));
    crate::human!("prior (normalised: the room, then each surface within it):");
    let total: f64 = p.rooms.iter().sum();
    for ri in rooms {
        let r = &h.rooms[ri];
        let within: f64 = p.surfaces[ri].iter().sum();
        let mut s: Vec<usize> = (0..r.surfaces.len()).collect();
        s.sort_by(|&a, &b| p.surfaces[ri][b].total_cmp(&p.surfaces[ri][a]));
        let shown: Vec<String> = s
            .iter()
            .map(|&si| format!("{} {:.2}", r.surfaces[si].kind, p.surfaces[ri][si] / within))
            .collect();
        crate::human!(
            "  {:14} {:.2}: {}",
            r.name,
            p.rooms[ri] / total,
            shown.join(", ")
        );
    }
}

/// One step, numbered from 1.
fn print_step(i: usize, s: &agent::executive::StepRecord) {
    crate::human!("{i:3}. {:9} {}  [{:.1} s]", s.action, s.detail, s.duration);
}

/// What `-v` adds to a step: the robot's pose, the look, the objects seen, the
/// co-location factors applied and the belief's three likeliest surfaces.
fn print_step_detail(h: &Household, s: &agent::executive::StepRecord) {
    let [x, y, th] = s.config;
    crate::detail!("     pose ({x:.2}, {y:.2}, {th:.2} rad)");
    if let Some((surface, [lx, ly, lz])) = &s.look {
        crate::detail!("     looked at {surface} around ({lx:.2}, {ly:.2}, {lz:.2})");
    }
    if !s.seen.is_empty() {
        crate::detail!("     saw {}", s.seen.join(", "));
    }
    for (class, f) in &s.factors {
        crate::detail!("     co-location strength of {class}: {f:.3}");
    }
    if let Some(b) = &s.belief {
        let mut all: Vec<(f64, &str)> = Vec::new();
        for (r, room) in h.rooms.iter().enumerate() {
            for (k, surface) in room.surfaces.iter().enumerate() {
                let p = b.rooms.get(r).copied().unwrap_or(0.0)
                    * b.surfaces
                        .get(r)
                        .and_then(|v| v.get(k))
                        .copied()
                        .unwrap_or(0.0);
                all.push((p, surface.name.as_str()));
            }
        }
        all.sort_by(|a, b| b.0.total_cmp(&a.0));
        let top: Vec<String> = all
            .iter()
            .take(3)
            .map(|(p, n)| format!("{n} {p:.3}"))
            .collect();
        crate::detail!("     belief: {}", top.join(", "));
    }
}

/// The episode's summary line.
fn print_summary(r: &EpisodeRecord) {
    crate::human!(
        "{}: {} detects, {} replans, planning {:.2} s, execution {:.0} s (simulated), {:.1} m driven{}",
        if r.success { "success" } else { "failure" },
        r.detects,
        r.replans,
        r.planning_time,
        r.execution_time,
        r.base_distance,
        r.failure.as_deref().map(|f| format!(" — {f}")).unwrap_or_default()
    );
}

/// Appends `line` as one JSON line to the file at `path`.
fn append_line(path: &std::path::Path, line: &Line<'_>) -> Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    writeln!(f, "{}", serde_json::to_string(line)?)?;
    Ok(())
}

/// Draws the final state and the robot's track.
pub fn draw(h: &Household, r: &EpisodeRecord, path: &std::path::Path) -> Result<()> {
    let model = world::RobotModel::default();
    let track = world::Path {
        configs: r
            .track
            .iter()
            .map(|q| world::Config::new(q[0], q[1], q[2]))
            .collect(),
    };
    let end = track
        .configs
        .last()
        .copied()
        .unwrap_or_else(|| h.start_config());
    let detects: Vec<[f64; 2]> = r
        .steps
        .iter()
        .filter(|s| s.action == "detect")
        .map(|s| [s.config[0], s.config[1]])
        .collect();
    let overlay = world::render::Overlay {
        robot: Some((end, end.theta, &model)),
        path: Some(&track),
        detects: &detects,
    };
    world::render::render_with(h, &overlay)
        .save(path)
        .with_context(|| format!("cannot write {}", path.display()))
}
