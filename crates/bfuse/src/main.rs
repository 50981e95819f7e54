//! `bfuse`: the command-line edge of the toolkit.
//!
//! `main` is `run(parse())` mapped to an exit code: 0 on success, 2 on any error (bad
//! input included), with the error printed as one line naming the file, field and value;
//! `judge` exits 1 when what it judges fails. Only this binary (and the web server) touch
//! the filesystem.

// The commands: each imports only the shared modules below, never another command.
mod annotating;
mod bench;
mod controllers;
mod demo;
mod judging;
mod learning;
mod loadtest;
mod reproduce;
mod ros;
mod simulate;
mod sweeping;
mod teaching;
mod teleop;
mod traces;
mod web;
mod worlds;

// Shared by the commands.
mod bounds;
mod cli;
mod files;
mod picture;
mod recording;
mod results;
mod scene;

use std::process::ExitCode;

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    let cli = <cli::Cli as clap::Parser>::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    use cli::{BenchCommand, Command, TraceCommand, WorldCommand};
    let done = match cli.command {
        Command::World { command } => match command {
            WorldCommand::List => worlds::list(),
            WorldCommand::Show(args) => worlds::show(&args),
            WorldCommand::Export(args) => worlds::export(&args),
            WorldCommand::Annotate(args) => annotating::annotate(&args),
        },
        Command::Sim(args) if args.ros1 || args.ros2 => ros::sim(&args),
        Command::Sim(args) => simulate::sim(&args),
        Command::Run(args) => controllers::run(&args),
        Command::Primitives(args) => controllers::primitives(&args),
        Command::Demo(args) => demo::demo(&args),
        Command::Teleop(args) => teleop::teleop(&args),
        Command::Learn(args) => learning::learn(&args),
        Command::Teach(args) => teaching::teach(&args),
        Command::Sweep(args) => sweeping::sweep(&args),
        Command::Merge(args) => sweeping::merge(&args),
        // The one command whose outcome is its exit code: scripts branch on a verdict.
        Command::Judge(args) => return judging::judge(&args),
        Command::Reproduce(args) => reproduce::reproduce(&args),
        Command::Serve(args) => web::serve(&args),
        Command::Drive(args) => ros::drive(&args),
        Command::Record(args) => ros::record(&args),
        Command::Trace { command } => match command {
            TraceCommand::Info(args) => traces::info(&args),
            TraceCommand::Render(args) => traces::render(&args),
        },
        Command::Bench { command } => match command {
            BenchCommand::Raycast(args) => bench::raycast(&args),
            BenchCommand::Step(args) => bench::step(&args),
            BenchCommand::Behaviors(args) => bench::behaviors(&args),
            BenchCommand::Learn(args) => bench::learn(&args),
            BenchCommand::Annotate(args) => bench::annotate(&args),
            BenchCommand::Serve(args) => loadtest::serve(&args),
        },
    };
    done.map(|()| ExitCode::SUCCESS)
}

/// `bfuse trace info x.mcap | head` closes the pipe early; printing then fails, and Rust's
/// `println!` panics. That is not an error of bfuse: stop quietly with the status a shell
/// expects of a process whose reader went away (128 + SIGPIPE).
fn quiet_on_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
