//! The command line: every clap type in one place. Without a subcommand `fabco` opens the app.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use fabco_learning::backend::BackendChoice;

/// `fabco`.
#[derive(Parser, Debug)]
#[command(
    name = "fabco",
    version,
    about = "FABCO bench: feasibility-aware imitation learning from observation",
    long_about = "FABCO bench: feasibility-aware imitation learning from observation.\n\nWithout a subcommand it opens the bench app (a window). For headless work use the subcommands, e.g. `fabco study --preset smoke`."
)]
pub struct Cli {
    /// What to do (default: open the app).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Bench parameters (TOML); the built-in simulated bench when omitted.
    #[arg(long, global = true)]
    pub bench: Option<PathBuf>,
    /// Learning backend: auto (wgpu on a hardware GPU, else CPU), cpu or wgpu.
    /// Defaults to $FABCO_BACKEND, else auto.
    #[arg(long, global = true)]
    pub backend: Option<BackendChoice>,
    /// The study store (SQLite); default: the user's data folder (fabco/study.sqlite3).
    #[arg(long, global = true)]
    pub store: Option<PathBuf>,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the bench app (what runs without a subcommand).
    App(AppArgs),
    /// Collect random-motion data on the bench's arm (the paper's pi_track over 5 waypoints; on a
    /// UR5e after the operator's go at the terminal).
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
    /// The weighting experiment. `weighting`: the controlled dose-response experiment (habits
    /// injected into a share of the demonstrations; arms unweighted, weighted by w, oracle,
    /// shuffled, dropped; intervals over seeds; report.md, a figure, CSVs). `merge`: join the
    /// cells of folders run apart (`--cell K`). `detect`: how well w finds each injected habit
    /// (the wrist past its limit, the hand out of the workspace, a jump, a flick above the
    /// acceleration limit, a feasible pause) in one phase: mean w of the tagged and the clean
    /// rows and the AUROC.
    Experiment(ExperimentArgs),
    /// A short text session on the simulated bench (no window).
    Demo,
    /// The results of the study store (the global --store), headless: Table I from the newest
    /// evaluation, feasibility with and without feedback, the feasibility transition and the
    /// trajectory figures, and the NASA-TLX workload table (mean ± SD per subscale and
    /// condition, raw and weighted TLX, paired t and Wilcoxon signed-rank tests), as Markdown,
    /// CSV and PNG files in --out.
    Report(ReportArgs),
    /// The UR5e's digital twin on loopback: an RTDE server, the script port and the dashboard
    /// server, backed by the simulated arm, until interrupted. A bench TOML with
    /// `[robot] kind = "ur5e"` and its ports drives it through the real driver.
    Twin(TwinArgs),
    /// Export to the ecosystem: `lerobot` writes the store's demonstrations as a LeRobot v3
    /// dataset with per-frame feasibility; `model` writes an IDM, FDM or policy as safetensors
    /// in PyTorch's layout with its metadata.
    Export(ExportArgs),
    /// Import from the ecosystem: `lerobot` reads a LeRobot v3 dataset into the store (the
    /// global --store), keeping its w or scoring it with the given IDM/FDM.
    Import(ImportArgs),
    /// Connect to every part of the bench the configuration names (arm, motion capture,
    /// gripper, finger encoder), read for a while and report each; non-zero when one fails.
    CheckBench(CheckBenchArgs),
    /// Rewrite model-set folders of the older conventions (`provenance.json`, `split.json`,
    /// `study_dynamics_key.json` beside the models) as one `model_set.json`. Older folders are
    /// read as they are; this only tidies them.
    UpgradeModels(UpgradeModelsArgs),
    /// Measure this machine for the GPU check (scripts/gpu/check.sh): the adapter wgpu picks,
    /// the paper IDM's and the policy's training steps per second on wgpu and on the CPU, the
    /// feedback view's frame time offscreen at 1280x720 full quality, and the reference images
    /// redrawn and compared with the goldens. Each step's failure is reported, the rest go on.
    GpuCheck(GpuCheckArgs),
    /// Print the manual's CLI reference (Markdown) from these definitions (`fabco
    /// cli-reference > docs/book/src/cli-reference.md`).
    #[command(hide = true)]
    CliReference,
    /// Accept synthetic demonstrations into a store one by one, printing each acknowledged
    /// id (the durability test kills it).
    #[command(hide = true)]
    StoreSoak(StoreSoakArgs),
    /// Answer a NASA-TLX questionnaire item by item, printing each committed item and pausing
    /// between them (the durability test kills it mid-questionnaire).
    #[command(hide = true)]
    TlxSoak(TlxSoakArgs),
}

