//! `fabco`: the FABCO bench. Without a subcommand it runs a short session on the simulated
//! bench; the subcommands collect robot-motion data and train and evaluate the dynamics models.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use fabco_hw::{BenchConfig, RandomMotion, RobotArm, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::{DynamicsKind, DynamicsModel, DynamicsPreset, EpochReport, RobotDataset};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

mod view;

#[derive(Parser, Debug)]
#[command(
    name = "fabco",
    version,
    about = "FABCO bench: feasibility-aware imitation learning from observation"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Bench parameters (TOML); the built-in simulated bench when omitted.
    #[arg(long, global = true)]
    bench: Option<PathBuf>,
    /// Learning backend: auto (wgpu on a hardware GPU, else CPU), cpu or wgpu.
    /// Defaults to $FABCO_BACKEND, else auto.
    #[arg(long, global = true)]
    backend: Option<BackendChoice>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Collect random-motion data on the simulated bench (the paper's pi_track over 5 waypoints).
    Collect(CollectArgs),
    /// Train the inverse and forward dynamics models on collected data.
    TrainDynamics(TrainArgs),
    /// Validation errors of trained dynamics models, per dimension, in mm and degrees.
    EvalDynamics(EvalArgs),
    /// Render the feedback view of a pose sequence to PNG (or an animated turntable).
    Render(RenderArgs),
    /// Run the paper's whole study on the simulated bench: robot data, IDM/FDM, synthetic
    /// participants' demonstrations with and without feedback, the four policies, 30 trials
    /// each; prints and writes Table I, the feasibility comparison, its transition and sigma_w.
    Study(StudyArgs),
    /// A short session on the simulated bench (what runs without a subcommand).
    Demo,
}

#[derive(Args, Debug)]
struct StudyArgs {
    /// paper (the paper's sizes, for a GPU), quick (~15 min on 2 CPU cores), smoke (seconds).
    #[arg(long, default_value = "quick")]
    preset: String,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Participant files (TOML); the four shipped participants when omitted.
    #[arg(long, num_args = 1..)]
    participants: Vec<PathBuf>,
    /// Output folder; default runs/study-<preset>.
    #[arg(long)]
    out: Option<PathBuf>,
    /// sigma_w of the feasibility (paper: 0.15).
    #[arg(long, default_value_t = fabco_learning::feasibility::PAPER_SIGMA_W)]
    sigma_w: f64,
    /// Norm of the feasibility residual: l1 (default) or l2.
    #[arg(long, default_value = "l1")]
    norm: String,
    /// Demonstrations per participant and condition (default: the preset's).
    #[arg(long)]
    demonstrations: Option<usize>,
    /// Trials per method and participant (default: the preset's).
    #[arg(long)]
    trials: Option<usize>,
    /// Retrain the IDM/FDM even when <out>/dynamics holds models made with the same bench,
    /// preset and seed.
    #[arg(long)]
    retrain_dynamics: bool,
    /// Action labels of the policies: idm (the method) or finite-difference (a diagnostic:
    /// the demonstrated velocities themselves, an upper bound no real bench has).
    #[arg(long, default_value = "idm")]
    labels: String,
}

#[derive(Args, Debug)]
struct RenderArgs {
    /// A robot-motion CSV, a pose CSV (x_m,y_m,z_m[,rx_rad,ry_rad,rz_rad],scalar) or a JSON
    /// sequence ({"points": [[x,y,z],...], "scalars": [...], "scalar_name": "..."}).
    input: PathBuf,
    /// Output PNG (an animated PNG with --turntable).
    #[arg(long)]
    out: PathBuf,
    /// Time on the auto-rotation, seconds.
    #[arg(long, default_value_t = 0.0)]
    time: f32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x720")]
    size: String,
    /// Write an animated turntable of this many frames over one rotation.
    #[arg(long)]
    turntable: Option<usize>,
    /// Which trajectory of a robot-motion CSV.
    #[arg(long, default_value_t = 0)]
    trajectory: usize,
    /// Draw the pipette at this step (default: the last).
    #[arg(long)]
    pipette_step: Option<usize>,
    /// Draw orientation axes every this many steps.
    #[arg(long)]
    axes_every: Option<usize>,
    /// MSAA samples (1 or 4).
    #[arg(long, default_value_t = 4)]
    msaa: u32,
}

#[derive(Args, Debug)]
struct PresetArg {
    /// paper (the paper's numbers, for a GPU), quick (minutes on 2 CPU cores), smoke (seconds).
    #[arg(long, default_value = "quick")]
    preset: String,
}

#[derive(Args, Debug)]
struct CollectArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// Output CSV; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of trajectories (default: the preset's).
    #[arg(long)]
    trajectories: Option<usize>,
    /// Seed of the random motion.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(Args, Debug)]
