//! Command-line flags, parsed by clap; help texts teach the conventions.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Shown under the top-level help.
const START_HERE: &str = "Start here:
  bfuse reproduce -o report/                    the paper's whole experiment and its report
  bfuse world show office -o office.png         a picture of the built-in office world
  bfuse sim --start south --cmd 0.4,0.05 -o run.svg
                                                drive the robot with a constant command
  bfuse run --controller examples/left-wall.json -o run.svg --metrics m.json
                                                a hand-written controller follows the left wall
  bfuse demo --style left --direction cw -o left-cw.mcap
                                                the scripted teacher records a demonstration
  bfuse trace info left-cw.mcap                 what a trace (or a ROS 2 bag) holds
  bfuse learn left-cw.mcap --types ROF,AOS,AO -o learned.json
                                                learn the controller the demonstration shows
  bfuse run --controller learned.json --start random-cw -o learned.svg
                                                watch it drive";

/// Learn a robot's navigation policy from one demonstration, as a weighted fusion of
/// simple innate behaviors.
///
/// Units: metres, seconds and radians per second on the command line (as ROS), except
/// the angles a person types, which are degrees: start headings, --laser-yaw and the turn
/// limits of `drive --limits`. Every random choice follows --seed.
#[derive(Debug, Parser)]
#[command(
    name = "bfuse",
    version,
    propagate_version = true,
    max_term_width = 100,
    after_help = START_HERE
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List, draw and export worlds (built-in ones and ROS map_server maps).
    World {
        #[command(subcommand)]
        command: WorldCommand,
    },
    /// Drive the simulated Pioneer 3DX with a constant command and draw the run.
    ///
    /// Example: bfuse sim --world office --start south --cmd 0.4,0 --duration 30 -o run.svg
    #[command(allow_negative_numbers = true)]
    Sim(SimArgs),
    /// Run a controller file in the simulator, draw the run and write its metrics.
    ///
    /// Example: bfuse run --controller examples/left-wall.json --world office --start random --seed 3 --duration 120 -o run.svg --metrics m.json
    #[command(allow_negative_numbers = true)]
    Run(RunArgs),
    /// Show what each behavior primitive proposes at one pose: its heading, whether it is
    /// active, and the resulting BAC (for the primitives of the chosen types).
    ///
    /// Example: bfuse primitives --world office --start south --types ROF,AOS,AO -o p.svg
    #[command(allow_negative_numbers = true)]
    Primitives(PrimitivesArgs),
    /// Record a demonstration by the scripted teacher (a seeded stand-in for a person).
    ///
    /// Styles: left (left wall at about 1.3 m, left turns), right (right wall at about
    /// 1.5 m, right turns), centre (corridor middle; right turns clockwise, left turns
    /// counter-clockwise). The trace is ROS 2 MCAP (see `bfuse trace info`).
    ///
    /// Example: bfuse demo --style left --direction cw --world office --duration 300 --seed 1 -o left-cw.mcap
    ///
    /// The paper's six: bfuse demo --all -o demos/
    #[command(allow_negative_numbers = true)]
    Demo(DemoArgs),
    /// Drive the simulated robot yourself from the keyboard, in real time, and record it.
    ///
    /// ←/→ or A/D steer (the heading ramps while held and relaxes when let go), ↑/W go,
    /// ↓/S or space stop, q (or Esc, Ctrl-C) saves and quits. The live view shows the map,
    /// the laser and each active primitive's proposal.
    ///
    /// Example: bfuse teleop --world office --start south -o mine.mcap
    #[command(allow_negative_numbers = true)]
    Teleop(TeleopArgs),
    /// Learn a controller from a demonstration: the fusion weights of every situation (BAC),
    /// per segment between goal events, and a report of how well they fit.
    ///
    /// Example: bfuse learn left-cw.mcap --types ROF,AOS,AO --estimator pf --seed 1 -o left-cw.json
    ///
    /// A real robot's bag: bfuse learn robot.db3 --scan-topic /base_scan --types AOS,AO,ROT -o mine.json
    #[command(allow_negative_numbers = true)]
    Learn(LearnArgs),
    /// Teach by correction: the scripted teacher demonstrates, a controller is learned, and
    /// then each round the controller drives from random route starts while the teacher
    /// takes over wherever it errs (off its line, heading away, a wall close ahead, stalled)
    /// until the robot is back on its line. The takeovers are recorded and the controller is
    /// learned again from the demonstration and every correction (dataset aggregation).
    ///
    /// Each round prints the takeover seconds and how the controller is judged (the judge's
    /// starts are never corrected on). DIR gets demonstration.mcap, correction-rR-NN.mcap,
    /// controller.json (after the last round) and rounds.json.
    ///
    /// Example: bfuse teach --style centre --direction cw --rounds 2 --budget 60 -o taught/
    #[command(allow_negative_numbers = true)]
    Teach(TeachArgs),
    /// The paper's experiment, judged automatically: learn every subset of the 8 behavior
    /// types from each of the six demonstrations and judge each controller from 5 random
    /// starts on the demonstrated route (2 simulated minutes each).
    ///
    /// Without --quick this is the full experiment: 6 × 255 = 1530 controllers.
    ///
    /// Results go to DIR/results.jsonl, one line per controller as it finishes; a rerun
    /// skips what is there (so an interrupted sweep resumes). Split the work across machines
    /// with --shard K/N (K = 1…N; e.g. a Slurm array or Kubernetes indexed job runs one
    /// shard each) and combine the shards with `bfuse merge`.
    ///
    /// Example: bfuse sweep -o results/ --shard 1/4
    Sweep(SweepArgs),
    /// Judge one controller, or one recorded run, against a demonstrated style and sense,
    /// in any annotated world (see `bfuse world annotate`), by the experiment's rules.
    ///
    /// A controller runs from --runs random starts on the route of --style and --direction
    /// (each --duration simulated seconds, stopping once the verdict is decided). A recorded
    /// run (a demonstration, `run --record`, a real robot's bag) is replayed pose by pose:
    /// ground truth where simulated, else odometry (which must be in the map's frame).
    /// Prints each run's verdict and its reasons; --report writes the same as JSON.
    ///
    /// A controller's starts are also driven by the scripted teacher (with a person's
    /// imperfections): its count is the ceiling there, since a controller learned from it
    /// drives at best as it does.
    ///
    /// Exit code: 0 when it succeeds by the sweep's rule (at least 4 of 5 runs, in
    /// proportion for other --runs; a recording's one run), 1 when it fails, 2 on bad input.
    ///
    /// Example: bfuse judge --controller learned.json --style left --direction cw --world office --runs 5 --seed 1
    ///
    /// A recording: bfuse judge left-cw.mcap --style left --direction cw --world office
    #[command(allow_negative_numbers = true)]
    Judge(JudgeArgs),
    /// Combine the results of sweep shards into one results folder.
    ///
    /// The folders must come from sweeps with the same --seed and the same --quick. A
    /// controller found in several is taken once (results are deterministic, so they agree).
    /// -o may be a new folder or one of the same sweep: what it lacks is added. It says
    /// whether the combined folder is complete.
    ///
    /// Example: bfuse merge shard1/ shard2/ shard3/ shard4/ -o results/
    Merge(MergeArgs),
    /// Rerun the paper's whole experiment and write its report (report.md, index.html,
    /// results.csv, results.json, the trajectory figure and the plots as SVG and PNG, and the
    /// demonstrations learned from in DIR/demos/), our numbers beside the paper's.
    ///
    /// Results are cached in DIR/results: a rerun reuses them (delete the folder to start
    /// cold), and shards combined by `bfuse merge -o DIR/results` are used as they are. A
    /// folder swept with other settings is refused.
    ///
    /// Example: bfuse reproduce -o report/
    Reproduce(ReproduceArgs),
    /// The web app: drive the robot from a browser (keys or a gamepad), see what every
    /// primitive proposes live, record a demonstration, learn from it and watch the learned
    /// controller drive.
    ///
    /// Listens on 127.0.0.1:8080 (this machine only) unless --bind says otherwise; the page
    /// is built in (works offline). Recordings and learned controllers go to --dir.
    ///
    /// Example: bfuse serve --world office --world my_map.yaml --dir recordings/
    Serve(ServeArgs),
    /// Drive a live ROS 2 or ROS 1 robot with a controller: each scan in, a velocity command
    /// out.
    ///
    /// Safety first: no scan for --watchdog seconds ⇒ zero command and a warning; speed
    /// and acceleration limited (a Pioneer's by default); a std_msgs/Bool true on
    /// --estop-topic stops the robot at once (until false); Ctrl-C, SIGTERM, a shutdown
    /// from the master or any error ⇒ a final zero command. --dry-run publishes only on
    /// --preview-topic. ROS 2 (--ros2, the default unless ROS_MASTER_URI is set) joins
    /// ROS_DOMAIN_ID; ROS 1 (--ros1) uses the master at ROS_MASTER_URI, and peers reach this
    /// machine by ROS_IP or ROS_HOSTNAME (default localhost). See docs/real-robot.md.
    ///
    /// --record writes the drive as `bfuse record` writes a demonstration, the commands sent
    /// as /cmd_vel and each --teleop-topic takeover marked: `bfuse learn demo.mcap
    /// drive.mcap` learns from the demonstration and where the person took over.
    ///
    /// Example: bfuse drive --ros2 --controller learned.json --scan-topic /base_scan --dry-run
    #[command(allow_negative_numbers = true)]
    Drive(DriveArgs),
    /// Record a live demonstration from a ROS 2 or ROS 1 robot into a trace (MCAP, ROS 2
    /// messages):
    /// its scan, sonar, odometry and transforms, and the person's velocity commands from any
    /// teleop node. Stop it with Ctrl-C; a killed recording keeps all but its last second.
    ///
    /// Topics are stored under the trace's names (/scan, /cmd_vel, /sonar, /odom, /tf,
    /// /tf_static), so `bfuse learn demo.mcap` needs no topic flags.
    ///
    /// ROS 2 (--ros2) is the default unless ROS_MASTER_URI is set; then ROS 1 (--ros1).
    ///
    /// Example: bfuse record --ros2 -o demo.mcap --scan-topic /base_scan --cmd-topic /teleop/cmd_vel
    #[command(allow_negative_numbers = true)]
    Record(RecordArgs),
    /// Inspect traces: MCAP files of bfuse, any ROS 2 bag (MCAP or .db3) or ROS 1 bag
    /// (.bag) with a LaserScan and a Twist topic.
    Trace {
        #[command(subcommand)]
        command: TraceCommand,
    },
    /// Measure speed on this machine: ray casting, simulator steps, behaviors, learning.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Debug, Subcommand)]
