//! The `cobble` command line: parses arguments into the library's option structs and calls
//! [`cobble::app`]. No analysis happens here.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use cobble::app::{self, spectra::Estimator, Error};
use cobble::ingest::TrialRef;
use cobble::spectral::{Average, Detrend, Scaling, Window};

/// Analysis of full-scale sea trials of Surface Effect Ships (the cobblestone effect).
#[derive(Debug, Parser)]
#[command(
    name = "cobble",
    version,
    about,
    after_help = "\
Exit codes: 0 success; 2 bad input or usage; 1 internal error; 3 a batch finished with failures.
A TRIAL is a log file (.csv, .parquet, .mcap) or a manifest entry, trials/trials.toml#NAME."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a trial's channels, units, sample rate, duration and metadata.
    Info {
        /// Log file or MANIFEST.toml#NAME.
        #[arg(value_name = "TRIAL")]
        trial: String,
        /// Sample rate for logs without a time column.
        #[arg(long, value_name = "HZ")]
        fs: Option<f64>,
    },
    /// Auto- and cross-spectra and coherence of a trial, as a tidy table.
    ///
    /// Writes one row per (x, y, frequency) with columns
    /// x,y,freq_hz,pxy_re,pxy_im,pxy_abs,pxy_deg,coherence,unit (auto-spectra are the rows with
    /// x = y). Pxy = conj(X)·Y, as scipy.signal.csd. CSV or Parquet by the extension of --out.
    Spectra(SpectraArgs),
}

#[derive(Debug, Args)]
struct SpectraArgs {
    /// Log file or MANIFEST.toml#NAME.
    #[arg(value_name = "TRIAL")]
    trial: String,
    /// Channels to analyse, comma-separated (default: all).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',')]
    channels: Option<Vec<String>>,
    /// Cross pairs x:y, comma-separated (default: every pair of the channels).
    #[arg(long, value_name = "X:Y,…", value_delimiter = ',', value_parser = parse_pair)]
    pairs: Option<Vec<(String, String)>>,
    /// Samples per segment.
    #[arg(long, value_name = "SAMPLES", default_value_t = 512)]
    nperseg: usize,
    /// Overlap between segments (default: nperseg/2).
    #[arg(long, value_name = "SAMPLES")]
    noverlap: Option<usize>,
    /// FFT length ≥ nperseg, zero-padded (default: nperseg).
    #[arg(long, value_name = "SAMPLES")]
    nfft: Option<usize>,
    /// Window: hann, hamming, blackman, boxcar, tukey or tukey:ALPHA.
    #[arg(long, default_value = "hann", value_parser = parse_window)]
    window: Window,
    /// Per-segment detrend: constant, linear or none.
    #[arg(long, default_value = "constant", value_parser = parse_detrend)]
    detrend: Detrend,
    /// density (unit²/Hz) or spectrum (unit²).
    #[arg(long, default_value = "density", value_parser = parse_scaling)]
    scaling: Scaling,
    /// Segment average: mean or median (scipy's median bias applied).
    #[arg(long, default_value = "mean", value_parser = parse_average)]
    average: Average,
    /// Divide out each channel's analog prefilter (thesis chain, 4th order 40 Hz, when the log
    /// gives none); refused above 0.8 × Nyquist.
    #[arg(long)]
    correct_prefilter: bool,
    /// Highest frequency written.
    #[arg(long, value_name = "HZ")]
    fmax: Option<f64>,
    /// Sample rate for logs without a time column.
    #[arg(long, value_name = "HZ")]
    fs: Option<f64>,
    /// Print a JSON summary (per-channel statistics and spectral peaks) to stdout.
    #[arg(long)]
    json: bool,
    /// Output table, .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

fn parse_pair(s: &str) -> Result<(String, String), String> {
    match s.split_once(':') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(format!("expected X:Y, found '{s}'")),
    }
}

fn parse_window(s: &str) -> Result<Window, String> {
    Window::parse(s).ok_or_else(|| {
        format!(
            "unknown window '{s}'; expected hann, hamming, blackman, boxcar, tukey or tukey:ALPHA"
        )
    })
}

fn parse_detrend(s: &str) -> Result<Detrend, String> {
    Detrend::parse(s).ok_or_else(|| format!("expected constant, linear or none, found '{s}'"))
}

fn parse_scaling(s: &str) -> Result<Scaling, String> {
    Scaling::parse(s).ok_or_else(|| format!("expected density or spectrum, found '{s}'"))
}

fn parse_average(s: &str) -> Result<Average, String> {
    Average::parse(s).ok_or_else(|| format!("expected mean or median, found '{s}'"))
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Info { trial, fs } => {
            print!("{}", app::info::run(&TrialRef::parse(&trial), fs)?);
        }
        Command::Spectra(a) => {
            let opts = app::spectra::SpectraOptions {
                trial: TrialRef::parse(&a.trial),
                fs_hz: a.fs,
                channels: a.channels,
                pairs: a.pairs,
                estimator: Estimator {
                    window: a.window,
                    nperseg: a.nperseg,
                    noverlap: a.noverlap,
                    nfft: a.nfft,
                    detrend: a.detrend,
                    scaling: a.scaling,
                    average: a.average,
                },
                correct_prefilter: a.correct_prefilter,
                correction_fraction: cobble::prefilter::DEFAULT_MAX_CORRECTION_FRACTION,
                fmax_hz: a.fmax,
                out: a.out,
            };
            let summary = app::spectra::run(&opts)?;
            if a.json {
                let text = serde_json::to_string_pretty(&summary)
                    .map_err(|e| Error::Internal(e.to_string()))?;
                println!("{text}");
            } else {
                eprintln!("wrote {} rows to {}", summary.rows, summary.out);
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // A panic is a bug, never the user's fault: report it as an internal error (exit 1).
    std::panic::set_hook(Box::new(|info| {
        eprintln!("cobble: internal error (please report): {info}");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("cobble: {e}");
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
        assert_eq!(a.window, Window::Tukey(0.25));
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