/// `fabco gpu-check`.
#[derive(Args, Debug)]
pub struct GpuCheckArgs {
    /// The goldens to compare the redrawn reference images with (tests/snapshots, or the
    /// packed copy).
    #[arg(long)]
    pub goldens: Option<PathBuf>,
    /// Write the table's rows here as tab-separated `step, backend, result, detail` (appended).
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Timed training steps after the warm-up (default 50 on wgpu, 10 on the CPU).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Frames of the feedback view to time.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Tiny sizes (a 64-64 IDM, 3 steps on the CPU only, 1280x720 for 5 frames): to try the
    /// check itself on a software rasteriser.
    #[arg(long)]
    pub smoke: bool,
}

/// `fabco upgrade-models`.
#[derive(Args, Debug)]
pub struct UpgradeModelsArgs {
    /// Model-set folders (each holding idm.bpk and fdm.bpk).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

/// `fabco export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// What to export.
    #[command(subcommand)]
    pub what: ExportWhat,
}

/// What `fabco export` writes.
#[derive(clap::Subcommand, Debug)]
pub enum ExportWhat {
    /// A model (idm.bpk, fdm.bpk or policy.bpk, with its .json beside) as safetensors.
    Model(ExportModelArgs),
    /// The store's demonstrations (the global --store) as a LeRobot v3 dataset: one episode per
    /// accepted or redone demonstration, one frame per control step with the 12-D state, the
    /// IDM's action, w, the per-axis residual and the tracking flag.
    Lerobot(ExportLerobotArgs),
}

/// `fabco export lerobot`.
#[derive(Args, Debug)]
pub struct ExportLerobotArgs {
    /// The dataset folder to create (must not exist, or be empty).
    #[arg(long)]
    pub out: PathBuf,
    /// Only these participants (codes; repeat for several). Default: all.
    #[arg(long = "participant")]
    pub participants: Vec<String>,
    /// Only this condition.
    #[arg(long, value_enum)]
    pub condition: Option<crate::domain::Condition>,
    /// Leave out the demonstrations the demonstrator chose to redo.
    #[arg(long)]
    pub accepted_only: bool,
    /// Leave out whole episodes whose mean feasibility w is below W (in [0, 1]), for training a
    /// stock policy on the feasible part.
    #[arg(long, value_name = "W")]
    pub min_feasibility: Option<f64>,
}

/// `fabco import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// What to import.
    #[command(subcommand)]
    pub what: ImportWhat,
}

/// What `fabco import` reads.
#[derive(clap::Subcommand, Debug)]
pub enum ImportWhat {
    /// A LeRobot v3 dataset folder (ours, or any with a 12-D observation.state: interface pose
    /// then pipette pose).
    Lerobot(ImportLerobotArgs),
}

/// `fabco import lerobot`.
#[derive(Args, Debug)]
pub struct ImportLerobotArgs {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Put this in front of every participant code (e.g. "lab2-").
    #[arg(long, default_value = "")]
    pub code_prefix: String,
    /// Participant code for episodes that carry none (datasets recorded elsewhere).
    #[arg(long, default_value = "imported")]
    pub participant: String,
    /// Score every episode with the IDM/FDM in this folder (idm.bpk, fdm.bpk) instead of
    /// keeping the dataset's w (needed when it has none).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// sigma_w for that scoring.
    #[arg(long, default_value_t = fabco_learning::FeasibilitySettings::default().sigma_w)]
    pub sigma_w: f64,
}