pub enum WorldCommand {
    /// List the built-in worlds.
    List,
    /// Draw a world with its annotations (junctions, starts, tours) as PNG or SVG.
    ///
    /// Example: bfuse world show office -o office.png
    Show(ShowArgs),
    /// Write a world as ROS map_server files (YAML + PGM) plus its annotations.
    ///
    /// The files load back with --world DIR/NAME.yaml. Example: bfuse world export office -o maps/
    Export(ExportArgs),
    /// Derive a map's annotations (corridors, junctions, open areas, circuits, named starts)
    /// from its free space, so the teacher, the judge, sweep and reproduce work there.
    ///
    /// Written beside the YAML as NAME.annotations.json (where --world FILE.yaml finds them)
    /// unless -o says otherwise. The method and its thresholds: docs/annotate.md.
    ///
    /// Example: bfuse world annotate my_map.yaml && bfuse world show my_map.yaml -o my_map.png
    #[command(allow_negative_numbers = true)]
    Annotate(AnnotateArgs),
}

#[derive(Debug, Args)]
pub struct AnnotateArgs {
    /// The map: a ROS map_server YAML file (or a built-in world, to compare with its own).
    #[arg(value_name = "FILE.yaml|NAME")]
    pub map: String,
    /// The annotations file to write [default: NAME.annotations.json beside the YAML].
    #[arg(short, long, value_name = "FILE.json")]
    pub output: Option<PathBuf>,
    /// Least distance from any wall where the robot fits, metres (a passage is twice as
    /// wide at least): the Pioneer's 0.32 m half-diagonal and a little.
    #[arg(long, default_value_t = 0.35, value_name = "M")]
    pub clearance: f64,
    /// Obstacles smaller than this (square metres, grown by the clearance) are not blocks
    /// to go round: pillars, furniture, SLAM noise.
    #[arg(long, default_value_t = 4.0, value_name = "M2")]
    pub min_block: f64,
    /// Free space wider than this many corridor half-widths is an open area.
    #[arg(long, default_value_t = 2.0, value_name = "FACTOR")]
    pub open_factor: f64,
    /// Length of corridor fitted for each branch direction, metres.
    #[arg(long, default_value_t = 3.0, value_name = "M")]
    pub fit_length: f64,
    #[command(flatten)]
    pub unknown: UnknownArgs,
}

