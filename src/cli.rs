//! The command line (clap derive). No logic here: [`crate::commands`] turns
//! these into typed, validated options before any work is done.
//!
//! One vocabulary in every subcommand: `--n` is the particle count, `--out` a
//! file, `--out-dir` a folder, `--prefix` a file-name prefix, `--t-end` a time
//! in free-fall times; closed choices list their values in `--help`. Old
//! spellings kept for one release are hidden and print a deprecation warning.

use std::path::PathBuf;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use larson::choice::Choice;
use larson::physics::forces::gravity::Kernel;
use larson::physics::integrator::Integrator;
use larson::physics::params::PairRule;
use larson::physics::scenes::SCENE_NAMES;
use larson::record::Format;
use larson::studies::checks::CHECKS;
use larson::studies::precision::Method;

/// A value parser for a library choice: clap lists [`Choice::NAMES`] in
/// `--help` and refuses any other name, and the name becomes the value.
fn choice<T: Choice + std::str::FromStr + Clone + Send + Sync>() -> impl TypedValueParser<Value = T>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(T::NAMES).try_map(|name| name.parse::<T>())
}

/// A value parser for a scene name (fig1 … fig6, fig6a, fig6b).
fn scene() -> PossibleValuesParser {
    PossibleValuesParser::new(SCENE_NAMES)
}

/// Larson (1978): collapse and fragmentation of an isothermal rotating cloud.
#[derive(Debug, Parser)]
#[command(name = "larson", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene or a custom cloud and print a summary.
    Run(Box<RunArgs>),
    /// List the paper's scenes with their parameters and what the paper saw.
    Scenes(ScenesArgs),
    /// Benchmarks: the force kernel per pair interaction, whole runs.
    Bench(BenchArgs),
    /// The fragmentation events a recording holds, in order.
    Events(EventsArgs),
    /// The objects and gas a recording holds at a time, and its parameters.
    Inspect(InspectArgs),
    /// Two recordings side by side (an original and its branch, or two seeds): counts, events each lacks, where they diverge.
    Compare(CompareArgs),
    /// The mass spectrum of the objects of one or more recordings (the paper's section 5).
    Spectrum(SpectrumArgs),
    /// Reproduce Tables 1 and 2: run a grid of (alpha, beta, seed), in parallel, resumable.
    Sweep(Box<SweepArgs>),
    /// The paper's own scheme checks (section 2): measured against expected, PASS or FAIL.
    Validate(ValidateArgs),
    /// A paper-style picture (XY, and XZ where the paper shows it) from a recording or a fresh scene run.
    Figure(FigureArgs),
}

/// `larson validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Only these checks (comma-separated) [default: all].
    #[arg(long, value_delimiter = ',', value_name = "NAMES", value_parser = PossibleValuesParser::new(CHECKS))]
    pub only: Vec<String>,
    /// Record each check's run(s) as DIR/CHECK.rrd.
    #[arg(long, value_name = "DIR", conflicts_with = "old_out")]
    pub out_dir: Option<PathBuf>,
    /// Deprecated spelling of --out-dir.
    #[arg(long = "out", value_name = "DIR", hide = true)]
    pub old_out: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Particles N in every check's runs, for resolution studies [default: each check's own; the cold collapse's lattice is fixed].
    #[arg(long, value_name = "N", conflicts_with = "particles")]
    pub n: Option<usize>,
    /// Deprecated spelling of --n.
    #[arg(long, value_name = "N", hide = true)]
    pub particles: Option<usize>,
    /// The pressure calibration factor f in every check's runs, 0 < F <= 5 [default: 0.58, as `larson run`].
    #[arg(long, value_name = "F")]
    pub pressure_calibration: Option<f64>,
    /// In every check's runs: which neighbour pairs push: `union` (every body's k nearest, each pair
    /// once) or `own-neighbour` (each body's own pairs, a mutual pair twice) [default: union].
    #[arg(long, value_parser = choice::<PairRule>())]
    pub pair_rule: Option<PairRule>,
    /// In every check's runs: factor in [0, 1] on the pressure of pairs with a merged body; 0 leaves
    /// merged bodies out of the pressure (viscosity unchanged) [default: 1].
    #[arg(long, value_name = "S")]
    pub merged_pressure: Option<f64>,
    /// The oscillation check's kick, in units of the pressure's sound speed c_C = sqrt(f) c, 0 < A <= 2 [default: 0.1, each seed kicked by +A and -A].
    #[arg(long, value_name = "A")]
    pub amplitude: Option<f64>,
    /// Seeds of the oscillation check's ensemble, 2 to 10000 [default: 128; the tests 16].
    #[arg(long, value_name = "K")]
    pub oscillation_seeds: Option<u64>,
}