struct TrainArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// Robot-motion CSV; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Output folder of the models; default runs/<preset>/dynamics.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the preset's number of epochs.
    #[arg(long)]
    epochs: Option<usize>,
    /// Seed of the train/validation split.
    #[arg(long, default_value_t = 0)]
    split_seed: u64,
}

#[derive(Args, Debug)]
struct EvalArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// Robot-motion CSV the models were trained on; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Folder of the models; default runs/<preset>/dynamics.
    #[arg(long)]
    models: Option<PathBuf>,
    /// Also write the evaluation as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// How the data was split, stored beside the models so evaluation uses the same split.
#[derive(Debug, Serialize, Deserialize)]
struct SplitInfo {
    validation_fraction: f64,
    seed: u64,
    train_trajectories: usize,
    validation_trajectories: usize,
}

fn main() -> Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let cli = Cli::parse();
    let bench = match &cli.bench {
        Some(p) => BenchConfig::load(p)?,
        None => BenchConfig::default_sim(),
    };
    let backend_choice = match cli.backend {
        Some(b) => b,
        None => backend::choice_from_env()?,
    };
    match cli.command.unwrap_or(Command::Demo) {
        Command::Collect(a) => collect(&bench, &a),
        Command::TrainDynamics(a) => train(&a, backend_choice),
        Command::EvalDynamics(a) => eval(&a, backend_choice),
        Command::Render(a) => render(&bench, &a),
        Command::Study(a) => study(&bench, &a, backend_choice),
        Command::Demo => demo(&bench),
    }
}

fn run_dir(preset: &str) -> PathBuf {
    Path::new("runs").join(preset)
}

/// The robot-motion CSV and the models folder: as given, else under runs/<preset>/.
fn dynamics_paths(
    preset: &DynamicsPreset,
    data: Option<&PathBuf>,
    models: Option<&PathBuf>,
) -> (PathBuf, PathBuf) {
    let dir = run_dir(&preset.name);
    (
        data.cloned().unwrap_or_else(|| dir.join("robot_motion.csv")),
        models.cloned().unwrap_or_else(|| dir.join("dynamics")),
    )
}

fn progress(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>14} [{bar:30}] {pos}/{len} {msg} (elapsed {elapsed}, ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(what.to_owned());
    bar
}

fn collect(bench: &BenchConfig, a: &CollectArgs) -> Result<()> {
    let preset = DynamicsPreset::by_name(&a.preset.preset)?;
    let n = a.trajectories.unwrap_or(preset.trajectories);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| run_dir(&preset.name).join("robot_motion.csv"));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut arm = sim_bench(bench)?;
    println!("collecting {n} random-motion trajectories on the {}", arm.name());
    let bar = progress(n as u64, "collect");
    let motion = RandomMotion::new(bench);
    let data = collect_random_motion(&mut arm, &motion, n, a.seed, &mut |done| {
        bar.set_position(done as u64)
    })?;
    bar.finish();
    data.save_csv(&out)?;
    let samples: usize = data.trajectories.iter().map(|t| t.poses.len()).sum();
    println!(
        "wrote {} trajectories ({samples} samples) to {}",
        data.trajectories.len(),
        out.display()
    );
    Ok(())
}

fn train(a: &TrainArgs, choice: BackendChoice) -> Result<()> {
    let preset = DynamicsPreset::by_name(&a.preset.preset)?;
    let (data_path, out) = dynamics_paths(&preset, a.data.as_ref(), a.out.as_ref());
    let data = RobotDataset::load_csv(&data_path).with_context(|| {
        format!(
            "loading robot-motion data (run `fabco collect --preset {}` first?)",
            preset.name
        )
    })?;
    let (train, val) = data.split(preset.validation_fraction, a.split_seed)?;
    println!(
        "{} trajectories: {} train / {} validation (split by trajectory, seed {})",
        data.trajectories.len(),
        train.len(),
        val.len(),
        a.split_seed
    );
    let selected = backend::select(choice)?;
    println!("backend: {}", selected.description);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for (kind, mut settings) in [
        (DynamicsKind::Idm, preset.idm.clone()),
        (DynamicsKind::Fdm, preset.fdm.clone()),
    ] {
        if let Some(e) = a.epochs {
            settings.train.epochs = e;
        }
        let bar = progress(settings.train.epochs as u64, kind.stem());
        let mut on_epoch = |r: &EpochReport| {
            bar.set_position(r.epoch as u64);
            bar.set_message(format!(
                "train L1 {:.5} val L1 {:.5}{}",
                r.train_loss,
                r.val_loss,
                if r.is_best { " *" } else { "" }
            ));
        };
        let model = DynamicsModel::train(kind, &train, &val, &settings, &selected, &mut on_epoch)?;
        bar.finish();
        model.save(&out)?;
        let h = &model.meta.history;
        println!(
            "{}: best validation L1 {:.5} at epoch {} of {} ({} steps, {:.1} s, {:.1} steps/s) -> {}",
            kind.stem(),
            h.best_val_loss,
            h.best_epoch,
            settings.train.epochs,
            h.steps,
            h.wall_secs,
            h.steps as f64 / h.wall_secs.max(1e-9),
            out.display()
        );
    }
    let split = SplitInfo {
        validation_fraction: preset.validation_fraction,
        seed: a.split_seed,
        train_trajectories: train.len(),
        validation_trajectories: val.len(),
    };
    std::fs::write(out.join("split.json"), serde_json::to_string_pretty(&split)?)?;
    Ok(())
}