/// How a map's unknown cells are read.
#[derive(Debug, Args, Clone, Default)]
pub struct UnknownArgs {
    /// How unknown map cells (a SLAM map's grey) are read: `band` (the default: the fringe a
    /// SLAM map leaves along its walls is free, so a wall is as thick as its occupied cells,
    /// while the outside and unexplored space are obstacles; `band:M` reaches M metres, 0.5 by
    /// default), `obstacle` (every unknown cell), or `free` (every one). Drawn maps have no
    /// unknown cells.
    #[arg(long, default_value = "band", value_name = "band[:M]|obstacle|free")]
    pub unknown: world::UnknownCells,
    /// The same as `--unknown free`.
    #[arg(long)]
    pub unknown_free: bool,
}

impl UnknownArgs {
    /// How unknown cells are read.
    pub fn cells(&self) -> world::UnknownCells {
        if self.unknown_free {
            world::UnknownCells::Free
        } else {
            self.unknown
        }
    }
}

/// Which world to use and how to read it.
#[derive(Debug, Args, Clone)]
pub struct WorldArgs {
    /// A built-in world (see `bfuse world list`) or a ROS map YAML file; annotations are
    /// read from NAME.annotations.json beside the YAML when present.
    #[arg(long, default_value = "office", value_name = "NAME|FILE.yaml")]
    pub world: String,
    #[command(flatten)]
    pub unknown: UnknownArgs,
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    /// A built-in world or a ROS map YAML file.
    #[arg(value_name = "NAME|FILE.yaml")]
    pub world: String,
    /// Output picture; the extension picks the format (.png or .svg).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub unknown: UnknownArgs,
    /// Draw these annotations (e.g. from `bfuse world annotate -o`) instead of the world's.
    #[arg(long, value_name = "FILE.json")]
    pub annotations: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A built-in world or a ROS map YAML file.
    #[arg(value_name = "NAME|FILE.yaml")]
    pub world: String,
    /// Output folder (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Where a run starts, and the seed of every random choice.
#[derive(Debug, Args, Clone)]
pub struct StartArgs {
    /// Start pose: a named start of the world, "x,y,deg" (metres, metres, degrees), or
    /// "random": a random point of one of the world's circuits, heading along it ± 30° (on a
    /// map without annotations: a random cell 0.6 m or more from any obstacle, any heading);
    /// "random-cw" / "random-ccw": the same on the circuits going round in that sense
    /// (refused on a map without them).
    #[arg(
        long = "start",
        default_value = "random",
        value_name = "NAME|x,y,deg|random[-cw|-ccw]",
        allow_hyphen_values = true
    )]
    pub pose: String,
    /// Seed of every random choice (start pose, sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Where and how a simulated run starts, and where its picture goes.