/// `fabco export model`.
#[derive(Args, Debug)]
pub struct ExportModelArgs {
    /// The model's record: `<dir>/idm.bpk`, `<dir>/fdm.bpk` or `<dir>/policy.bpk`.
    #[arg(long)]
    pub model: PathBuf,
    /// The safetensors file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the network's outputs on fixed inputs to this JSON file (`inputs`, `rows`,
    /// `outputs`, normalised units), to check a reader against.
    #[arg(long)]
    pub probe: Option<PathBuf>,
}

/// `fabco check-bench`.
#[derive(Args, Debug)]
pub struct CheckBenchArgs {
    /// How long to read the streams, seconds.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
}

/// `fabco twin`.
#[derive(Args, Debug)]
pub struct TwinArgs {
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: std::net::IpAddr,
    /// RTDE port (0: any free one).
    #[arg(long, default_value_t = 30004)]
    pub rtde_port: u16,
    /// Script port the control program is sent to (0: any free one).
    #[arg(long, default_value_t = 30002)]
    pub script_port: u16,
    /// Dashboard server port (0: any free one).
    #[arg(long, default_value_t = 29999)]
    pub dashboard_port: u16,
    /// Tick the arm once per input package instead of in real time (deterministic).
    #[arg(long)]
    pub stepped: bool,
    /// Delay every dashboard reply and RTDE handshake reply by this many milliseconds (a slow
    /// controller or network, for trying the app's Setup screen against one).
    #[arg(long, default_value_t = 0)]
    pub reply_delay_ms: u64,
    /// Write a whole bench configuration that points at the twin to this file.
    #[arg(long)]
    pub write_bench: Option<PathBuf>,
    /// Stop after this much controller time, seconds (default: run until interrupted).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Also serve NatNet (as Motive) on this command port, streaming synthetic participants'
    /// demonstrations in real time (0: any free port).
    #[arg(long)]
    pub natnet_port: Option<u16>,
    /// The NatNet twin's pipette body follows the UR twin's arm (for the Calibrate step)
    /// instead of streaming synthetic participants.
    #[arg(long)]
    pub natnet_follows_arm: bool,
    /// The NatNet bitstream version the twin speaks (3.1, 4.0, 4.1).
    #[arg(long, default_value = "4.1")]
    pub natnet_version: String,
    /// Also run a twin of the ROBOTIS gripper on a pseudo-terminal.
    #[arg(long)]
    pub gripper: bool,
    /// Also run a twin of the interface's finger encoder on a pseudo-terminal.
    #[arg(long)]
    pub encoder: bool,
}

/// `fabco report`.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Folder for the files.
    #[arg(long, default_value = "runs/report")]
    pub out: PathBuf,
    /// Scale the table is reported on (answers on the other are converted, ends to ends).
    #[arg(long, value_enum, default_value = "standard")]
    pub scale: crate::tlx::TlxScale,
    /// Report the workload table's SD divided by n (the population SD, as the paper's NASA-TLX
    /// table is reproduced) instead of n − 1.
    #[arg(long)]
    pub population_sd: bool,
}

/// `fabco tlx-soak` (hidden; the questionnaire durability test).
#[derive(Args, Debug)]
pub struct TlxSoakArgs {
    /// Participant code (created when missing).
    #[arg(long, default_value = "P1")]
    pub participant: String,
    /// Pause after each committed answer, milliseconds.
    #[arg(long, default_value_t = 20)]
    pub pause_ms: u64,
    /// Answer about the condition without feedback (default: with feedback).
    #[arg(long)]
    pub without_feedback: bool,
    /// Position of the first rating; the k-th subscale gets `position + k` (clamped).
    #[arg(long, default_value_t = 7)]
    pub position: u8,
}