/// `larson figure`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct FigureArgs {
    /// A recording (.rrd or .mcap) to draw from.
    #[arg(conflicts_with = "scene", required_unless_present = "scene")]
    pub file: Option<PathBuf>,
    /// With FILE: the time in t_ff (the last recorded step at or before it) [default: the end].
    #[arg(long, value_name = "T_FF", requires = "file", conflicts_with_all = ["step", "scene"])]
    pub at: Option<f64>,
    /// With FILE: a step by number, as `larson events` prints it (it must be recorded).
    #[arg(long, value_name = "S", requires = "file", conflicts_with = "scene")]
    pub step: Option<u64>,
    /// Run a scene and draw it at each of its caption's times.
    #[arg(long, value_parser = scene())]
    pub scene: Option<String>,
    /// Add the XZ view (always on for fig1 at 4.2 t_ff, as Fig. 1c).
    #[arg(long)]
    pub xz: bool,
    /// Half-width of the frame in R0 [default: the smallest round frame holding every body].
    #[arg(long, value_name = "R0")]
    pub extent: Option<f64>,
    /// Folder the SVG and PNG files go to.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "figures",
        conflicts_with = "old_out"
    )]
    pub out_dir: PathBuf,
    /// Deprecated spelling of --out-dir.
    #[arg(long = "out", value_name = "DIR", hide = true)]
    pub old_out: Option<PathBuf>,
}

/// Where a sweep's charts and table files go (shared by `sweep` and `sweep merge`).
#[derive(Debug, Args, Clone)]
pub struct ChartArgs {
    /// The charts and tables as PREFIX-objects.svg, PREFIX-tables.md, … [default: the CSV's path without .csv; for `merge`, `merged` beside the first input].
    #[arg(long, value_name = "PREFIX", conflicts_with_all = ["no_charts", "charts"])]
    pub prefix: Option<PathBuf>,
    /// Write no charts or table files (the tables still print).
    #[arg(long)]
    pub no_charts: bool,
    /// Deprecated spelling of --prefix (`--charts none`: --no-charts).
    #[arg(long, value_name = "PREFIX", hide = true)]
    pub charts: Option<PathBuf>,
}