#[derive(Debug, Args)]
pub struct RunSetup {
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub start: StartArgs,
    /// Picture of the run (map, trajectory, final scan); .svg or .png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("live").args(["ros1", "ros2"]))]
pub struct SimArgs {
    #[command(flatten)]
    pub setup: RunSetup,
    /// Constant command "V,W": forward speed in m/s and turn rate in rad/s (clamped to the
    /// Pioneer's 0.5 m/s and 90°/s) [default: 0.4,0; not with --ros1, which follows /cmd_vel].
    #[arg(long, value_name = "V,W", allow_hyphen_values = true)]
    pub cmd: Option<String>,
    /// Simulated seconds to run, in steps of 0.1 s (at most a simulated day); default 60,
    /// with --ros1 until stopped.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Run as a ROS 1 node (/bfuse_sim) in place of Stage, as stage_ros does: publish /scan,
    /// /sonar, /odom, /tf, /tf_static, /clock, /map, /ground_truth, /bfuse/behaviors and
    /// /bfuse/events, follow /cmd_vel (zero after 0.5 s without one), and set
    /// /use_sim_time. The master is ROS_MASTER_URI; peers reach this machine by ROS_IP or
    /// ROS_HOSTNAME.
    #[arg(long, conflicts_with = "ros2")]
    pub ros1: bool,
    /// Run as a ROS 2 node (bfuse_sim) in place of a Gazebo robot: the same topics as
    /// --ros1 (plus /bfuse/markers), /tf_static and /map transient-local, following
    /// /cmd_vel. The node joins ROS_DOMAIN_ID; ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (or
    /// ROS_LOCALHOST_ONLY=1) keeps it on this machine.
    #[arg(long)]
    pub ros2: bool,
    /// With --ros1 or --ros2: simulated seconds per wall-clock second (1 = real time); 0
    /// runs as fast as it can [default: 1].
    #[arg(long, value_name = "FACTOR", requires = "live")]
    pub rate: Option<f64>,
    /// Turn on Stage-style sensor noise: "CONST,PROP,ANGLE_DEG" standard deviations
    /// (metres, fraction of the range, degrees), e.g. 0.01,0.01,0.5.
    #[arg(long, value_name = "C,P,DEG", allow_hyphen_values = true)]
    pub noise: Option<String>,
    /// CSV of the poses, one row per step: t, x, y, theta_deg, v, omega, stalled.
    #[arg(long)]
    pub poses: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The controller file (JSON, format bfuse-controller/1; see docs/controller-format.md).
    #[arg(long, value_name = "FILE.json")]
    pub controller: PathBuf,
    #[command(flatten)]
    pub setup: RunSetup,
    /// Simulated seconds to run, in steps of 0.1 s (at most a simulated day).
    #[arg(long, default_value_t = 120.0)]
    pub duration: f64,
    /// Metrics as JSON: duration_s, steps, distance_m, collisions (steps whose move was
    /// refused), stalls (runs of refused moves), mlw_m / mrw_m (mean left / right wall distance
    /// from the ±90° beams, every reading kept), mlw_filtered_m / mrw_filtered_m (without
    /// junction openings), fallback_share (steps run on a neighbouring BAC's weights).
    #[arg(long, value_name = "FILE.json")]
    pub metrics: Option<PathBuf>,
    /// Record the run as a trace (ROS 2 MCAP, the format of `bfuse demo`), so a known
    /// controller's run can be learned back.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct DemoArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// Driving style: left, right or centre.
    #[arg(long, default_value = "left", value_name = "left|right|centre")]
    pub style: String,
    /// Sense of the tour: cw (clockwise) or ccw (counter-clockwise).
    #[arg(long, default_value = "cw", value_name = "cw|ccw")]
    pub direction: String,
    /// Simulated seconds to drive, in steps of 0.1 s.
    #[arg(long, default_value_t = 300.0)]
    pub duration: f64,
    /// Seed of the teacher's imperfections (with --all, of each of the six, as `bfuse
    /// reproduce --seed` records them).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start pose (a named start, "x,y,deg" or "random"); by default the middle of the
    /// route's longest straight, heading along it.
    #[arg(long, value_name = "NAME|x,y,deg|random", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Drive the ideal line: no lag, noise, over-correction, drift or inconsistency.
    #[arg(long)]
    pub perfect: bool,
    /// How much the kept wall distance changes from one corridor to the next, 0 to 1.
    #[arg(long, default_value_t = 0.3)]
    pub inconsistency: f64,
    /// Show recoveries (DART): perturb the teacher's drive this many times a minute, for
    /// 0.8–1.6 s each (a 25–45° push toward the wall, or its turn withheld), and let it
    /// recover. The perturbations are marked on /bfuse/events; `bfuse learn` leaves their
    /// steps out and learns the recoveries. 0, the default, perturbs nothing; 4 is a start.
    #[arg(long, default_value_t = 0.0, value_name = "RATE")]
    pub recoveries: f64,
    /// Write the paper's six demonstrations into the folder -o, {left,right,centre}-{cw,ccw}.mcap:
    /// with the defaults, the very demonstrations `bfuse reproduce` (same --seed) learns from.
    #[arg(long)]
    pub all: bool,
    /// The trace file (.mcap), or with --all the folder.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Drive the simulated robot from the keyboard in real time and record the demonstration.
///
/// ←/→ or A/D steer while held, ↑/W go, ↓/S stop, q saves and quits. Key presses are ramped
/// into analog commands (never bang-bang), in the controller's form: v falls as the turn
/// grows. Example: bfuse teleop --world office --start south -o mine.mcap
#[derive(Debug, Args)]
pub struct TeleopArgs {
    /// The world to drive in.
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub start: StartArgs,
    /// The demonstration trace to write (MCAP; `bfuse trace info FILE` reads it).
    #[arg(short, long, value_name = "FILE.mcap")]
    pub output: PathBuf,
    /// Stop and save after this many seconds (real time, which is simulated time here);
    /// at most 86400.
    #[arg(long, default_value_t = 1800.0, value_name = "SECONDS")]
    pub max_duration: f64,
    /// No live view: one status line a second on stderr (keys are read all the same).
    #[arg(long)]
    pub no_view: bool,
    /// Correct this learned controller (bfuse-controller/1): it drives, a steering key takes
    /// over, a second without one hands back; the takeovers are marked in the trace.
    #[arg(long, value_name = "FILE.json")]
    pub controller: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct LearnArgs {
    /// The demonstration: .mcap (bfuse or ROS 2), a ROS 2 .db3 bag or a ROS 1 .bag. Give
    /// several (a demonstration and its corrections, `bfuse teach` writes them) to pool their
    /// steps BAC by BAC; they must meet the same goals in the same order.
    #[arg(required = true, num_args = 1.., value_name = "TRACE")]
    pub traces: Vec<PathBuf>,
    #[command(flatten)]
    pub read: TraceReadArgs,
    #[command(flatten)]
    pub selection: TypesArgs,
    /// pf (the paper's particle filter), pf-gauss (the filter with --likelihood gaussian, the
    /// sweep's name), ls (least squares) or nm (Nelder–Mead).
    #[arg(long, default_value = "pf", value_name = "pf|pf-gauss|ls|nm")]
    pub estimator: String,
    /// Seed of every random choice of the estimator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The controller file to write (JSON, bfuse-controller/1).
    #[arg(short, long, value_name = "FILE.json")]
    pub output: PathBuf,
    /// The learning report as JSON too.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// A chart of the learned weights of the BACs with the most steps, each with its
    /// posterior spread; .svg or .png.
    #[arg(long, value_name = "FILE.svg|.png")]
    pub plot: Option<PathBuf>,
    /// BACs seen for fewer steps fall back to their nearest well-learned neighbour.
    #[arg(long, default_value_t = 10)]
    pub min_steps: u64,
    /// Near/far threshold of the preconditions, metres (the paper's 2), or chosen on the
    /// demonstration alone (never the judge, never ground truth), printed and written into
    /// the controller: `auto` from 1 to 3 m by blocked cross-validation of the held-out
    /// heading error (five blocks, each held out once); `steady` from 2 to 3 m where the BAC
    /// changes least (the paper's 2 unless another cuts the BAC runs by a quarter).
    #[arg(long, default_value = "2", value_name = "M|auto|steady")]
    pub dmax: String,
    /// Half-width of a band around dmax that a precondition must cross to change, metres,
    /// against BAC flicker; carried by the controller as `hysteresis_m` (0 = off, the
    /// paper's setting; below --dmax).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub hysteresis: f64,
    /// Cut segments where the laser sees a junction come into sight (an opening beyond 4 m
    /// on either side, or something within 1 m ahead) and go out of it, rather than at the
    /// trace's goal events: the controller gets a corridor node and a junction node that
    /// take turns (`"cycle": true`), so corridor and junction steps get weights of their own.
    #[arg(long)]
    pub sensed_goals: bool,
    /// Threads (default: all cores); the result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// pf: number of particles.
    #[arg(long, default_value_t = 300)]
    pub particles: usize,
    /// pf: systematic, stratified, multinomial or residual.
    #[arg(long, default_value = "systematic")]
    pub resampling: String,
    /// pf: resample only when the effective sample size is below this share of the
    /// particles (1 = at every step).
    #[arg(long, default_value_t = 1.0)]
    pub ess_threshold: f64,
    /// pf: the paper's α = (2 − D)/2, or gaussian exp(−D²/2σ²).
    #[arg(long, default_value = "paper", value_name = "paper|gaussian")]
    pub likelihood: String,
    /// pf: σ of the Gaussian likelihood (D is a distance between unit vectors).
    #[arg(long, default_value_t = 0.1)]
    pub likelihood_sigma: f64,
    /// pf: noise at the start (it anneals to 0.002 unless --plain).
    #[arg(long, default_value_t = 0.1)]
    pub sigma: f64,
    /// pf: the paper's plain form: fixed noise, one pass, the last posterior mean.
    #[arg(long)]
    pub plain: bool,
    /// pf: share of the updates before the posterior mean is averaged (0 to 1).
    #[arg(long, default_value_t = 0.5)]
    pub burn_in: f64,
    /// pf: the fewest updates (a BAC's steps are taken in passes until this many).
    #[arg(long, default_value_t = 600)]
    pub min_updates: usize,
    /// ls: unconstrained, negative weights clipped to 0 (default: non-negative).
    #[arg(long)]
    pub unconstrained: bool,
}

#[derive(Debug, Subcommand)]
pub enum TraceCommand {
    /// Duration, steps, topics, the BAC histogram and warnings of a trace.
    ///
    /// Example: bfuse trace info left-cw.mcap
    /// A real robot's bag: bfuse trace info run.db3 --scan-topic /base_scan --cmd-topic /teleop/cmd_vel
    #[command(allow_negative_numbers = true)]
    Info(TraceInfoArgs),
    /// Draw a trace's path coloured by BAC (on its /map if it has one).
    ///
    /// Example: bfuse trace render left-cw.mcap -o left-cw.svg
    #[command(allow_negative_numbers = true)]
    Render(TraceRenderArgs),
}

/// Where the laser sits on the robot, when the flags say (else /tf_static says).
#[derive(Debug, Args)]
pub struct MountingArgs {
    /// Laser position on the robot "X,Y", metres (overrides /tf_static).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub laser_offset: Option<String>,
    /// Laser yaw on the robot, degrees (overrides /tf_static).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub laser_yaw: Option<f64>,
    /// The laser is mounted upside down (its beams run clockwise).
    #[arg(long)]
    pub laser_upside_down: bool,
}

/// How to read a trace or a bag.
#[derive(Debug, Args)]
pub struct TraceReadArgs {
    /// The LaserScan topic.
    #[arg(long, default_value = "/scan")]
    pub scan_topic: String,
    /// The velocity command topic (geometry_msgs Twist or TwistStamped).
    #[arg(long, default_value = "/cmd_vel")]
    pub cmd_topic: String,
    #[command(flatten)]
    pub mounting: MountingArgs,
    /// A command older than this at a scan's time no longer counts, seconds.
    #[arg(long, default_value_t = 0.5)]
    pub max_command_age: f64,
}

#[derive(Debug, Args)]
pub struct TraceInfoArgs {
    /// The trace: .mcap (bfuse or ROS 2), a ROS 2 .db3 bag or a ROS 1 .bag.
    pub trace: PathBuf,
    #[command(flatten)]
    pub read: TraceReadArgs,
    /// How many BACs to list.
    #[arg(long, default_value_t = 12)]
    pub top: usize,
}

#[derive(Debug, Args)]
pub struct TraceRenderArgs {
    /// The trace: .mcap (bfuse or ROS 2), a ROS 2 .db3 bag or a ROS 1 .bag.
    pub trace: PathBuf,
    #[command(flatten)]
    pub read: TraceReadArgs,
    /// Output picture, .svg or .png.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// The behavior types a command uses.
#[derive(Debug, Args)]
pub struct TypesArgs {
    /// Behavior types to use, comma-separated, from ROF, ROR, AOS, AO, ROT, RONT, RON, AON
    /// (each brings its left and right versions).
    #[arg(
        long,
        default_value = "ROF,ROR,AOS,AO,ROT,RONT,RON,AON",
        value_name = "TYPES"
    )]
    pub types: String,
}

#[derive(Debug, Args)]
pub struct PrimitivesArgs {
    #[command(flatten)]
    pub setup: RunSetup,
    #[command(flatten)]
    pub selection: TypesArgs,
    /// Near/far threshold of the preconditions, metres.
    #[arg(long, default_value_t = 2.0)]
    pub dmax: f64,
}

/// What every experiment command shares.
#[derive(Debug, Args, Clone)]
pub struct ExperimentArgs {
    /// Seed of the demonstrations (as `bfuse demo --seed`), of learning (as `bfuse learn
    /// --seed`) and of the random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The quick subset: the left-wall clockwise demonstration and one other (centre
    /// clockwise) with every subset of up to three types and the full set, judged from 5
    /// starts for 1 simulated minute.
    #[arg(long)]
    pub quick: bool,
    /// Threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// The world: a built-in one (`bfuse world list`: `office`, `office-4m`, or
    /// `office:corridor=W` for corridors W m wide) or a map YAML with its annotations.
    #[command(flatten)]
    pub world: WorldArgs,
    /// The estimator: pf (the paper's particle filter), pf-gauss (the filter with a Gaussian
    /// likelihood, σ = 0.1), ls (least squares), nm (Nelder–Mead). `reproduce` takes a list
    /// (e.g. pf,pf-gauss,ls,nm): the first makes the report, and a table sets all of them
    /// side by side on the same judge.
    #[arg(
        long,
        default_value = "pf",
        value_delimiter = ',',
        value_name = "NAME[,NAME…]"
    )]
    pub estimator: Vec<String>,
    #[command(flatten)]
    pub remedies: RemedyArgs,
}

