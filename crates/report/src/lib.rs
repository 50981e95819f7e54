//! The report of `bfuse reproduce`: the paper's experiment rerun, in words, tables and
//! figures, our numbers beside the paper's.
//!
//! It is made in two steps.
//! - **Compute**: from a sweep's results to the data a section shows, running what it must:
//!   [`figures::trajectories`] drives the showcase controllers, [`evidence::Evidence::of`]
//!   learns them again, [`rounds::teach`] teaches every controller by correction (the
//!   transfer section's data is [`experiment::verdict::transfer`]'s).
//! - **Render**: pure functions from that data to [`Block`]s, written once as Markdown and
//!   once as HTML so both always say the same, and to the figures' SVG and PNG and the
//!   tables' CSV and JSON: [`render`] gives the whole [`Report`], every file named.
//!
//! **This crate reads no files and keeps no clock**: the binary writes what it makes and
//! times what it runs (the seconds a section reports are handed in).

pub mod blocks;
pub mod ceilings;
pub mod charts;
pub mod claims;
pub mod evidence;
pub mod figures;
pub mod judging;
pub mod learning;
mod paper;
pub mod rounds;
pub mod runs;
mod sections;
pub mod side_by_side;
mod stalls;
pub mod sweeps;
mod tables;
pub mod traces;
pub mod transfer;
pub mod words;
pub mod worlds;

pub use blocks::Block;

use draw::chart::Chart;
use experiment::store::SweepMeta;
use experiment::summary::Summary;
use experiment::sweep::{Plan, Swept};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The report's title.
pub const TITLE: &str = "bfuse: the paper's experiment, rerun";

/// The sweep a report is about.
pub struct Experiment<'a> {
    /// The world it ran in.
    pub world: &'a world::World,
    /// What was swept.
    pub plan: &'a Plan,
    /// The description its results folder holds.
    pub meta: &'a SweepMeta,
    /// Its demonstrations and results.
    pub swept: &'a Swept,
    /// Controllers run now (the rest were in the results folder already).
    pub ran: usize,
    /// Wall-clock seconds the sweep took.
    pub seconds: f64,
    /// The arguments of `bfuse` that make the report again (`reproduce -o …`).
    pub rerun: String,
}

impl Experiment<'_> {
    /// The README's findings of this sweep (`summary.json`).
    pub fn summary(&self) -> Summary {
        let names: Vec<String> = self.swept.demos.iter().map(|d| d.name.clone()).collect();
        Summary::of(
            &self.swept.results,
            &names,
            &self.plan.config,
            self.meta.quick,
            &self.world.name,
            &mut Xoshiro256PlusPlus::seed_from_u64(self.plan.config.eval_seed),
        )
    }
}

/// What the report shows beside the main sweep, computed beforehand.
pub struct Extras<'a> {
    /// The trajectory figure's panels.
    pub trajectories: figures::Trajectories,
    /// The plots' learned weights, convergence and held-out errors.
    pub evidence: evidence::Evidence,
    /// Other estimators and seeds, swept alike.
    pub side_by_side: side_by_side::SideBySide<'a>,
    /// The successful controllers judged in another world.
    pub transfer: Option<transfer::Shown<'a>>,
    /// Every controller taught by correction.
    pub rounds: Option<rounds::Shown<'a>>,
    /// Each demonstration's route and the teacher's ceiling there.
    pub ceilings: ceilings::Ceilings,
}

/// A report: its blocks and the files that go with them, each named relative to the
/// report's folder.
#[derive(Default)]
pub struct Report {
    blocks: Vec<Block>,
    files: Vec<(String, Vec<u8>)>,
    claims: Vec<claims::Claim>,
}

impl Report {
    /// The paper's claims with their verdicts, as the bottom line opens.
    pub fn claims(&self) -> &[claims::Claim] {
        &self.claims
    }

    /// Adds a block.
    pub fn push(&mut self, block: Block) {
        self.blocks.push(block);
    }

    /// Adds blocks.
    pub fn extend(&mut self, blocks: impl IntoIterator<Item = Block>) {
        self.blocks.extend(blocks);
    }

    /// Adds a file.
    pub fn file(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), bytes.into()));
    }

    /// Adds `chart` as the figure `stem`.svg / .png with `caption`.
    pub fn chart(&mut self, stem: &str, chart: &Chart, caption: String) {
        let inline = chart.to_svg();
        self.file(format!("{stem}.svg"), inline.clone());
        self.file(format!("{stem}.png"), chart.to_png());
        self.push(Block::Figure {
            svg: format!("{stem}.svg"),
            png: format!("{stem}.png"),
            caption,
            inline,
        });
    }

    /// The report's Markdown (`report.md`).
    pub fn markdown(&self) -> String {
        format!("# {TITLE}\n\n{}", blocks::markdown(&self.blocks))
    }

    /// The report as a web page (`index.html`).
    pub fn html(&self) -> String {
        blocks::html(TITLE, &self.blocks)
    }

    /// Every file of the report: `report.md`, `index.html` and what the sections made.
    pub fn into_files(self) -> Vec<(String, Vec<u8>)> {
        let mut files = vec![
            ("report.md".to_string(), self.markdown().into_bytes()),
            ("index.html".to_string(), self.html().into_bytes()),
        ];
        files.extend(self.files);
        files
    }
}

/// The whole report of `e` with its extras: every section in order, and the tables of every
/// controller (`results.csv`, `results.json`), the findings (`summary.json`) and the
/// demonstrations learned from (`demos/`).
pub fn render(e: &Experiment, extras: &Extras) -> Report {
    let mut report = Report::default();
    let summary = e.summary();
    report.claims = claims::claims(&summary, &sections::wall_means(e));
    let teaching = extras.rounds.as_ref().map(|r| r.opening(e));
    let trajectories = extras.trajectories.figure(&e.world.map, &mut report);
    let paper = sections::paper_sections(e, &summary, &report.claims, teaching, trajectories);
    report.extend(paper);
    report.extend(extras.ceilings.blocks(e, &summary));
    report.extend(extras.side_by_side.blocks(e.swept));
    stalls::section(&mut report, e.swept);
    extras.evidence.plots(&mut report, e.swept, &e.plan.config);
    tables::demonstrations(&mut report, e.swept, e.meta.seed);
    if let Some(transfer) = &extras.transfer {
        report.extend(transfer.blocks(e));
    }
    if let Some(rounds) = &extras.rounds {
        rounds.section(&mut report, e);
    }
    tables::results(&mut report, &e.swept.results, &summary);
    report
}
