//! The `cobble` command line: parses arguments into the library's option structs and calls
//! [`cobble::app`]. No analysis happens here.

use std::io::Write as _;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cobble::app::Error;

mod cli;

/// Analysis of full-scale sea trials of Surface Effect Ships (the cobblestone effect).
#[derive(Debug, Parser)]
#[command(
    name = "cobble",
    version,
    about,
    after_help = "\
Exit codes: 0 success; 2 bad input, usage or an output that cannot be written; 1 internal error
(a bug); 3 a batch finished with failures; 130 interrupted (temporary files removed).
A TRIAL is a log file (.csv, .parquet, .mcap) or a manifest entry, trials/trials.toml#NAME."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a trial's channels, units, sample rate, duration and metadata.
    Info(cli::args::InfoArgs),
    /// Auto- and cross-spectra and coherence of a trial, as a tidy table.
    ///
    /// Writes one row per (x, y, frequency) with columns
    /// x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit (auto-spectra are the rows with
    /// x = y). Pxy = conj(X)·Y, as scipy.signal.csd. CSV or Parquet by the extension of --out.
    Spectra(cli::args::SpectraArgs),
    /// Model spectra (or transfer functions) of a craft, in the same tidy table as `spectra`.
    ///
    /// Converges the seal-leakage describing functions for the sea state, then writes
    /// S_xy = conj(H_x)·H_y·S_wave for every channel pair with each channel's prefilter applied
    /// (x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit). In a long-crested sea the
    /// model's coherence is 1 where it has energy and 0 where it has none; a short-crested sea
    /// (sea.spreading_s > 0) sums the headings and its coherence drops where they disagree.
    /// Channels: those of --trial (names, positions, prefilters), else the craft's [sensors].
    Simulate(cli::args::SimulateArgs),
    /// A synthetic trial log from the model and a simulation of the recording chain.
    ///
    /// The sea and the seal flutter drive every channel of the craft's [sensors] (or of
    /// --trial) jointly through the model's transfer functions on a 1 kHz grid; each channel then
    /// passes its analog prefilter, is sampled at the recorder's rate with no further filtering,
    /// and gets sensor noise and A/D quantisation. Same seed, same bytes.
    Synth(cli::args::SynthArgs),
    /// Figures: the thesis's Chapter 2 set from a manifest, or model-over-measurement overlays.
    #[command(subcommand)]
    Figures(cli::args::FiguresCommand),
    /// Calibrate craft parameters to a trial (or several, --joint).
    ///
    /// rtf: fits T_{y|x} = S_xy/S_xx (every channel against p_aft by default) with the model's,
    /// weighted by the Bendat–Piersol variance; psd: fits log auto-spectra (weight √n_d), which
    /// also see the sea state. Bounded Levenberg–Marquardt from several starts. Writes fitted.toml (usable by simulate), fit.json (values, standard errors, 95 %
    /// intervals, correlations, singular values, flags) and overlay figures.
    Fit(cli::args::FitArgs),
    /// A report over every trial of a manifest: statistics, comfort, figures, optional fits.
    ///
    /// Writes index.html (sortable summary table), one page per trial, summary.csv,
    /// summary.parquet and report.json (versions, input SHA-256, settings). The folder is built
    /// beside --out and renamed into place at the end. Exit 3 when some trials failed.
    Report(cli::args::ReportArgs),
    /// The model over a grid of one or two craft keys: state, roots, response, flows.
    ///
    /// For each point: the describing functions, the roots, the response statistics (pressure
    /// std, Wk/Wf-weighted acceleration rms), the leakage flows and the fan power.
    /// Each point converges the describing functions (warm-started from the previous point).
    /// Writes sweep.csv and sweep.parquet (one row per point), sweep_roots.csv (one row per point
    /// and resonance), sweep.json (settings and where each condition came from) and figures:
    /// each statistic against the key, or maps over two keys. Exit 3 when some points failed.
    Sweep(cli::design::SweepArgs),
    /// Limit cycles over one craft key: linear stability, time domain, harmonic balance.
    ///
    /// For each value: the largest real part among the roots (as `modes`), the outcome of a small
    /// perturbation of the uniform pressure released in calm water and integrated by the
    /// nonlinear time-domain model (decays, limit_cycle, irregular or diverges; amplitude and
    /// frequency), and the harmonic-balance prediction of the cycle. Writes limit_cycles.csv,
    /// limit_cycles.json (settings, onsets) and a bifurcation figure. Exit 3 when some values
    /// failed.
    LimitCycles(cli::design::LimitCycleArgs),
    /// Ride-control design on a craft.
    #[command(subcommand)]
    Rcs(cli::design::RcsCommand),
    /// Resonances of the coupled linear system and the converged describing-function state;
    /// with --trial, the modes a trial's records show (output-only identification).
    Modes(cli::args::ModesArgs),
}