/// `fabco app`.
#[derive(Args, Debug, Default)]
pub struct AppArgs {
    /// Run a scripted session and exit: 0 when every step succeeded. accept-one and
    /// accept-one-without-feedback record and accept one synthetic demonstration;
    /// train-<preset> (train-smoke, train-quick, ...) trains dynamics models from the Training
    /// screen and holds it while the job trains; show-<screen> (show-setup, show-bench,
    /// show-sessions, show-training, show-evaluate, show-questionnaire, show-results) holds that
    /// screen on the store as it is.
    #[arg(long)]
    pub script: Option<String>,
    /// How long the scripted session holds the feedback view (or the Training screen, or the
    /// screen of show-<screen>), seconds.
    #[arg(long, default_value_t = 2.0)]
    pub hold_feedback_secs: f64,
    /// Print frame-time statistics (while the scripted session holds the feedback view or the
    /// training screen, and for the whole run) and the latency from a stop to the coloured path.
    #[arg(long)]
    pub frame_stats: bool,
    /// Extra folders to search for IDM/FDM pairs (runs/ and the app's own models always).
    #[arg(long)]
    pub models: Vec<PathBuf>,
    /// MSAA samples of the 3-D view.
    #[arg(long, default_value_t = 4)]
    pub msaa: u32,
    /// Draw the 3-D view at full quality even on a software renderer (lavapipe, llvmpipe,
    /// WARP), where it otherwise draws at half resolution without MSAA and redraws the
    /// rotation at 20 Hz.
    #[arg(long)]
    pub full_quality: bool,
}

impl AppArgs {
    /// What a plain `fabco` runs: the window with MSAA, no script.
    pub fn default_for_window() -> Self {
        Self {
            hold_feedback_secs: 2.0,
            msaa: 4,
            ..Self::default()
        }
    }
}

/// `--preset` of the dynamics commands.
#[derive(Args, Debug)]
pub struct PresetArg {
    /// Sizes: paper (a GPU), quick (minutes on 2 CPU cores), starter (seconds), smoke (seconds).
    #[arg(long, value_enum, default_value = "quick")]
    pub preset: fabco_learning::DynamicsPresetName,
}

/// `fabco collect`.
#[derive(Args, Debug)]
pub struct CollectArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Output CSV; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Number of trajectories (default: the preset's).
    #[arg(long)]
    pub trajectories: Option<usize>,
    /// Seed of the random motion.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// On a UR5e bench (`[robot] kind = "ur5e"`), start the random motion without the
    /// operator's go at the terminal: for the digital twin only, never with a robot and people
    /// near it.
    #[arg(long)]
    pub unattended: bool,
}

/// `fabco train-dynamics`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Robot-motion CSV; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output folder of the models; default runs/<preset>/dynamics.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the preset's number of epochs.
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Seed of the train/validation split.
    #[arg(long, default_value_t = 0)]
    pub split_seed: u64,
    /// The IDM's representation (default: the preset's, fd-residual; `literal` is the paper as
    /// written).
    #[arg(long, value_enum)]
    pub idm_input: Option<fabco_learning::IdmInput>,
    /// Learning-rate schedule of both models (default: the preset's).
    #[arg(long, value_enum)]
    pub lr_schedule: Option<LrScheduleArg>,
}

/// A learning-rate schedule (`fabco_learning::LrSchedule`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LrScheduleArg {
    /// The same rate throughout.
    Constant,
    /// Half a cosine down to 5 % of the rate in the last epoch.
    Cosine,
}

impl LrScheduleArg {
    /// The library's value.
    pub fn value(self) -> fabco_learning::LrSchedule {
        match self {
            Self::Constant => fabco_learning::LrSchedule::Constant,
            Self::Cosine => fabco_learning::LrSchedule::Cosine { final_fraction: 0.05 },
        }
    }
}

/// `fabco eval-dynamics`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Robot-motion CSV the models were trained on; default runs/<preset>/robot_motion.csv.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Folder of the models; default runs/<preset>/dynamics.
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Also write the evaluation as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `fabco render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A robot-motion CSV, a pose CSV (x_m,y_m,z_m[,rx_rad,ry_rad,rz_rad],scalar) or a JSON
    /// sequence ({"points": [[x,y,z],...], "scalars": [...], "scalar_name": "..."}).
    pub input: PathBuf,
    /// Output PNG (an animated PNG with --turntable).
    #[arg(long)]
    pub out: PathBuf,
    /// Time on the auto-rotation, seconds.
    #[arg(long, default_value_t = 0.0)]
    pub time: f32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x720")]
    pub size: String,
    /// Write an animated turntable of this many frames over one rotation.
    #[arg(long)]
    pub turntable: Option<usize>,
    /// Which trajectory of a robot-motion CSV.
    #[arg(long, default_value_t = 0)]
    pub trajectory: usize,
    /// Draw the pipette at this step (default: the last).
    #[arg(long)]
    pub pipette_step: Option<usize>,
    /// Draw orientation axes every this many steps.
    #[arg(long)]
    pub axes_every: Option<usize>,
    /// MSAA samples (1 or 4).
    #[arg(long, default_value_t = 4)]
    pub msaa: u32,
}

/// `fabco experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// Which part.
    #[command(subcommand)]
    pub what: ExperimentWhat,
}