fn eval(a: &EvalArgs, choice: BackendChoice) -> Result<()> {
    let preset = DynamicsPreset::by_name(&a.preset.preset)?;
    let (data_path, dir) = dynamics_paths(&preset, a.data.as_ref(), a.models.as_ref());
    let split: SplitInfo = serde_json::from_str(
        &std::fs::read_to_string(dir.join("split.json"))
            .with_context(|| format!("reading {}/split.json", dir.display()))?,
    )?;
    let data = RobotDataset::load_csv(&data_path)?;
    let (train, val) = data.split(split.validation_fraction, split.seed)?;
    if train.len() != split.train_trajectories || val.len() != split.validation_trajectories {
        bail!(
            "{} does not split like the data the models were trained on ({} / {} trajectories, expected {} / {})",
            data_path.display(),
            train.len(),
            val.len(),
            split.train_trajectories,
            split.validation_trajectories
        );
    }
    let selected = backend::select(choice)?;
    let mut evals = Vec::new();
    for kind in [DynamicsKind::Idm, DynamicsKind::Fdm] {
        let model = DynamicsModel::load(&dir, kind, &selected.device)?;
        let e = model.evaluate(&val)?;
        let (unit_t, unit_r, what) = match kind {
            DynamicsKind::Idm => ("mm/s", "deg/s", "action"),
            DynamicsKind::Fdm => ("mm", "deg", "next pose"),
        };
        println!(
            "\n{} on {} validation trajectories ({} rows): {what} error",
            kind.stem().to_uppercase(),
            val.len(),
            e.rows
        );
        println!(
            "{:>10} {:>12} {:>12} {:>14}",
            "dim", "L1 (norm.)", "MAE", "mean |ref|"
        );
        let names = match kind {
            DynamicsKind::Idm => ["vx", "vy", "vz", "wx", "wy", "wz"],
            DynamicsKind::Fdm => ["x", "y", "z", "rx", "ry", "rz"],
        };
        let mae = e.mae_mm_deg();
        let reference = e.reference_mm_deg();
        for k in 0..6 {
            let unit = if k < 3 { unit_t } else { unit_r };
            println!(
                "{:>10} {:>12.5} {:>8.3} {unit:<5} {:>8.3} {unit}",
                names[k], e.l1_normalized[k], mae[k], reference[k]
            );
        }
        evals.push(e);
    }
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&evals)?)?;
    }
    Ok(())
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("size `{s}` is not WIDTHxHEIGHT"))?;
    let w: u32 = w.trim().parse().with_context(|| format!("width in `{s}`"))?;
    let h: u32 = h.trim().parse().with_context(|| format!("height in `{s}`"))?;
    if w == 0 || h == 0 {
        bail!("size `{s}` must be positive");
    }
    Ok((w, h))
}

fn render(bench: &BenchConfig, a: &RenderArgs) -> Result<()> {
    use fabco_render::{OffscreenTarget, OrbitCamera, RenderContext, Renderer, export};
    if ![1, 4].contains(&a.msaa) {
        bail!("--msaa must be 1 or 4, got {}", a.msaa);
    }
    let (w, h) = parse_size(&a.size)?;
    let seq = view::ScalarSequence::load(&a.input, a.trajectory, bench)?;
    let opts = view::ViewOptions {
        pipette_step: a.pipette_step,
        axes_every: a.axes_every,
    };
    let scene = view::feedback_scene(bench, &seq, &[], opts);
    let bounds = scene.bounds().context("nothing to draw")?;
    let camera = OrbitCamera::framing(&bounds, w as f32 / h as f32);
    let ctx = RenderContext::headless()?;
    let renderer = Renderer::new(&ctx.device, fabco_render::offscreen::OFFSCREEN_FORMAT, a.msaa);
    let target = OffscreenTarget::new(&ctx.device, w, h, a.msaa)?;
    match a.turntable {
        None => {
            let img = target.render(&ctx, &renderer, &scene, &camera, a.time)?;
            export::save_png(&img, &a.out)?;
            println!(
                "wrote {} ({w}x{h}, t = {} s, {} poses) on {}",
                a.out.display(),
                a.time,
                seq.positions_m.len(),
                ctx.adapter_info.name
            );
        }
        Some(0) => bail!("--turntable needs at least one frame"),
        Some(n) => {
            let period_secs = std::f32::consts::TAU / camera.spin_radps;
            let frame_secs = period_secs / n as f32;
            let frames = (0..n)
                .map(|k| target.render(&ctx, &renderer, &scene, &camera, a.time + k as f32 * frame_secs))
                .collect::<Result<Vec<_>, _>>()?;
            export::save_apng(&frames, frame_secs, &a.out)?;
            println!(
                "wrote {} ({n}-frame turntable, {w}x{h}, {frame_secs:.2} s per frame)",
                a.out.display()
            );
        }
    }
    Ok(())
}

