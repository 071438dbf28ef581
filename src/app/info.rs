//! `cobble info`: what a log holds.

use std::fmt::Write;

use crate::ingest::TrialRef;
use crate::spectral::stats::{Moments, MomentsAcc};
use crate::trial::Trial;

/// Loads the trial and describes it: channels with units, positions, prefilters and moments,
/// the sample rate, the duration and the metadata.
/// `how` gives the rate of a log without time, the group of a TDMS or MDF4 log and the gap
/// policy.
///
/// The log is read block by block (constant memory): the moments are accumulated, the samples
/// not kept.
pub fn run(trial: &TrialRef, how: &crate::ingest::ReadAs) -> Result<InfoOutcome, super::Error> {
    let mut stream = trial.open_stream(how)?;
    let mut acc = vec![MomentsAcc::default(); stream.head.channels.len()];
    while let Some(block) = stream.next_block()? {
        for (a, col) in acc.iter_mut().zip(&block.columns) {
            a.push(col);
        }
    }
    let (head, n_samples) = stream.finish_head()?;
    let moments: Vec<Moments> = acc.iter().map(MomentsAcc::moments).collect();
    Ok(InfoOutcome {
        text: describe(&head, n_samples, &moments),
    })
}

/// What `cobble info` prints (on stdout): [`describe`]'s text.
#[derive(Debug, Clone)]
pub struct InfoOutcome {
    /// The description.
    pub text: String,
}

impl std::fmt::Display for InfoOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl super::Outcome for InfoOutcome {}

/// The text `cobble info` prints for a trial of `n_samples` samples per channel whose channels
/// have `moments` (the trial's own samples are not used: it may be a streamed record's head).
///
/// Everything taken from the log or the manifest (names, notes, metadata) has its control
/// characters escaped: a value cannot start a line of its own or drive the terminal.
pub fn describe(t: &Trial, n_samples: usize, moments: &[Moments]) -> String {
    let esc = crate::text::escape_controls;
    let mut s = String::new();
    let m = &t.metadata;
    let _ = writeln!(s, "trial      {}", esc(m.name.as_deref().unwrap_or("-")));
    let _ = writeln!(s, "source     {}", esc(&t.source.display().to_string()));
    let _ = writeln!(s, "samples    {} at {:.6} Hz", n_samples, t.fs_hz);
    let _ = writeln!(
        s,
        "duration   {:.3} s (t0 = {} s)",
        n_samples as f64 / t.fs_hz,
        t.t0_s
    );
    if !t.gaps.is_empty() {
        let list: Vec<String> = t
            .gaps
            .iter()
            .map(|g| {
                format!(
                    "before sample {} at t = {} s ({} s missing)",
                    g.index,
                    crate::units::short(g.t_s),
                    crate::units::short(g.missing_s)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "gaps       {}, so {} runs: {}",
            t.gaps.len(),
            t.gaps.len() + 1,
            list.join("; ")
        );
    }
    let opt = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |x| format!("{x} {unit}"));
    let _ = writeln!(s, "craft      {}", esc(m.craft.as_deref().unwrap_or("-")));
    let _ = writeln!(
        s,
        "seal       {}",
        m.seal_type
            .map_or("-".to_string(), |x| format!("{x:?}").to_lowercase())
    );
    let _ = writeln!(s, "speed      {}", opt(m.speed_kn, "kn"));
    let _ = writeln!(s, "heading    {}", opt(m.heading_deg, "deg"));
    let _ = writeln!(s, "Hs (est.)  {}", opt(m.hs_m, "m"));
    let _ = writeln!(
        s,
        "p0         {}",
        m.p0_pa.map_or("-".to_string(), |p| format!(
            "{p:.1} Pa ({:.1} mmWc)",
            p / crate::units::PA_PER_MMWC
        ))
    );
    let _ = writeln!(s, "date       {}", esc(m.date.as_deref().unwrap_or("-")));
    if let Some(n) = &m.notes {
        let _ = writeln!(s, "notes      {}", esc(n));
    }
    for (k, v) in &m.extra {
        let _ = writeln!(s, "{:<10} {}", esc(k), esc(v));
    }
    let _ = writeln!(
        s,
        "\n{:<12} {:>6} {:>6} {:>8} {:>14} {:>13} {:>13}",
        "channel", "unit", "logged", "x [m]", "prefilter", "mean", "std"
    );
    for (c, mo) in t.channels.iter().zip(moments) {
        let _ = writeln!(
            s,
            "{:<12} {:>6} {:>6} {:>8} {:>14} {:>13.6e} {:>13.6e}",
            esc(&c.name),
            c.unit(),
            c.source_unit.symbol(),
            c.x_m.map_or("-".into(), |x| format!("{x}")),
            c.prefilter
                .map_or("-".into(), |p| format!("{}th {} Hz", p.order, p.cutoff_hz)),
            mo.mean,
            mo.std
        );
    }
    s
}
