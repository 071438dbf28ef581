//! Which of a log's channels cobble reads, and under which names: `--channels`, `--exclude`,
//! `--rename OLD=NEW` on the command line, `channels_only`, `exclude` and `rename` in a
//! manifest.
//!
//! Applied between a reader and validation: a renamed channel is the new name everywhere (its
//! unit, position and prefilter keys in the log's metadata follow it), and a channel left out is
//! never validated, converted or kept, so a log with a motion unit's, a GPS's or a fan's
//! channels beside the cushion's reads as the cushion's alone. DAQs name channels `ai0`,
//! `Dev1/ai3`, `Channel 7`: `rename` maps them to the model's names without rewriting the log.

use super::error::IngestError;
use super::stream::{BlockSource, RawBlock, RawHead};

/// The channels to read: renamed first, then kept (`keep`, when given) and left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// Only these channels (names after renaming), in the log's order; empty: every channel.
    /// A name the log lacks is an error.
    pub keep: Vec<String>,
    /// Channels to leave out (after renaming). A name the log lacks is ignored, so one list
    /// serves a campaign's logs.
    pub exclude: Vec<String>,
    /// (name in the log, name to use). A name the log lacks is ignored, as for `exclude`.
    pub rename: Vec<(String, String)>,
}

impl Selection {
    /// Whether it reads every channel under its own name.
    pub fn is_empty(&self) -> bool {
        self.keep.is_empty() && self.exclude.is_empty() && self.rename.is_empty()
    }

    /// This selection with `other`'s lists after its own (a manifest's defaults, then the
    /// trial's entry, then the command line); a later rename of the same channel wins, and a
    /// later `keep` replaces an earlier one.
    pub fn then(&self, other: &Selection) -> Selection {
        let mut out = self.clone();
        if !other.keep.is_empty() {
            out.keep = other.keep.clone();
        }
        out.exclude.extend(other.exclude.iter().cloned());
        for (from, to) in &other.rename {
            out.rename.retain(|(f, _)| f != from);
            out.rename.push((from.clone(), to.clone()));
        }
        out
    }

    /// Applies the selection to a reader: the head with its channels renamed and chosen (a note
    /// lists those left out) and a source that hands on only their columns.
    pub fn apply(
        &self,
        mut head: RawHead,
        source: Box<dyn BlockSource>,
    ) -> Result<(RawHead, Box<dyn BlockSource>), IngestError> {
        if self.is_empty() {
            return Ok((head, source));
        }
        let rename_of = |name: &str| {
            self.rename
                .iter()
                .find(|(from, _)| from == name)
                .map(|(_, to)| to.clone())
        };
        let mut renamed = Vec::new();
        for (name, _) in head.heads.iter_mut() {
            if let Some(to) = rename_of(name) {
                renamed.push(format!("{name} → {to}"));
                *name = to;
            }
        }
        // the log's channel metadata (`OLD.unit`, `OLD.x_m`, …) follows the new name
        for (key, _) in head.pairs.iter_mut() {
            if let Some((channel, field)) = key.split_once('.') {
                if let Some(to) = rename_of(channel) {
                    *key = format!("{to}.{field}");
                }
            }
        }
        if let Some(missing) = self
            .keep
            .iter()
            .find(|k| !head.heads.iter().any(|(n, _)| n == *k))
        {
            let present: Vec<&str> = head.heads.iter().map(|(n, _)| n.as_str()).collect();
            return Err(IngestError::BadHeader {
                path: head.path.clone(),
                location: super::Location::Sample(0),
                detail: format!(
                    "--channels names '{}', which the log lacks (it has {})",
                    crate::text::quote_input(missing),
                    crate::text::first_five(&present)
                ),
            });
        }
        let wanted = |name: &str| {
            (self.keep.is_empty() || self.keep.iter().any(|k| k == name))
                && !self.exclude.iter().any(|e| e == name)
        };
        let keep: Vec<usize> = (0..head.heads.len())
            .filter(|&i| wanted(&head.heads[i].0))
            .collect();
        let left_out: Vec<String> = head
            .heads
            .iter()
            .filter(|(n, _)| !wanted(n))
            .map(|(n, _)| n.clone())
            .collect();
        if !renamed.is_empty() {
            head.notes
                .push(format!("channels renamed: {}", renamed.join(", ")));
        }
        if !left_out.is_empty() {
            head.notes.push(format!(
                "channels left out as asked: {}",
                left_out.join(", ")
            ));
        }
        let dropped: Vec<usize> = (0..head.heads.len())
            .filter(|i| !keep.contains(i))
            .collect();
        let mut source = source;
        source.leave_out(&dropped);
        head.heads = keep.iter().map(|&i| head.heads[i].clone()).collect();
        Ok((
            head,
            Box::new(Selected {
                inner: source,
                keep,
            }),
        ))
    }
}

/// A reader that hands on the chosen columns of another.
struct Selected {
    inner: Box<dyn BlockSource>,
    keep: Vec<usize>,
}

impl BlockSource for Selected {
    fn next_block(&mut self) -> Result<Option<RawBlock>, IngestError> {
        let Some(mut b) = self.inner.next_block()? else {
            return Ok(None);
        };
        let mut columns = std::mem::take(&mut b.columns);
        b.columns = self
            .keep
            .iter()
            .map(|&i| std::mem::take(&mut columns[i]))
            .collect();
        Ok(Some(b))
    }
    fn late_pairs(&mut self) -> Vec<(String, String)> {
        self.inner.late_pairs()
    }
    fn rows_hint(&self) -> Option<usize> {
        self.inner.rows_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_lists_win() {
        let a = Selection {
            keep: vec![],
            exclude: vec!["heave".into()],
            rename: vec![("ai0".into(), "p_aft".into())],
        };
        let b = Selection {
            keep: vec!["p_aft".into()],
            exclude: vec!["rpm".into()],
            rename: vec![("ai0".into(), "p_fwd".into())],
        };
        let c = a.then(&b);
        assert_eq!(c.keep, vec!["p_aft".to_string()]);
        assert_eq!(c.exclude, vec!["heave".to_string(), "rpm".to_string()]);
        assert_eq!(c.rename, vec![("ai0".to_string(), "p_fwd".to_string())]);
        assert!(Selection::default().is_empty() && !c.is_empty());
    }
}