fn run(cli: Cli) -> Result<ExitCode, Error> {
    use cli::commands as c;
    match cli.command {
        Command::Info(a) => c::info(a),
        Command::Spectra(a) => c::spectra(a),
        Command::Simulate(a) => c::simulate(a),
        Command::Synth(a) => c::synth(a),
        Command::Figures(f) => c::figures(f),
        Command::Fit(a) => c::fit(a),
        Command::Report(a) => c::report(a),
        Command::Sweep(a) => c::sweep(a),
        Command::LimitCycles(a) => c::limit_cycles(a),
        Command::Rcs(cli::design::RcsCommand::Optimise(a)) => c::rcs_optimise(a),
        Command::Modes(a) => c::modes(a),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.use_stderr() => {
            // one line, as every other error: clap's first line without its "error: " label
            let text = e.render().to_string();
            let parts: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| {
                    !l.is_empty()
                        && !l.starts_with("Usage:")
                        && !l.starts_with("For more information")
                })
                .map(|l| l.strip_prefix("error: ").unwrap_or(l))
                .collect();
            let msg = cobble::text::escape_controls(&parts.join(" "));
            let _ = writeln!(std::io::stderr(), "cobble: {msg} (see --help)");
            return ExitCode::from(2);
        }
        Err(e) => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    // An interrupted run removes its temporary files and folders, then exits 130.
    cobble::atomic::install_signal_cleanup();
    // A panic is a bug, never the user's fault: report it as an internal error (exit 1).
    std::panic::set_hook(Box::new(|info| {
        if !cobble::foreign_panic_expected() {
            let _ = writeln!(
                std::io::stderr(),
                "cobble: internal error (please report): {info}"
            );
        }
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            let msg = cobble::text::escape_controls(&e.to_string());
            let _ = writeln!(std::io::stderr(), "cobble: {msg}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn verify_cli() {
        Cli::command().debug_assert();
    }

    #[test]
    fn spectra_flags_parse() {
        let c = Cli::try_parse_from([
            "cobble",
            "spectra",
            "a.csv",
            "--pairs",
            "p_aft:p_fwd,p_aft:p_bag",
            "--window",
            "tukey:0.25",
            "--nperseg",
            "256",
            "--out",
            "o.csv",
        ])
        .unwrap();
        let Command::Spectra(a) = c.command else {
            panic!()
        };
        assert_eq!(a.pairs.unwrap()[1], ("p_aft".into(), "p_bag".into()));
        assert_eq!(a.window, cobble::spectral::Window::Tukey(0.25));
        assert_eq!(a.nperseg, 256);
        assert!(Cli::try_parse_from([
            "cobble", "spectra", "a.csv", "--pairs", "p_aft", "--out", "o"
        ])
        .is_err());
        assert!(Cli::try_parse_from([
            "cobble", "spectra", "a.csv", "--window", "kaiser", "--out", "o"
        ])
        .is_err());
    }
}