/// How the demonstrations are shown and the controllers learned, beside the paper's protocol
/// (issue 29's remedies): shared by the experiment's commands and `teach`.
#[derive(Debug, Args, Clone, PartialEq)]
pub struct RemedyArgs {
    /// The protocol: `paper` (dmax 2 m, demonstrations without perturbations; the other
    /// flags here change it) or `bfuse`, the setting recommended from issue 29's
    /// measurements in the 4 m office (`--dmax steady`; docs/experiment.md, *Remedies side by
    /// side*), which the other flags do not combine with.
    #[arg(long, default_value = "paper", value_name = "paper|bfuse")]
    pub method: String,
    /// Near/far threshold of the preconditions, metres, as `bfuse learn --dmax`: every
    /// controller is learned with it and carries it into its judged runs (2, the paper's).
    /// `auto` fits one to each demonstration by cross-validation of its held-out heading
    /// error, `steady` where its BAC changes least (all eight types; never the judge), for
    /// all of its subsets.
    #[arg(long, default_value = "2", value_name = "M|auto|steady")]
    pub dmax: String,
    /// Half-width of the preconditions' hysteresis band around dmax, metres, as `bfuse learn
    /// --hysteresis`: every controller is learned with it and carries it into its judged runs
    /// (0 = off, the paper's setting; below --dmax).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub hysteresis: f64,
    /// Demonstrations that show recoveries, as `bfuse demo --recoveries`: the teacher's drive
    /// is perturbed this many times a minute and it recovers (0 = none, the paper's protocol).
    #[arg(long, default_value_t = 0.0, value_name = "RATE")]
    pub recoveries: f64,
    /// Segments cut by goals the laser sees, as `bfuse learn --sensed-goals`: every
    /// controller gets a corridor node and a junction node, taken in turn (off, the paper's
    /// protocol: one node for a demonstration without goal events).
    #[arg(long)]
    pub sensed_goals: bool,
}

