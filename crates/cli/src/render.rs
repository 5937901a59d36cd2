//! `cocotamp render`: draw a generated household top-down, with the robot, its camera
//! and optionally a planned base path.

use crate::exit;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use world::render::Overlay;
use world::{Config, HouseScene, Household, MotionParams, RobotModel};

/// Arguments of `cocotamp render`.
#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    generate: crate::household::GenerateArgs,
    /// Read the household from this JSON file instead of generating it.
    #[arg(long, conflicts_with_all = ["layout", "seed", "randomized"])]
    household: Option<PathBuf>,
    /// Output image: PNG, or SVG by the extension.
    #[arg(short, long, default_value = "house.png", value_parser = crate::image_path)]
    output: PathBuf,
    /// Robot base as X,Y,THETA (metres, radians); default: the household's start.
    #[arg(long, value_parser = parse_config)]
    robot: Option<Config>,
    /// Also plan (RRT-Connect) and draw a base path from the robot to the goal surface.
    #[arg(long)]
    path_to_goal: bool,
    /// Seed of the motion planner.
    #[arg(long, default_value_t = 0)]
    motion_seed: u64,
}

fn parse_config(s: &str) -> Result<Config, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e}; expected X,Y,THETA"))?;
    match v[..] {
        [x, y, t] => Ok(Config::new(x, y, t)),
        _ => Err(format!("`{s}`: expected three numbers X,Y,THETA")),
    }
}

/// Runs `cocotamp render`.
pub fn run(args: RenderArgs) -> Result<u8> {
    let h = match &args.household {
        Some(path) => {
            let text = crate::output::read(path)?;
            Household::from_json(&text).with_context(|| path.display().to_string())?
        }
        None => args.generate.generate()?,
    };
    let model = RobotModel::default();
    let q = args.robot.unwrap_or_else(|| h.start_config());
    let path = if args.path_to_goal {
        Some(goal_path(&h, &model, q, args.motion_seed)?)
    } else {
        None
    };
    let overlay = Overlay {
        robot: Some((q, q.theta, &model)),
        path: path.as_ref(),
        detects: &[],
    };
    world::render::render_with(&h, &overlay)
        .save(&args.output)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    print!(
        "drew {}: fetch {} to {}",
        args.output.display(),
        h.target,
        h.goal_surface
    );
    match &path {
        Some(p) => println!(
            "; path {:.1} m, {} waypoints, {:.0} s at {} m/s",
            p.length(),
            p.configs.len(),
            p.duration(&model),
            model.linear_speed
        ),
        None => println!(),
    }
    Ok(exit::OK)
}

fn goal_path(h: &Household, model: &RobotModel, q: Config, seed: u64) -> Result<world::Path> {
    let scene = HouseScene::new(h);
    let surf = h
        .surface(&h.goal_surface)
        .context("the goal surface is missing")?;
    let goal = scene
        .approach(model, &surf.name, surf.body.center[0], -1.0, 0.1)
        .context("no approach pose")?;
    let params = MotionParams::default();
    let space = world::motion::BaseSpace {
        scene: &scene,
        model,
        held: None,
        params: &params,
    };
    space
        .plan(q, goal, seed)
        .with_context(|| format!("no base path to {}", surf.name))
}
