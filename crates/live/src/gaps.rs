//! The scan stream's continuity, judged by the scans' own header stamps (the robot's clock),
//! not by when they arrive: a link that delays or bunches scans does not make a gap, a link
//! that loses them does. A recording keeps a scan only if it is newer than every scan kept
//! before, so it never holds a step twice nor one out of order; what it drops and the gaps it
//! saw are counted in a [`GapReport`].

use std::collections::VecDeque;
use std::fmt;

/// An interval between two kept scans' stamps is a gap when it exceeds this many times the
/// usual period (the median interval). At a steady rate an interval is one period when no
/// scan is missing and two when one is: 1.5 lies halfway. With stamps jittered by up to J
/// either way, intervals lie within the period T ± 2J and so does the median; no interval
/// without a loss is a gap, and every single loss is, while J < T / 10 (10 ms at 10 Hz; a
/// driver stamping from the sensor's clock jitters far less).
pub const GAP_FACTOR: f64 = 1.5;

/// The usual period is the median of at most this many recent intervals: enough that a run
/// of losses (each a longer interval) does not move it, few enough to follow a driver whose
/// rate changes.
const WINDOW: usize = 101;

/// Intervals needed before any is judged: the median of fewer is not yet the period.
const MIN_INTERVALS: usize = 3;

/// Stamps remembered to tell a duplicate of an older scan from a scan sent late.
const RECENT: usize = 64;

/// A scan stamped more than this before the last (nanoseconds: 1 s, ten periods at 10 Hz,
/// far beyond what a link delays one packet more than the next) did not come late: the
/// robot's clock went back, as when its driver restarts on simulated time.
pub const REWIND: u64 = 1_000_000_000;

/// Whether a scan stamped `stamp` is stale after one stamped `last` (nanoseconds): not
/// newer, yet not so much older ([`REWIND`]) that the robot's clock must have gone back. A
/// drive does not act on a stale scan, so a duplicate or a scan overtaken on the link never
/// renews its watchdog; after a rewind it drives the restarted robot. Stamp 0 (a driver that
/// leaves stamps unset) is never stale.
pub fn stale(stamp: u64, last: u64) -> bool {
    stamp != 0 && stamp <= last && last - stamp <= REWIND
}

/// What became of one scan offered to a [`ScanStream`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScanVerdict {
    /// Newer than every scan kept before: keep it.
    Kept,
    /// Its stamp is a recent kept scan's (a duplicated packet, a resent sample): dropped.
    Duplicate,
    /// Older than the last kept scan and not a duplicate (overtaken on the link): dropped,
    /// since a trace's steps run forward in time.
    Late,
}

/// The gaps and drops of a scan stream so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GapReport {
    /// Scans kept (a recording's steps).
    pub kept: u64,
    /// Scans dropped as duplicates of one kept.
    pub duplicates: u64,
    /// Scans dropped as older than the last kept.
    pub late: u64,
    /// Kept scans stamped 0, whose place in time is unknown (not judged for gaps).
    pub unstamped: u64,
    /// Intervals longer than [`GAP_FACTOR`] × the usual period.
    pub gaps: u64,
    /// Scans missing in those gaps, estimated: each gap's interval in periods, less one.
    pub missing: u64,
    /// The longest gap's interval, nanoseconds of stamp time (0 when none).
    pub longest: u64,
    /// Time without scans beyond the usual period, summed over the gaps, nanoseconds.
    pub missing_time: u64,
    /// The usual period when last judged, nanoseconds (`None` before enough intervals).
    pub period: Option<u64>,
}

impl fmt::Display for GapReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = |ns: u64| ns as f64 / 1e9;
        write!(f, "{} scans kept", self.kept)?;
        match self.period {
            Some(p) => write!(
                f,
                " (period {:.3} s): {} gaps, longest {:.3} s, {:.3} s missing (about {} scans)",
                s(p),
                self.gaps,
                s(self.longest),
                s(self.missing_time),
                self.missing
            )?,
            None => write!(f, " (too few to judge gaps)")?,
        }
        write!(
            f,
            "; dropped {} duplicates and {} older than the last kept",
            self.duplicates, self.late
        )?;
        if self.unstamped > 0 {
            write!(f, "; {} stamped 0", self.unstamped)?;
        }
        Ok(())
    }
}