impl RemedyArgs {
    /// `--method bfuse` with nothing else set.
    pub fn bfuse() -> RemedyArgs {
        RemedyArgs {
            method: "bfuse".to_string(),
            ..RemedyArgs::default()
        }
    }
}

impl Default for RemedyArgs {
    /// The paper's protocol.
    fn default() -> RemedyArgs {
        RemedyArgs {
            method: "paper".to_string(),
            dmax: "2".to_string(),
            hysteresis: 0.0,
            recoveries: 0.0,
            sensed_goals: false,
        }
    }
}

/// A style and the sense it goes round in: the route judged or taught.
#[derive(Debug, Args)]
pub struct RouteArgs {
    /// The demonstrated style: left, right or centre.
    #[arg(long, value_name = "left|right|centre")]
    pub style: String,
    /// The sense it goes round in: cw (clockwise) or ccw (counter-clockwise).
    #[arg(long, value_name = "cw|ccw")]
    pub direction: String,
}

impl RouteArgs {
    /// The style and sense named, or a one-line error naming the flag.
    pub fn parse(&self) -> anyhow::Result<(teacher::Style, world::Sense)> {
        use anyhow::Context;
        Ok((
            self.style.parse().context("--style")?,
            self.direction.parse().context("--direction")?,
        ))
    }
}

#[derive(Debug, Args)]
pub struct TeachArgs {
    #[command(flatten)]
    pub route: RouteArgs,
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub selection: TypesArgs,
    /// Rounds of correction (0: only the demonstration, as `bfuse learn`).
    #[arg(long, default_value_t = 2)]
    pub rounds: usize,
    /// Simulated seconds the teacher may take over per round.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub budget: f64,
    /// The estimator: pf, pf-gauss, ls or nm (as `bfuse reproduce --estimator`).
    #[arg(long, default_value = "pf")]
    pub estimator: String,
    /// Seed of the demonstration, of learning and of the starts (as `bfuse reproduce --seed`).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub remedies: RemedyArgs,
    /// The folder to write the traces, the controller and the rounds into.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Only shard K of N (K = 1…N): every N-th controller.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The results folder (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = "results")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
pub struct JudgeArgs {
    /// A recorded run to judge: .mcap (bfuse or ROS 2), a ROS 2 .db3 bag or a ROS 1 .bag.
    #[arg(
        value_name = "TRACE",
        conflicts_with = "controller",
        required_unless_present = "controller"
    )]
    pub trace: Option<PathBuf>,
    /// A controller to run and judge (JSON, bfuse-controller/1).
    #[arg(long, value_name = "FILE.json")]
    pub controller: Option<PathBuf>,
    #[command(flatten)]
    pub route: RouteArgs,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Judged runs of a controller, each from its own random start.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated seconds per run of a controller.
    #[arg(long, default_value_t = 120.0)]
    pub duration: f64,
    /// Where a recorded run's poses come from: ground-truth (simulation), tf (a real
    /// robot's map → odom → base_link on /tf, e.g. from AMCL), odom (/odom, which must be in
    /// the map's frame), or auto: the first of these the recording has.
    #[arg(long, default_value = "auto", value_name = "auto|ground-truth|tf|odom")]
    pub poses: String,
    /// The verdicts as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub read: TraceReadArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Results folders written by `bfuse sweep` (the shards).
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<PathBuf>,
    /// The folder to write the combined results into.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Worlds to offer (built-in names or ROS map YAML files); repeat for several; the first
    /// is where a page starts.
    #[arg(long, default_value = "office", value_name = "NAME|FILE.yaml")]
    pub world: Vec<String>,
    #[command(flatten)]
    pub unknown: UnknownArgs,
    /// Address and port to listen on; anything but a loopback address lets other machines
    /// drive the robot and write into --dir.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR:PORT")]
    pub bind: String,
    /// Folder for recordings (demo-*.mcap) and learned controllers (created with the first
    /// recording).
    #[arg(long, default_value = "recordings", value_name = "DIR")]
    pub dir: PathBuf,
    /// The most tabs (sessions, each a simulator at 10 Hz) open at once; one more is refused
    /// with a page and a close message naming this limit. A 2-core machine holds the default
    /// at a sixth of one core (docs/reliability.md).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub max_sessions: usize,
}