/// The grid of a sweep (shared by `sweep` and `sweep merge`).
#[derive(Debug, Args, Clone)]
#[command(allow_negative_numbers = true)]
pub struct GridArgs {
    /// Comma-separated alpha values in (0, 1) [default: the paper's 0.35 … 0.07].
    #[arg(long, value_name = "LIST", value_delimiter = ',', num_args = 1..)]
    pub alpha: Vec<f64>,
    /// Comma-separated beta values in [0, 1) [default: 0.30,0.19,0.11].
    #[arg(long, value_name = "LIST", value_delimiter = ',', num_args = 1..)]
    pub beta: Vec<f64>,
    /// Seeds per cell (1 ..= K, or from --first-seed).
    #[arg(long, value_name = "K", default_value_t = 8)]
    pub seeds: u64,
    /// The first seed: seeds S ..= S + K − 1 (fresh seeds for a holdout).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub first_seed: u64,
    /// Particles per run.
    #[arg(long, default_value_t = 150)]
    pub n: usize,
    /// Interact with the k nearest neighbours.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub neighbours: usize,
    /// End time in free-fall times.
    #[arg(long, value_name = "T_FF", default_value_t = 4.0)]
    pub t_end: f64,
    /// Particles a merged body needs to count as an object, at least.
    #[arg(long, default_value_t = larson::physics::params::DEFAULT_MIN_PARTICLES)]
    pub min_particles: u32,
    /// A merged body counts as an object from this fraction of the initial
    /// Jeans mass N (2 alpha)^1.5 particles (and --min-particles at least);
    /// 0 counts by particles alone, as a calibration scan does; recorded per row.
    #[arg(long, value_name = "F", default_value_t = larson::physics::params::DEFAULT_MIN_JEANS_FRACTION)]
    pub min_jeans_fraction: f64,
    /// Which neighbour pairs push: `union` (every body's k nearest, each pair
    /// once) or `own-neighbour` (each body's own pairs, a mutual pair twice) [default: union]; recorded per row.
    #[arg(long, value_parser = choice::<PairRule>())]
    pub pair_rule: Option<PairRule>,
    /// Factor in [0, 1] on the pressure of pairs with a merged body; 0 leaves
    /// merged bodies out of the pressure (viscosity unchanged) [default: 1]; recorded per row.
    #[arg(long, value_name = "S")]
    pub merged_pressure: Option<f64>,
    /// Capture radius r_c in R0, 0 <= r_c < 1 (0 disables merging) [default:
    /// 0.005, the paper's R0/200]; recorded per row. At another N, r_c scaled
    /// with the mean spacing is 0.005 × (150/N)^(1/3).
    #[arg(long, value_name = "R")]
    pub capture_radius: Option<f64>,
    /// One global step for every body, or block steps (each body its own
    /// power-of-two step, with the neighbour limiter); `auto` takes block
    /// steps from 1 000 bodies [default: global]; recorded per row as the
    /// steps the run took. `sweep merge` without it takes the rows of every
    /// time steps, each its own setup.
    #[arg(long, value_parser = choice::<larson::physics::params::TimeSteps>())]
    pub time_steps: Option<larson::physics::params::TimeSteps>,
    /// Safety factor of the adaptive step [default: 0.05 with global steps,
    /// 0.035 with block steps]; recorded per row. `sweep merge` without it
    /// takes the rows of every η, each its own setup.
    #[arg(long)]
    pub eta: Option<f64>,
    /// Comma-separated pressure calibration factors f in (0, 5] (C² = f ×
    /// C²_virial), each run over the whole grid: several make a calibration
    /// scan [default: the scheme's default f].
    #[arg(long, value_name = "LIST", value_delimiter = ',', num_args = 1..,
          default_values_t = [larson::physics::params::DEFAULT_PRESSURE_CALIBRATION])]
    pub pressure_calibration: Vec<f64>,
}

/// `larson sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge`: combine shard outputs.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The grid.
    #[command(flatten)]
    pub grid: GridArgs,
    /// Run only shard I of N (0 <= I < N), a stable 1/N of the runs.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The CSV the rows stream to; re-running skips its finished rows.
    #[arg(long, value_name = "FILE.csv", default_value = "recordings/sweep.csv")]
    pub out: PathBuf,
    /// Parallel runs [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Where the charts and table files go.
    #[command(flatten)]
    pub charts: ChartArgs,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Subcommands of `larson sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Combine shard outputs (files, or folders of *.csv) into one table.
    Merge(Box<MergeArgs>),
    /// Fit the pressure factor f and the counting rule jointly to Tables 1
    /// and 2 from a calibration scan (docs/calibration.md).
    Calibrate(CalibrateArgs),
    /// The same cells at several N, counted by one rule: the count and the
    /// largest share against N, with a sign test across cells (docs/tables.md).
    Resolution(ResolutionArgs),
}

/// `larson sweep resolution`.
#[derive(Debug, Args)]
pub struct ResolutionArgs {
    /// Sweep CSVs of one setup at two or more N, or folders holding them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The counting rule: K particles, or a fraction of the initial Jeans
    /// mass such as 0.1MJ [default: the tables' rule].
    #[arg(long, value_name = "RULE")]
    pub rule: Option<larson::studies::sweep::rule::CountingRule>,
    /// Print JSON instead of markdown.
    #[arg(long)]
    pub json: bool,
}

/// `larson sweep calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The scan's CSVs (a sweep with several --pressure-calibration values
    /// and --min-particles 2), or folders holding them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Counting rules to fit: K (objects of at least K particles) or F·MJ,
    /// written like 0.1MJ (objects of at least max(2, F × the initial Jeans
    /// mass N (2 alpha)^1.5) particles).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "2,3,0.05MJ,0.1MJ,0.15MJ,0.2MJ"
    )]
    pub rules: Vec<larson::studies::sweep::rule::CountingRule>,
    /// Bootstrap resamples over seeds for the uncertainty of f.
    #[arg(long, value_name = "B", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub resamples: u64,
    /// Folds K of the out-of-sample score: each rule's f is fitted on the
    /// other folds' seeds and scored on the held-out fold's.
    #[arg(long, value_name = "K", default_value_t = 4)]
    pub folds: usize,
    /// Random partitions of the seeds into folds, averaged.
    #[arg(long, value_name = "P", default_value_t = 50,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub partitions: u64,
    /// A second sweep at one f on seeds the scan did not use: each rule
    /// scored on it.
    #[arg(long, value_name = "FILE.csv")]
    pub holdout: Option<PathBuf>,
    /// Also run `larson validate`'s wall-pressure and critical-temperature
    /// checks at the fitted f (rounded to 0.01).
    #[arg(long)]
    pub checks: bool,
    /// Print JSON instead of markdown.
    #[arg(long)]
    pub json: bool,
}