/// The scans of one topic as they come: says which to keep ([`ScanStream::offer`]) and
/// counts the gaps between those kept.
#[derive(Debug, Default)]
pub struct ScanStream {
    /// The newest stamp kept.
    last: Option<u64>,
    /// Recent kept stamps, oldest first.
    recent: VecDeque<u64>,
    /// Recent intervals between kept stamps, oldest first.
    intervals: VecDeque<u64>,
    report: GapReport,
}

impl ScanStream {
    /// A stream that has seen nothing.
    pub fn new() -> ScanStream {
        ScanStream::default()
    }

    /// A scan stamped `stamp` (nanoseconds; 0: the driver leaves stamps unset) came: whether
    /// to keep it. A scan stamped 0 is kept and counted, and changes nothing else.
    pub fn offer(&mut self, stamp: u64) -> ScanVerdict {
        if stamp == 0 {
            self.report.kept += 1;
            self.report.unstamped += 1;
            return ScanVerdict::Kept;
        }
        if self.recent.contains(&stamp) {
            self.report.duplicates += 1;
            return ScanVerdict::Duplicate;
        }
        if let Some(last) = self.last {
            if stamp < last {
                self.report.late += 1;
                return ScanVerdict::Late;
            }
            self.interval(stamp - last);
        }
        self.last = Some(stamp);
        if self.recent.len() == RECENT {
            self.recent.pop_front();
        }
        self.recent.push_back(stamp);
        self.report.kept += 1;
        ScanVerdict::Kept
    }

    /// Judges one interval between kept scans against the usual period, then remembers it.
    fn interval(&mut self, interval: u64) {
        if self.intervals.len() == WINDOW {
            self.intervals.pop_front();
        }
        self.intervals.push_back(interval);
        if self.intervals.len() < MIN_INTERVALS {
            return;
        }
        let mut sorted: Vec<u64> = self.intervals.iter().copied().collect();
        let middle = sorted.len() / 2;
        let period = *sorted.select_nth_unstable(middle).1;
        let first = self.report.period.replace(period).is_none();
        if first {
            for i in 0..self.intervals.len() {
                self.judge(self.intervals[i], period);
            }
        } else {
            self.judge(interval, period);
        }
    }

    /// Counts `interval` as a gap if it is one, against `period`.
    fn judge(&mut self, interval: u64, period: u64) {
        if period > 0 && interval as f64 > GAP_FACTOR * period as f64 {
            let r = &mut self.report;
            r.gaps += 1;
            r.missing += ((interval as f64 / period as f64).round() as u64).saturating_sub(1);
            r.longest = r.longest.max(interval);
            r.missing_time += interval - period;
        }
    }