/// Where the robot's topics are.
#[derive(Debug, Args)]
pub struct RobotTopics {
    /// The robot's LaserScan topic.
    #[arg(long, default_value = "/scan", value_name = "TOPIC")]
    pub scan_topic: String,
    /// The robot's sonar topic (sensor_msgs/Range, frames sonar_N); "" for none.
    #[arg(long, default_value = "/sonar", value_name = "TOPIC")]
    pub sonar_topic: String,
}

#[derive(Debug, Args)]
pub struct DriveArgs {
    /// The controller file (JSON, format bfuse-controller/1), e.g. from `bfuse learn`.
    #[arg(long, value_name = "FILE.json")]
    pub controller: PathBuf,
    #[command(flatten)]
    pub topics: RobotTopics,
    /// Where velocity commands go (geometry_msgs/Twist).
    #[arg(long, default_value = "/cmd_vel", value_name = "TOPIC")]
    pub cmd_topic: String,
    /// The emergency stop (std_msgs/Bool): true stops the robot at once, false releases.
    #[arg(long, default_value = "/e_stop", value_name = "TOPIC")]
    pub estop_topic: String,
    /// A person's teleop node (geometry_msgs/Twist): a non-zero command on it takes over from
    /// the controller and goes to the robot while fresh; a second without one hands back.
    #[arg(long, value_name = "TOPIC")]
    pub teleop_topic: Option<String>,
    /// Publish commands only on --preview-topic, never on --cmd-topic.
    #[arg(long)]
    pub dry_run: bool,
    /// Where --dry-run publishes.
    #[arg(long, default_value = "/bfuse/cmd_vel_preview", value_name = "TOPIC")]
    pub preview_topic: String,
    /// Seconds without a scan after which the command is zero.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    pub watchdog: f64,
    /// Speed and acceleration limits "V,W,A,B": m/s, deg/s, m/s², deg/s² (a Pioneer 3DX's:
    /// 0.5 m/s, 90°/s, ARIA's default 0.3 m/s² and 100°/s²).
    #[arg(
        long,
        default_value = "0.5,90,0.3,100",
        value_name = "V,W,A,B",
        allow_hyphen_values = true
    )]
    pub limits: String,
    /// Stop after this many wall-clock seconds (default: until stopped).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Also write the drive as a trace, as `bfuse record` does: the scans, sonar, tf and
    /// odometry, the commands sent and the --teleop-topic takeovers, a correction to learn from.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub trace: LiveTraceArgs,
    #[command(flatten)]
    pub mounting: MountingArgs,
    #[command(flatten)]
    pub link: LinkArgs,
}

/// Which middleware the robot speaks.
#[derive(Debug, Args)]
pub struct LinkArgs {
    /// Speak ROS 1 (the master at ROS_MASTER_URI; this machine reached as ROS_IP or
    /// ROS_HOSTNAME). The default when ROS_MASTER_URI is set.
    #[arg(long, conflicts_with = "ros2")]
    pub ros1: bool,
    /// Speak ROS 2 (DDS: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE or ROS_LOCALHOST_ONLY).
    /// The default when ROS_MASTER_URI is not set.
    #[arg(long)]
    pub ros2: bool,
}

#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The trace to write (.mcap).
    #[arg(short, long, value_name = "FILE.mcap")]
    pub output: PathBuf,
    #[command(flatten)]
    pub topics: RobotTopics,
    /// The person's velocity commands (Twist or TwistStamped), from any teleop node.
    #[arg(long, default_value = "/cmd_vel", value_name = "TOPIC")]
    pub cmd_topic: String,
    /// Stop after this many wall-clock seconds (default: until Ctrl-C).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub trace: LiveTraceArgs,
    #[command(flatten)]
    pub link: LinkArgs,
}