/// `larson sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard CSVs, or folders holding them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The grid the shards came from (to name what is missing).
    #[command(flatten)]
    pub grid: GridArgs,
    /// Number of shards, to name the shards that are missing runs.
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
    /// Write the merged rows to this CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Count objects by another rule than the runs' own: K (at least K
    /// particles) or F·MJ such as 0.1MJ (at least max(2, F × the initial
    /// Jeans mass) particles), recounted from each row's `object_particles`,
    /// not rerun (the rule names objects and does not change the dynamics);
    /// the rule must count from at least every row's own threshold. The
    /// object count, largest share and accreted share are recounted; the
    /// bound-systems columns are dropped (found among the objects of the
    /// runs' own rule).
    #[arg(long, value_name = "RULE")]
    pub count_from: Option<larson::studies::sweep::rule::CountingRule>,
    /// Where the charts and table files go.
    #[command(flatten)]
    pub charts: ChartArgs,
}

/// Which events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EventKind {
    /// Mergers.
    Merge,
    /// Objects formed (a body reaching min-particles).
    Formed,
    /// Bound systems: binaries formed and disrupted, triples formed.
    Systems,
}

/// `larson events`.
#[derive(Debug, Args)]
pub struct EventsArgs {
    /// A recording (.rrd or .mcap).
    pub file: PathBuf,
    /// Only this kind.
    #[arg(long)]
    pub kind: Option<EventKind>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `larson spectrum`.
#[derive(Debug, Args)]
pub struct SpectrumArgs {
    /// Recordings (.rrd or .mcap), pooled (the paper pools Fig. 6(a) and (b)).
    #[arg(required_unless_present = "scene", conflicts_with = "scene")]
    pub files: Vec<PathBuf>,
    /// Instead of recordings: run this scene's parameters at seeds 1..=K (unrecorded) and pool their final objects.
    #[arg(long, value_parser = scene())]
    pub scene: Option<String>,
    /// With --scene: seeds 1..=K.
    #[arg(long, value_name = "K", default_value_t = 16, requires = "scene",
          value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub seeds: u64,
    /// Write the spectrum chart to PREFIX.svg and PREFIX.png [default with --scene: recordings/spectrum-SCENE].
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<PathBuf>,
    /// Simulated time in t_ff: each file's last recorded step at or before it [default: each file's end].
    #[arg(long, value_name = "T_FF")]
    pub at: Option<f64>,
    /// The smallest object (particles) the power-law fit uses [default: 4, the paper's smallest bin].
    #[arg(long, value_name = "M", default_value_t = 4, value_parser = clap::value_parser!(u32).range(2..=1_000_000))]
    pub fit_from: u32,
    /// The largest object (particles) the power law allows: its truncation [default: the cloud's particle count].
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(3..=1_000_000))]
    pub fit_to: Option<u32>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `larson inspect`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct InspectArgs {
    /// A recording (.rrd or .mcap).
    pub file: PathBuf,
    /// Simulated time in t_ff: the last recorded step at or before it [default: the end].
    #[arg(long, value_name = "T_FF", conflicts_with = "step")]
    pub at: Option<f64>,
    /// A step by number, as `larson events` prints it (it must be recorded).
    #[arg(long, value_name = "S")]
    pub step: Option<u64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `larson compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The first recording (.rrd or .mcap), e.g. the original.
    pub a: PathBuf,
    /// The second, e.g. a branch of it.
    pub b: PathBuf,
    /// Rms position difference (R0) beyond which the two have diverged.
    #[arg(long, value_name = "R0", default_value_t = 1e-3)]
    pub tolerance: f64,
    /// The verdict: matched objects' particle counts may differ by this fraction of A's.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.2)]
    pub mass_tolerance: f64,
    /// The verdict: two objects are one when they share this fraction of the larger's particles.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.5)]
    pub overlap: f64,
    /// Exit 1 when the verdict is "different" (for scripts and tests).
    #[arg(long)]
    pub require_same: bool,
    /// Print JSON (every aligned step).
    #[arg(long)]
    pub json: bool,
}

/// `larson bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// What to time.
    #[command(subcommand)]
    pub what: BenchCommand,
}

/// Benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Nanoseconds per pair interaction of direct gravity at each N.
    Forces {
        /// Comma-separated body counts.
        #[arg(long, value_delimiter = ',', default_values_t = vec![150, 1000, 4000])]
        n: Vec<usize>,
        /// Seconds to spend per N.
        #[arg(long, default_value_t = 1.0)]
        secs: f64,
        /// The pair kernel [default: the fastest this CPU runs].
        #[arg(long, value_parser = choice::<Kernel>())]
        kernel: Option<Kernel>,
        /// Parallel blocks from this N [default: the built-in threshold]; with
        /// `RAYON_NUM_THREADS=1` the blocks run on one thread.
        #[arg(long, value_name = "N")]
        parallel_from: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Gravity for an active subset of the bodies (a block time step's):
    /// milliseconds per evaluation of the full direct kernel, the active
    /// bodies' one-sided rows, `gravity::accelerations_of` (which switches to
    /// the full kernel from its crossover fraction), the full tree and the
    /// tree for the active bodies, at each N and active fraction.
    ActiveGravity {
        /// Comma-separated body counts.
        #[arg(long, value_delimiter = ',', default_values_t = vec![1500, 15000])]
        n: Vec<usize>,
        /// Comma-separated active fractions, each in (0, 1].
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.01, 0.1, 0.3, 0.5, 1.0])]
        fractions: Vec<f64>,
        /// Seconds to spend per timing (at least three evaluations each).
        #[arg(long, default_value_t = 0.3)]
        secs: f64,
        /// The pair kernel [default: the fastest this CPU runs].
        #[arg(long, value_parser = choice::<Kernel>())]
        kernel: Option<Kernel>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Microseconds per neighbour search (k = 1) at each N, by the pass over
    /// all pairs and by the k-d tree, and which one runs use there.
    Neighbours {
        /// Comma-separated body counts.
        #[arg(long, value_delimiter = ',', default_values_t = vec![150, 500, 1000, 1500, 2000, 3000, 4000])]
        n: Vec<usize>,
        /// Seconds to spend per N and search.
        #[arg(long, default_value_t = 0.5)]
        secs: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Cost per step against N, direct gravity and the tree: the paper's cloud
    /// at each N, a few steps each, and the tree's force error against direct
    /// summation; CSV, log-log chart (SVG, PNG) and the fitted slopes.
    Scaling {
        /// Comma-separated body counts.
        #[arg(long, value_delimiter = ',', default_values_t = vec![150, 500, 1500, 5000, 15000])]
        n: Vec<usize>,
        /// The tree's opening angle.
        #[arg(long, default_value_t = 0.5)]
        theta: f64,
        /// Steps timed per N and solver (after one untimed), 1 to 10 000.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=10_000))]
        steps: u64,
        /// Output prefix: PREFIX.csv, PREFIX.svg, PREFIX.png.
        #[arg(long, default_value = "recordings/scaling")]
        prefix: PathBuf,
    },
    /// Recording overhead: a scene recorded at every step against the same run unrecorded.
    Record {
        /// The scene.
        #[arg(long, default_value = "fig2", value_parser = scene())]
        scene: String,
        /// Repeats (medians are compared), 1 to 1 000.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1_000))]
        repeats: u64,
        /// Record without neighbour pairs and acceleration arrows.
        #[arg(long)]
        no_force_diagnostics: bool,
        /// The recording format.
        #[arg(long, default_value = "rrd", value_parser = choice::<Format>())]
        format: Format,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Wall time of a whole scene run, unrecorded (median of repeats), and its time per stage.
    Run {
        /// The scene.
        #[arg(long, default_value = "fig2", value_parser = scene())]
        scene: String,
        /// Repeats, 1 to 1 000.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1_000))]
        repeats: u64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// What individual (block, power-of-two) time steps would save: a scene,
    /// or the paper's cloud at --n, run with the global step, and at every
    /// step each body's own step from the same criteria; the body updates a
    /// block scheme would make against the global step's.
    Blocks {
        /// The scene [default: fig2; with --n, fig2's parameters at N bodies].
        #[arg(long, default_value = "fig2", value_parser = scene())]
        scene: String,
        /// Bodies (the scene's cloud at another N).
        #[arg(long)]
        n: Option<usize>,
        /// End time in free-fall times [default: the scene's].
        #[arg(long)]
        t_end: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Work against precision: each integrator over a range of step sizes,
    /// median wall time against error from a tight reference run; CSV, chart
    /// (SVG, PNG) and the same curves as a Rerun recording.
    Precision(Box<PrecisionArgs>),
}

/// `larson bench precision`.
#[derive(Debug, Args)]
pub struct PrecisionArgs {
    /// A named scene [default: fig2 unless --ic].
    #[arg(long, value_parser = scene())]
    pub scene: Option<String>,
    /// Initial conditions from a CSV file `id,mass,x,y,z,vx,vy,vz` (G = 1); needs --t-end or --t-end-code.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "scene")]
    pub ic: Option<PathBuf>,
    /// Gravity only: no pressure, no viscosity and no merging (for comparison with N-body codes).
    #[arg(long)]
    pub gravity_only: bool,
    /// Plummer softening length, code units [default: 0].
    #[arg(long)]
    pub softening: Option<f64>,
    /// End time in free-fall times [default: the scene's] (1 t_ff = π/(2√2) ≈ 1.1107 code units).
    #[arg(long, value_name = "T_FF", conflicts_with = "t_end_code")]
    pub t_end: Option<f64>,
    /// End time in code units (G = M = R0 = 1), for IC files whose times are given so.
    #[arg(long, value_name = "T")]
    pub t_end_code: Option<f64>,
    /// Comma-separated methods [default: all].
    #[arg(long, value_delimiter = ',', value_parser = choice::<Method>())]
    pub methods: Vec<Method>,
    /// Comma-separated η of the adaptive methods [default: 0.2,0.1,0.05,0.025].
    #[arg(long, value_delimiter = ',')]
    pub eta: Option<Vec<f64>>,
    /// Comma-separated fixed steps, code units [default: with gas 8, 4, 2, 1 × the reference's mean step; gravity only T/100, T/300 … T/10 000].
    #[arg(long, value_delimiter = ',')]
    pub dt: Option<Vec<f64>>,
    /// Comma-separated ε of IAS15 [default: 1e-1,1e-2,1e-3,1e-4,1e-6,1e-9].
    #[arg(long, value_delimiter = ',')]
    pub epsilon: Option<Vec<f64>>,
    /// η of the reference run, with gas (adaptive leapfrog) [default: half
    /// the smallest η]; gravity only, the reference is IAS15 at ε = 1e-10.
    #[arg(long)]
    pub reference_eta: Option<f64>,
    /// Rows of another code (a CSV in this command's columns, e.g. from
    /// `scripts/rebound_precision.py`), drawn as dashed curves beside ours.
    #[arg(long, value_name = "FILE.csv")]
    pub peer: Option<PathBuf>,
    /// Runs per point, 1 to 1 000; the median wall time is kept.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1_000))]
    pub repeats: u64,
    /// Output prefix: PREFIX.csv, PREFIX.svg, PREFIX.png, PREFIX.rrd.
    #[arg(
        long,
        value_name = "PREFIX",
        default_value = "recordings/precision",
        conflicts_with = "old_out"
    )]
    pub prefix: PathBuf,
    /// Deprecated spelling of --prefix.
    #[arg(long = "out", value_name = "PREFIX", hide = true)]
    pub old_out: Option<PathBuf>,
}

/// `larson scenes`.
#[derive(Debug, Args)]
pub struct ScenesArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `larson run`. Flags given alongside `--scene` override the scene's values.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// A named scene. Without it: a custom run (fig2's defaults).
    #[arg(long, value_parser = scene())]
    pub scene: Option<String>,
    /// Initial conditions from a CSV file `id,mass,x,y,z,vx,vy,vz` (G = 1) instead of the sphere.
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["scene", "n", "beta", "seed"])]
    pub ic: Option<PathBuf>,
    /// Number of particles [default: 150].
    #[arg(long)]
    pub n: Option<usize>,
    /// α = E_thermal/|W| [default: 0.25].
    #[arg(long)]
    pub alpha: Option<f64>,
    /// β = E_rot/|W| [default: 0.30].
    #[arg(long)]
    pub beta: Option<f64>,
    /// Seed of the initial positions [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// End time in free-fall times [default: 4.0, or the scene's last snapshot].
    #[arg(long, value_name = "T_FF")]
    pub t_end: Option<f64>,
    /// Interact with the k nearest neighbours [default: 1; fig6: 3].
    #[arg(long, value_name = "K")]
    pub neighbours: Option<usize>,
    /// Viscosity coefficient Q [default: 0.5].
    #[arg(long)]
    pub q: Option<f64>,
    /// Capture radius in R0; 0 disables merging [default: 0.005].
    #[arg(long)]
    pub capture_radius: Option<f64>,
    /// Plummer softening length [default: 0].
    #[arg(long)]
    pub softening: Option<f64>,
    /// Fixed time step in code units instead of the adaptive step (refused above 10 million steps unless --force).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Run a fixed step that needs more than 10 million steps all the same.
    #[arg(long)]
    pub force: bool,
    /// The time integrator [default: auto, the cheapest meeting --tolerance].
    #[arg(long, value_parser = choice::<Integrator>())]
    pub integrator: Option<Integrator>,
    /// The gravity pair kernel [default: with gas the fastest that gives the
    /// AVX2 kernel's bits (`avx512` or `avx2`), gravity only the fastest
    /// (`avx512-fast` on AVX-512)]; `scalar`
    /// reproduces a run bitwise on any CPU.
    #[arg(long, value_parser = choice::<Kernel>())]
    pub kernel: Option<Kernel>,
    /// Energy error the run should stay within, for `--integrator auto`
    /// [default: --max-energy-error if given, else 1e-3].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Safety factor of the adaptive step [default: 0.05 with global steps,
    /// 0.035 with block steps; a branch keeps its recording's].
    #[arg(long)]
    pub eta: Option<f64>,
    /// How gravity is summed: `direct` (every pair), `tree` (Barnes–Hut at
    /// --theta) or `auto` [default: direct below 5 000 bodies, the tree from there].
    #[arg(long, value_parser = choice::<larson::physics::params::GravitySolver>())]
    pub gravity_solver: Option<larson::physics::params::GravitySolver>,
    /// The tree's opening angle θ [default: 0.5; accepted (0, 1]].
    #[arg(long)]
    pub theta: Option<f64>,
    /// One global step for every body, or block steps (each body its own
    /// power-of-two step, with the neighbour limiter); `auto` takes block
    /// steps from 1 000 bodies; `block-no-limiter` is the scheme shown to
    /// fail, for comparison [default: global].
    #[arg(long, value_parser = choice::<larson::physics::params::TimeSteps>())]
    pub time_steps: Option<larson::physics::params::TimeSteps>,
    /// IAS15's accuracy parameter: the largest last-term coefficient b₆ a
    /// step may leave, relative to the largest acceleration [default: 1e-9;
    /// accepted (0, 1]].
    #[arg(long)]
    pub epsilon: Option<f64>,
    /// Factor between the virial C² and the applied C² [default: 0.58].
    #[arg(long)]
    pub pressure_calibration: Option<f64>,
    /// Which neighbour pairs push: `union` (every body's k nearest, each pair
    /// once) or `own-neighbour` (each body's own pairs, a mutual pair twice) [default: union].
    #[arg(long, value_parser = choice::<PairRule>())]
    pub pair_rule: Option<PairRule>,
    /// Factor in [0, 1] on the pressure of pairs with a merged body; 0 leaves
    /// merged bodies out of the pressure (viscosity unchanged) [default: 1].
    #[arg(long, value_name = "S")]
    pub merged_pressure: Option<f64>,
    /// Particles a merged body needs to count as an object, at least [default: 2].
    #[arg(long)]
    pub min_particles: Option<u32>,
    /// A merged body counts as an object from this fraction of the initial
    /// Jeans mass N (2 alpha)^1.5 particles (and --min-particles at least);
    /// 0 counts by particles alone [default: 0.1].
    #[arg(long, value_name = "F")]
    pub min_jeans_fraction: Option<f64>,
    /// Gravity only: no pressure, no viscosity and no merging (for comparison with N-body codes).
    #[arg(long, conflicts_with_all = ["capture_radius", "no_gravity"])]
    pub gravity_only: bool,
    /// Switch pressure off.
    #[arg(long)]
    pub no_pressure: bool,
    /// Switch viscosity off.
    #[arg(long)]
    pub no_viscosity: bool,
    /// Switch gravity off.
    #[arg(long)]
    pub no_gravity: bool,
    /// Abort when |energy-budget residual| exceeds this (relative to |E0|).
    #[arg(long, value_name = "X")]
    pub max_energy_error: Option<f64>,
    /// Record the run to FILE: .rrd (Rerun) or .mcap (MCAP), at the cadence of --log-every. May be given twice.
    #[arg(long, value_name = "FILE")]
    pub out: Vec<PathBuf>,
    /// Also stream every recorded step to a running Rerun viewer (`rerun`), live [default URL: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = larson::record::rerun::DEFAULT_VIEWER)]
    pub connect: Option<String>,
    /// Record every K-th step (and always the first, the last and every step with events)
    /// [default: every step while that stays within about 1 GB a file (N = 150), from there a
    /// --log-dt chosen by N and --t-end to stay within it, said on stderr; --log-every 1: every step].
    #[arg(long, value_name = "K")]
    pub log_every: Option<u64>,
    /// Record the first step at or past each multiple of T_FF free-fall times instead of every K-th step (the first, the last and every event step still).
    #[arg(long, value_name = "T_FF", conflicts_with = "log_every")]
    pub log_dt: Option<f64>,
    /// The size the default cadence keeps each recording within, MB (decimal), events aside;
    /// --log-every or --log-dt replace the default, and it with it [default: 1000].
    #[arg(long, value_name = "MB")]
    pub budget_mb: Option<f64>,
    /// Also record the K steps before and the K after each event step, to step through it.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub event_window: u64,
    /// Do not record neighbour pairs and acceleration arrows.
    #[arg(long)]
    pub no_force_diagnostics: bool,
    /// Record the full state (a checkpoint to branch from with --from) at every event step and every K steps; 0: none.
    #[arg(long, value_name = "K", default_value_t = larson::record::DEFAULT_CHECKPOINT_EVERY)]
    pub checkpoint_every: u64,
    /// Continue from the last checkpoint at or before --at in this recording (.rrd or .mcap): bitwise the original run, or a branch with --dt, --eta, --epsilon, --integrator, --tolerance, --kernel, --q, --min-particles, --t-end.
    #[arg(long, value_name = "FILE", requires = "at", conflicts_with_all = ["scene", "ic"])]
    pub from: Option<PathBuf>,
    /// With --from: the time (t_ff) to branch at.
    #[arg(long, value_name = "T_FF", requires = "from")]
    pub at: Option<f64>,
    /// Write the final bodies as CSV in the --ic format.
    #[arg(long, value_name = "FILE.csv")]
    pub final_state: Option<PathBuf>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}