    /// The gaps and drops so far.
    pub fn report(&self) -> GapReport {
        self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    /// A 10 Hz driver's stamps, from 1000 s on.
    fn at(k: u64) -> u64 {
        1_000_000 * MS + k * 100 * MS
    }

    fn offer_all(stream: &mut ScanStream, ks: &[u64]) -> Vec<ScanVerdict> {
        ks.iter().map(|&k| stream.offer(at(k))).collect()
    }

    #[test]
    fn a_steady_stream_has_no_gaps_and_keeps_every_scan() {
        let mut s = ScanStream::new();
        let ks: Vec<u64> = (0..50).collect();
        assert!(
            offer_all(&mut s, &ks)
                .iter()
                .all(|v| *v == ScanVerdict::Kept)
        );
        let r = s.report();
        assert_eq!((r.kept, r.gaps, r.missing, r.longest), (50, 0, 0, 0));
        assert_eq!(r.period, Some(100 * MS));
    }

    #[test]
    fn lost_scans_are_gaps_counted_with_their_length_and_never_filled_in() {
        let mut s = ScanStream::new();
        // Scans 5, 12, 13 and 14 are lost: two gaps, of 0.2 s and 0.4 s.
        let ks: Vec<u64> = (0..30).filter(|k| ![5, 12, 13, 14].contains(k)).collect();
        offer_all(&mut s, &ks);
        let r = s.report();
        assert_eq!(r.kept, 26, "kept exactly the scans that came");
        assert_eq!((r.gaps, r.missing), (2, 4));
        assert_eq!(r.longest, 400 * MS);
        assert_eq!(r.missing_time, 100 * MS + 300 * MS);
    }

    #[test]
    fn stamp_jitter_under_a_tenth_of_the_period_is_no_gap_and_hides_no_loss() {
        let mut s = ScanStream::new();
        // Stamps 9 ms early and late in turn: intervals of 82 and 118 ms, the worst case.
        let jittered = |k: u64| {
            if k.is_multiple_of(2) {
                at(k) + 9 * MS
            } else {
                at(k) - 9 * MS
            }
        };
        for k in 0..=40 {
            assert_eq!(s.offer(jittered(k)), ScanVerdict::Kept);
        }
        assert_eq!(s.report().gaps, 0);
        // Scan 41 is lost and 42 is 9 ms early: 40 to 42 is 182 ms, above 1.5 × 118.
        s.offer(at(42) - 9 * MS);
        s.offer(jittered(43));
        assert_eq!(
            (s.report().gaps, s.report().missing, s.report().kept),
            (1, 1, 43)
        );
    }

    #[test]
    fn duplicates_are_dropped_and_counted_even_after_newer_scans() {
        let mut s = ScanStream::new();
        let verdicts = offer_all(&mut s, &[0, 1, 1, 2, 3, 2, 4]);
        use ScanVerdict::*;
        assert_eq!(
            verdicts,
            [Kept, Kept, Duplicate, Kept, Kept, Duplicate, Kept]
        );
        let r = s.report();
        assert_eq!((r.kept, r.duplicates, r.late, r.gaps), (5, 2, 0, 0));
    }

    #[test]
    fn a_scan_older_than_the_last_kept_is_dropped_as_late() {
        let mut s = ScanStream::new();
        // 3 overtook 2 on the link: 2 arrives after 3 and is dropped; the hole it leaves
        // between 1 and 3 is a gap of one scan.
        use ScanVerdict::*;
        let verdicts = offer_all(&mut s, &[0, 1, 3, 2, 4, 5, 6, 7]);
        assert_eq!(verdicts, [Kept, Kept, Kept, Late, Kept, Kept, Kept, Kept]);
        let r = s.report();
        assert_eq!((r.kept, r.late, r.duplicates), (7, 1, 0));
        // The 0.2 s interval from 1 to 3 came before three intervals were known: judged once
        // they were.
        assert_eq!((r.gaps, r.missing), (1, 1));
        let verdicts = offer_all(&mut s, &[9, 8, 10]);
        assert_eq!(verdicts, [Kept, Late, Kept]);
        assert_eq!(
            s.report().gaps,
            2,
            "9 after 7: one scan's gap, 8 came too late to fill it"
        );
        assert_eq!(s.report().late, 2);
    }

    #[test]
    fn a_scan_is_stale_when_not_newer_unless_the_clock_went_back() {
        assert!(!stale(at(2), at(1)), "newer");
        assert!(stale(at(1), at(1)), "a duplicate");
        assert!(stale(at(0), at(3)), "overtaken");
        assert!(stale(at(1) - REWIND, at(1)), "exactly REWIND older");
        assert!(
            !stale(at(1) - REWIND - 1, at(1)),
            "the clock went back: a new stream"
        );
        assert!(!stale(0, at(1)), "unstamped");
    }

    #[test]
    fn a_gap_among_the_first_intervals_is_counted_once_the_period_is_known() {
        let mut s = ScanStream::new();
        offer_all(&mut s, &[0, 3, 4]);
        assert_eq!(
            (s.report().gaps, s.report().missing),
            (0, 0),
            "too few intervals yet"
        );
        offer_all(&mut s, &[5]);
        assert_eq!((s.report().gaps, s.report().missing), (1, 2));
        assert_eq!(s.report().longest, 300 * MS);
    }

    #[test]
    fn unstamped_scans_are_kept_and_not_judged() {
        let mut s = ScanStream::new();
        for _ in 0..5 {
            assert_eq!(s.offer(0), ScanVerdict::Kept);
        }
        let r = s.report();
        assert_eq!((r.kept, r.unstamped, r.duplicates, r.gaps), (5, 5, 0, 0));
        assert_eq!(r.period, None);
        assert!(r.to_string().contains("too few to judge gaps"), "{r}");
    }

    #[test]
    fn the_report_reads_as_one_line() {
        let mut s = ScanStream::new();
        offer_all(&mut s, &[0, 1, 2, 3, 5, 5, 4, 6]);
        assert_eq!(
            s.report().to_string(),
            "6 scans kept (period 0.100 s): 1 gaps, longest 0.200 s, 0.100 s missing (about 1 \
             scans); dropped 1 duplicates and 1 older than the last kept"
        );
    }
}
