//! Arguments of the design commands, `cobble sweep` and `cobble rcs optimise`, and their
//! conversion into the library's option structs.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use cobble::app::limit_cycles::LimitCycleOptions;
use cobble::app::rcs::RcsOptions;
use cobble::app::sweep::SweepOptions;
use cobble::design::optimise::{Constraint, Objective};
use cobble::design::Axis;

use super::args::{parse_positive, parse_set, ConditionFlags};

/// The craft a design study starts from.
#[derive(Debug, Args)]
pub struct StudyCraft {
    /// Craft file (cobble-craft/1 TOML).
    #[arg(long, value_name = "CRAFT.toml")]
    pub craft: PathBuf,
    /// Parameter values applied to the craft first: a fit's fitted.toml, or a TOML file of only
    /// the keys to change ([bag] dvc_dpc = 6e-4).
    #[arg(long, value_name = "PARAMS.toml")]
    pub params: Option<PathBuf>,
    /// Change a craft parameter by its key path, e.g. --set rcs.bias_area=0.2 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    #[command(flatten)]
    pub condition: ConditionFlags,
    /// Highest resonance frequency listed and constrained.
    #[arg(long, value_name = "HZ", default_value_t = 20.0, value_parser = parse_positive)]
    pub fmax: f64,
}

/// `cobble sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub study: StudyCraft,
    /// A numeric craft key and its grid, N values from LO to HI: bag.dvc_dpc=2e-4:8e-4:25,
    /// rcs.gain=0:2e-4:41 (an rcs key enables a disabled vent). Give it twice for a 2-D grid.
    #[arg(long, value_name = "KEY=LO:HI:N", required = true, value_parser = parse_axis)]
    pub vary: Vec<Axis>,
    /// Output folder (sweep.csv, sweep.parquet, sweep_roots.csv, sweep.json, figures).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl From<SweepArgs> for SweepOptions {
    fn from(a: SweepArgs) -> SweepOptions {
        SweepOptions {
            craft: a.study.craft,
            params: a.study.params,
            sets: a.study.set,
            condition: a.study.condition.into_args(),
            axes: a.vary,
            fmax_hz: a.study.fmax,
            out: a.out,
            progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        }
    }
}

/// `cobble limit-cycles`.
#[derive(Debug, Args)]
pub struct LimitCycleArgs {
    #[command(flatten)]
    pub study: StudyCraft,
    /// A numeric craft key and its values, N from LO to HI, e.g. fans.0.dq_dp=-0.015:0.03:12
    /// (a positive fan slope is the stall side of the fan curve).
    #[arg(long, value_name = "KEY=LO:HI:N", value_parser = parse_axis)]
    pub sweep: Axis,
    /// Time-domain run per value (the outcome compares its last two 20 s windows).
    #[arg(long, value_name = "S", default_value_t = 60.0, value_parser = parse_positive)]
    pub duration_s: f64,
    /// Output folder (limit_cycles.csv, limit_cycles.json, limit_cycles.png/.svg).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl From<LimitCycleArgs> for LimitCycleOptions {
    fn from(a: LimitCycleArgs) -> LimitCycleOptions {
        LimitCycleOptions {
            craft: a.study.craft,
            params: a.study.params,
            sets: a.study.set,
            condition: a.study.condition.into_args(),
            axis: a.sweep,
            duration_s: a.duration_s,
            fmax_hz: a.study.fmax,
            out: a.out,
        }
    }
}

/// `cobble rcs …`.
#[derive(Debug, Subcommand)]
pub enum RcsCommand {
    /// Find the ride-control setting (gain, and optionally louvre bandwidth or any rcs key) that
    /// minimises a response statistic while every root stays stable and the constraints hold.
    ///
    /// A coarse grid over the ranges, then golden-section refinement around the best feasible
    /// point. Writes rcs.toml (the craft with the optimum, usable by simulate and sweep),
    /// rcs.json (optimum, before/after, verdict, every evaluation) and figures of the predicted
    /// spectrum before and after and of the objective against the first key.
    Optimise(OptimiseArgs),
}

/// `cobble rcs optimise`.
#[derive(Debug, Args)]
pub struct OptimiseArgs {
    #[command(flatten)]
    pub study: StudyCraft,
    /// What to minimise, STAT:SENSOR with STAT wk_rms, wf_rms (accelerometers) or std.
    #[arg(long, value_name = "STAT:SENSOR", default_value = "wk_rms:acc_bow", value_parser = parse_objective)]
    pub objective: Objective,
    /// A constraint, min_damping=ZETA: every resonance below --fmax keeps at least this damping
    /// ratio (repeatable). Stability (all roots in the left half-plane) is always required.
    #[arg(long, value_name = "NAME=VALUE", value_parser = parse_constraint)]
    pub constraint: Vec<Constraint>,
    /// The key searched and its range, N points on the coarse grid (e.g. rcs.gain=0:1e-3:21);
    /// a second one (e.g. rcs.bandwidth_hz=2:20:10) searches both.
    #[arg(long, value_name = "KEY=LO:HI:N", required = true, value_parser = parse_axis)]
    pub vary: Vec<Axis>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl From<OptimiseArgs> for RcsOptions {
    fn from(a: OptimiseArgs) -> RcsOptions {
        RcsOptions {
            craft: a.study.craft,
            params: a.study.params,
            sets: a.study.set,
            condition: a.study.condition.into_args(),
            objective: a.objective,
            constraints: a.constraint,
            axes: a.vary,
            fmax_hz: a.study.fmax,
            out: a.out,
        }
    }
}

fn parse_axis(s: &str) -> Result<Axis, String> {
    s.parse()
}

fn parse_objective(s: &str) -> Result<Objective, String> {
    s.parse()
}

fn parse_constraint(s: &str) -> Result<Constraint, String> {
    s.parse()
}