/// The parts of `fabco experiment`.
#[derive(clap::Subcommand, Debug)]
pub enum ExperimentWhat {
    /// The controlled dose-response experiment of the weighting.
    Weighting(Box<WeightingArgs>),
    /// Join experiment folders run apart (`--cell K` on several machines) into one, and write
    /// the report when every cell is there.
    Merge(MergeArgs),
    /// The detection table of the injected habits.
    Detect(DetectArgs),
}

/// `fabco experiment weighting`.
#[derive(Args, Debug)]
pub struct WeightingArgs {
    /// The design: default (nine arms, both losses, the wrist and the workspace in the
    /// approach, doses 0/25/50 %, the `starter` IDM/FDM of 3 dynamics seeds, the seeds the power
    /// calculation asks for; see the manual (docs/book) for its time), control (the positive
    /// control: wrong labels on infeasible rows, L2, w against unweighted), pilot (the pilots'
    /// six factors: the default's two, the glitch train, jump and flick in the insertion, the
    /// pause as the control; run with --seeds 4 --underpowered), full (every habit in every phase, doses 0/10/25/50 %; a cluster), smoke
    /// (seconds, for tests).
    #[arg(long, default_value = "default")]
    pub preset: String,
    /// The experiment folder: design.toml, cells/, dynamics/, report.md, the figure, CSVs. A
    /// folder holding another design is refused; one holding this design is resumed.
    #[arg(long, default_value = "experiment")]
    pub out: PathBuf,
    /// Participant files (TOML); the four shipped participants when omitted.
    #[arg(long, num_args = 1..)]
    pub participants: Vec<PathBuf>,
    /// Number of seeds (0, 1, ... N-1) instead of the power calculation's; fewer than it asks
    /// for needs --underpowered; more than a folder's design holds needs --extend NAME.
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Run with fewer seeds than the power calculation asks for, knowing it (recorded in the
    /// design and the report).
    #[arg(long)]
    pub underpowered: bool,
    /// Add seeds (up to --seeds) to the folder's design as the extension NAME, recorded in
    /// extension-NAME.toml beside design.toml; the report reads the design's own seeds and,
    /// separately, all of them (report-extended.md).
    #[arg(long, value_name = "NAME", requires = "seeds")]
    pub extend: Option<String>,
    /// Build the experiment on a store's accepted demonstrations (every participant, both
    /// conditions) instead of the synthetic participants: the habits are injected into them.
    /// They are copied into the experiment folder (base-demonstrations.json) and named in the
    /// design by their SHA-256.
    #[arg(long, value_name = "STORE")]
    pub demonstrations_from: Option<PathBuf>,
    /// Why the extension is made (recorded with it).
    #[arg(long, value_name = "TEXT", requires = "extend")]
    pub extend_reason: Option<String>,
    /// The arms instead of the preset's (comma-separated): weighting rules (unweighted, w,
    /// w-calibrated, threshold:A, dilated:K, demo-percentile:Q) and infeasibility-oracle,
    /// habit-oracle, dropped, shuffled.
    #[arg(long, value_delimiter = ',')]
    pub arms: Vec<String>,
    /// The policy losses instead of the preset's: l1, l2 (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub losses: Vec<String>,
    /// sigma_w of w instead of the paper's 0.15.
    #[arg(long)]
    pub sigma_w: Option<f64>,
    /// Habit and phase as KIND:PHASE (repeatable), instead of the preset's; kinds
    /// wrist_beyond_limit, leave_workspace, jump, glitch_train, acceleration, pause; phases
    /// transport, approach, insertion.
    #[arg(long = "factor")]
    pub factors: Vec<String>,
    /// Doses (shares of demonstrations in [0, 1], with 0) instead of the preset's: 0,0.25,0.5.
    #[arg(long, value_delimiter = ',')]
    pub doses: Vec<f64>,
    /// Trials per arm and cell instead of the preset's.
    #[arg(long)]
    pub trials: Option<usize>,
    /// Demonstrations per participant and cell instead of the preset's.
    #[arg(long)]
    pub demonstrations: Option<usize>,
    /// Policy training epochs instead of the preset's.
    #[arg(long)]
    pub epochs: Option<usize>,
    /// A habit size instead of the default, as NAME=VALUE (repeatable; the fields of
    /// `[injected_habits.sizes]`: wrist_beyond_limit_deg, workspace_excursion_m, jump_m,
    /// acceleration_mps2, pause_secs, excursion_hold_secs, jump_hold_secs).
    #[arg(long = "size")]
    pub sizes: Vec<String>,
    /// The dynamics preset of the IDM/FDM that score w instead of the design preset's.
    #[arg(long, value_enum)]
    pub dynamics: Option<fabco_learning::DynamicsPresetName>,
    /// List the design's cells (index, seed, factor, dose, done or not) and stop.
    #[arg(long)]
    pub list_cells: bool,
    /// Run only cell K (see --list-cells); the report is written once every cell is done
    /// (or by `fabco experiment merge`).
    #[arg(long)]
    pub cell: Option<usize>,
    /// Write the design into --out and train (or read back) the IDM/FDM of every dynamics
    /// seed, then stop: the first job of a cluster run, so that the cells after it share one
    /// model set instead of each training it again.
    #[arg(long, conflicts_with_all = ["list_cells", "cell"])]
    pub prepare: bool,
    /// Cells run at once, one thread each (default: the number of CPU cores). The results do
    /// not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// `fabco experiment merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The folder to merge into (takes the design of the inputs when it has none).
    #[arg(long)]
    pub out: PathBuf,
    /// Experiment folders with the same design.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
}

/// `fabco experiment detect`.
#[derive(Args, Debug)]
pub struct DetectArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// The phase the habits are injected in.
    #[arg(long, value_enum, default_value = "approach")]
    pub phase: fabco_hw::sim::InjectionPhase,
    /// Demonstrations per participant and habit.
    #[arg(long, default_value_t = fabco_learning::experiment::DetectionSettings::default().demonstrations)]
    pub demonstrations: usize,
    /// Seed of the robot motion, the split, the starts and the capture.
    #[arg(long, default_value_t = fabco_learning::experiment::DetectionSettings::default().seed)]
    pub seed: u64,
    /// Participant files (TOML); the four shipped participants when omitted.
    #[arg(long, num_args = 1..)]
    pub participants: Vec<PathBuf>,
    /// Score with the IDM/FDM of this model-set folder (an experiment's `dynamics/`, say)
    /// instead of training them for --preset.
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// A habit size instead of the default, as NAME=VALUE (repeatable; see `experiment
    /// weighting --help`).
    #[arg(long = "size")]
    pub sizes: Vec<String>,
}