fn demo(bench: &BenchConfig) -> Result<()> {
    let mut arm = sim_bench(bench)?;
    println!(
        "FABCO bench: {} (control period {} s)",
        arm.name(),
        arm.control_period_secs()
    );
    let motion = RandomMotion::new(bench);
    let data = collect_random_motion(&mut arm, &motion, 3, 0, &mut |_| {})?;
    for (i, t) in data.trajectories.iter().enumerate() {
        let path_m: f64 = t
            .poses
            .windows(2)
            .map(|w| {
                ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2))
                    .sqrt()
            })
            .sum();
        println!(
            "random trajectory {i}: {} samples, path {:.0} mm",
            t.poses.len(),
            path_m * 1000.0
        );
    }
    println!(
        "\nnext: fabco study --preset smoke   (the whole paper in seconds; --preset quick: ~12 min)\n      fabco collect --preset quick && fabco train-dynamics --preset quick && fabco eval-dynamics --preset quick"
    );
    Ok(())
}

fn study(bench: &BenchConfig, a: &StudyArgs, choice: BackendChoice) -> Result<()> {
    use fabco_hw::sim::ParticipantConfig;
    use fabco_learning::feasibility::{FeasibilitySettings, ResidualNorm};
    use fabco_learning::study::StudyEvent;
    use fabco_learning::{StudyConfig, StudyPreset, run_study};

    let mut preset = StudyPreset::by_name(&a.preset)?;
    if let Some(n) = a.demonstrations {
        preset.demonstrations_per_condition = n;
    }
    if let Some(n) = a.trials {
        preset.trials = n;
    }
    let participants = if a.participants.is_empty() {
        ParticipantConfig::shipped()
    } else {
        a.participants
            .iter()
            .map(|p| ParticipantConfig::load(p))
            .collect::<Result<Vec<_>, _>>()?
    };
    let feasibility = FeasibilitySettings {
        sigma_w: a.sigma_w,
        norm: a.norm.parse::<ResidualNorm>()?,
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(format!("study-{}", preset.name)));
    let backend = backend::select(choice)?;
    let dynamics_dir = out.join("dynamics");
    if a.retrain_dynamics && dynamics_dir.exists() {
        std::fs::remove_dir_all(&dynamics_dir)
            .with_context(|| format!("removing {}", dynamics_dir.display()))?;
    }
    let cfg = StudyConfig {
        preset,
        seed: a.seed,
        participants,
        feasibility,
        dynamics_cache: Some(dynamics_dir),
        labels: a.labels.parse()?,
    };
    let bar = progress(1, "study");
    let mut current = String::new();
    let results = run_study(bench, &cfg, &backend, &mut |e| match e {
        StudyEvent::Stage(s) => {
            if bar.is_hidden() {
                eprintln!("== {s}");
            } else {
                bar.println(format!("== {s}"));
            }
            bar.set_message(s);
        }
        StudyEvent::Epoch { what, epoch, epochs } => {
            if what != current {
                current.clone_from(&what);
                bar.set_prefix(what);
                bar.set_length(epochs as u64);
            }
            bar.set_position(epoch as u64);
        }
        StudyEvent::Demonstration {
            participant,
            feedback,
            index,
            mean_w,
        } => {
            bar.set_message(format!(
                "{participant} {} #{index}: mean w {mean_w:.3}",
                if feedback { "with FB" } else { "without FB" }
            ));
        }
        StudyEvent::Rejected { participant, reason } => {
            log::info!("{participant}: {reason}");
        }
    })?;
    bar.finish_and_clear();
    println!("{}", results.markdown());
    let written = results
        .write(&out)
        .with_context(|| format!("writing the study to {}", out.display()))?;
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