/// What a live recording keeps beside the scans and commands, and on which clock.
#[derive(Debug, Args)]
pub struct LiveTraceArgs {
    /// The robot's odometry (nav_msgs/Odometry), recorded as /odom (drive: with --record);
    /// "" for none.
    #[arg(long, default_value = "/odom", value_name = "TOPIC")]
    pub odom_topic: String,
    /// ROS 2: stamp messages on /clock's time, as a node with use_sim_time:=true does (ROS 1
    /// reads the /use_sim_time parameter).
    #[arg(long)]
    pub use_sim_time: bool,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Demonstration seeds to set side by side (e.g. 1,2,3): the first makes the report (in
    /// place of --seed), and a table shows how far the counts move with the demonstration.
    #[arg(long, value_delimiter = ',', value_name = "N[,N…]")]
    pub seeds: Vec<u64>,
    /// Also sweep each of issue 29's remedies (--recoveries 4, --dmax auto, --dmax steady,
    /// --dmax steady --recoveries 4, --sensed-goals and --dmax steady --sensed-goals) for
    /// every seed of --seeds (or --seed), and set them beside the paper's protocol in a
    /// table: the worst seed's successes, stall share and agreement, and each one's time.
    /// Six more sweeps a seed, each in a folder of its own
    /// beside results/ (resumed on a rerun); the report itself stays the paper's protocol.
    #[arg(long)]
    pub remedies: bool,
    /// The report folder (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = "report")]
    pub output: PathBuf,
    /// Also judge, in this other annotated world, every controller that succeeded where it
    /// was learned (same demonstration, same seed), and add a transfer section.
    #[arg(long, value_name = "NAME|FILE.yaml")]
    pub transfer_world: Option<String>,
    /// Rounds of teaching by correction (as `bfuse teach`) for every controller, after the
    /// paper's protocol: a table of successes after 0, 1, …, R rounds, the takeover seconds
    /// and the stall share (0: none; the report stays the paper's protocol either way).
    #[arg(long, default_value_t = 0, value_name = "R")]
    pub rounds: usize,
    /// Simulated seconds of takeover per round and controller, with --rounds.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub budget: f64,
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Rays per second of the range query (range_libc's protocol: random free cells,
    /// random headings, seed 42).
    ///
    /// Example: bfuse bench raycast --map crates/world/tests/data/basement_hallways_5cm.yaml --max-range 8
    #[command(allow_negative_numbers = true)]
    Raycast(RaycastArgs),
    /// Simulator steps per second: kinematics, collision, 181 laser beams and 16 sonars.
    Step(StepArgs),
    /// Time of all 14 primitives + BAC + fusion on one 181-beam scan (scans recorded in
    /// the office first, then timed).
    Behaviors(BehaviorsArgs),
    /// Time of the particle filter (500 particles, a 3000-step BAC, all 14 primitives
    /// active) and of learning all 255 type subsets of a 5-minute demonstration.
    Learn(LearnBenchArgs),
    /// Time of `world annotate` on a large generated map (a lattice of corridors with
    /// specks), on one thread.
    ///
    /// Example: taskset -c 1 bfuse bench annotate --side 1000
    Annotate(AnnotateBenchArgs),
    /// How many sessions `bfuse serve` holds: it starts the server on a loopback port of its
    /// own, teleoperates each session at 10 Hz, and measures step latency, frames dropped,
    /// the server's CPU and memory (docs/reliability.md).
    ///
    /// Example: bfuse bench serve --sessions 1,10,50,100 --seconds 60
    Serve(ServeBenchArgs),
}

#[derive(Debug, Args)]
pub struct ServeBenchArgs {
    /// Sessions open at once, a level each, e.g. 1,10,50,100 (a fresh server for each).
    #[arg(long, default_value = "1,10,50,100", value_name = "N,N,...")]
    pub sessions: String,
    /// Seconds measured at each level, once every session is greeted.
    #[arg(long, default_value_t = 60)]
    pub seconds: u64,
    /// The server's --max-sessions (default: the largest level).
    #[arg(long, value_name = "N")]
    pub max_sessions: Option<usize>,
    /// Sessions come and go (each held a seeded 1 to 10 s, then opened again): a soak.
    #[arg(long)]
    pub churn: bool,
    /// Seconds between samples of the server's memory.
    #[arg(long, default_value_t = 10)]
    pub sample: u64,
    /// Fail if the server's memory grows by more than this many MB after the first sample.
    #[arg(long, value_name = "MB")]
    pub rss_growth_limit: Option<f64>,
    /// The world the server offers.
    #[arg(long, default_value = "office", value_name = "NAME|FILE.yaml")]
    pub world: String,
    /// Seed of when each drive message goes within its 100 ms (and, with --churn, how long
    /// each session is held).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Debug, Args)]
pub struct AnnotateBenchArgs {
    /// Cells along each side of the map.
    #[arg(long, default_value_t = 1000)]
    pub side: usize,
    /// Timed runs (each reported: median and range).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Seed of the specks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Debug, Args)]
pub struct LearnBenchArgs {
    /// Timed repetitions of the single filter; their minimum, median and maximum are reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Threads for the 255 subsets.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Skip the 255-subset part.
    #[arg(long)]
    pub filter_only: bool,
    #[command(flatten)]
    pub runs: ProcessesArgs,
}

#[derive(Debug, Args)]
pub struct RaycastArgs {
    /// A ROS map YAML file or a built-in world.
    #[arg(long, value_name = "FILE.yaml|NAME")]
    pub map: String,
    /// Maximum range, metres.
    #[arg(long, default_value_t = 8.0)]
    pub max_range: f64,
    /// Number of rays.
    #[arg(long, default_value_t = 400_000)]
    pub rays: usize,
    /// Seed for ray origins and headings.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Timed passes; their minimum, median and maximum are reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    #[command(flatten)]
    pub runs: ProcessesArgs,
}

/// How many fresh processes a benchmark runs in.
#[derive(Debug, Args)]
pub struct ProcessesArgs {
    /// Run the benchmark in N fresh processes one after the other and report the spread of
    /// their medians (memory placement is decided per process). Pin them with
    /// `taskset -c 1 bfuse bench …`: children inherit the affinity.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub processes: usize,
}

#[derive(Debug, Args)]
pub struct StepArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// Steps timed in each pass (a run restarts every 600 steps from a random start).
    #[arg(long, default_value_t = 40_000)]
    pub steps: usize,
    /// Timed passes over the same starts; their minimum, median and maximum are reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Seed for start poses.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Without the sonar ring (a laser-only robot, as the peers simulate it).
    #[arg(long)]
    pub no_sonar: bool,
    #[command(flatten)]
    pub runs: ProcessesArgs,
}

#[derive(Debug, Args)]
pub struct BehaviorsArgs {
    /// Scans to record (from a left-wall run in the office) and time.
    #[arg(long, default_value_t = 3000)]
    pub scans: usize,
    /// Timed passes over the scans; their minimum, median and maximum are reported.
    #[arg(long, default_value_t = 20)]
    pub repeat: usize,
    #[command(flatten)]
    pub runs: ProcessesArgs,
}