/// `fabco study`.
#[derive(Args, Debug)]
pub struct StudyArgs {
    /// paper (the paper's sizes, for a GPU), quick (~3 min on 2 CPU cores with cached IDM/FDM, ~10 more to train them), smoke (seconds).
    #[arg(long, value_enum, default_value = "quick")]
    pub preset: fabco_learning::StudyPresetName,
    /// Master seed (of the robot motion, the demonstrations, the policy initialisation, the
    /// trial starts).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run this many seeds (`seed`, `seed + 1`, ...), each into `<out>/seed<k>`, and write
    /// Table I over seeds with hierarchical bootstrap intervals into `<out>`; seeds already
    /// done there with the same settings are read back. Each seed is a cell (--list-cells,
    /// --cell K, --merge) for a cluster.
    #[arg(long, default_value_t = 1)]
    pub seeds: usize,
    /// Train the robot motion and IDM/FDM once with this seed and share them across the
    /// study seeds (in `<out>/dynamics`), instead of one model set per seed: the intervals
    /// then cover the demonstrations, the policy initialisation and the trial starts.
    #[arg(long)]
    pub dynamics_seed: Option<u64>,
    /// Participant files (TOML); the four shipped participants when omitted.
    #[arg(long, num_args = 1..)]
    pub participants: Vec<PathBuf>,
    /// Output folder; default runs/study-<preset>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// sigma_w of the feasibility (paper: 0.15).
    #[arg(long, default_value_t = fabco_learning::feasibility::PAPER_SIGMA_W)]
    pub sigma_w: f64,
    /// Norm of the feasibility residual.
    #[arg(long, value_enum, default_value = "l1")]
    pub norm: fabco_learning::feasibility::ResidualNorm,
    /// Demonstrations per participant and condition (default: the preset's).
    #[arg(long)]
    pub demonstrations: Option<usize>,
    /// Trials per method and participant (default: the preset's).
    #[arg(long)]
    pub trials: Option<usize>,
    /// On a UR5e bench (`[robot] kind = "ur5e"`), run every trial without the operator's
    /// confirmation: for the digital twin only, never with a robot and people near it.
    #[arg(long)]
    pub unattended: bool,
    /// Retrain the IDM/FDM even when <out>/dynamics holds models made with the same bench,
    /// preset and seed.
    #[arg(long)]
    pub retrain_dynamics: bool,
    /// How FABCO and FABCO w/o FB weight their rows: w (the paper's, default), unweighted,
    /// w-calibrated, threshold:A, dilated:K or demo-percentile:Q (see `fabco experiment
    /// weighting` for what each does and what the experiment found).
    #[arg(long, default_value = "w", value_parser = parse_weighting_rule)]
    pub weighting: fabco_learning::WeightingRule,
    /// Action labels of the policies.
    #[arg(long, value_enum, default_value = "idm")]
    pub labels: fabco_learning::LabelSource,
    /// The IDM's representation (default: the preset's, fd-residual; `literal` is the paper as
    /// written).
    #[arg(long, value_enum)]
    pub idm_input: Option<fabco_learning::IdmInput>,
    /// Also write the synthetic study's participants, sessions and demonstrations into the
    /// study store (the format the app uses): the global --store, or the default store. Giving
    /// --store writes there without this flag.
    #[arg(long)]
    pub write_store: bool,
    /// List the study's cells (one per seed: index, seed, done or not) and stop.
    #[arg(long, conflicts_with_all = ["cell", "merge", "prepare"])]
    pub list_cells: bool,
    /// Run only cell K of the --seeds (seed `seed + K`) into `<out>/seed<seed+K>`; a cell
    /// already done with the same settings is not run again. `--merge` writes the summary
    /// once every cell is done.
    #[arg(long, conflicts_with_all = ["merge", "prepare"])]
    pub cell: Option<usize>,
    /// Write Table I over the --seeds from the cells in --out (run with --cell); names the
    /// cells that are missing and writes nothing when any is.
    #[arg(long, conflicts_with = "prepare")]
    pub merge: bool,
    /// Train (or read back) the shared IDM/FDM of --dynamics-seed in `<out>/dynamics` and
    /// stop: the first job of a cluster run, before the cells.
    #[arg(long, requires = "dynamics_seed")]
    pub prepare: bool,
}

/// `fabco store-soak` (hidden; the durability test).
#[derive(Args, Debug)]
pub struct StoreSoakArgs {
    /// Folder of the IDM/FDM that score the demonstrations.
    #[arg(long)]
    pub models: PathBuf,
    /// How many to accept.
    #[arg(long, default_value_t = 1000)]
    pub count: usize,
}

/// `--weighting RULE`, with the rule's own error.
fn parse_weighting_rule(text: &str) -> Result<fabco_learning::WeightingRule, String> {
    fabco_learning::WeightingRule::parse(text).map_err(|e| e.to_string())
}
