"""The checks of tools/faults/run.sh on what its runs left: prints the figures measured and exits
1 (with the reason) when a promise is broken.

    check.py record PUBLISHED RECORD_LOG TRACE_INFO TRACE LOSSY
        `bfuse record` under faults: its steps never exceed the scans published, its scans run
        forward in time, once each, the gap report is printed and agrees with the trace (the
        scans kept and those it says are missing make up every 0.1 s from the first kept scan
        to the last), and (LOSSY=1, a link that loses scans for good, as best-effort DDS does)
        the missing are a few percent to a quarter
    check.py drive WATCH DRIVE_MCAP KILLED_AT RETURNED_AT DRIVE_LOG
        `bfuse drive` under faults: driving, then the e-stop held (every command zero), then
        the scan source killed at KILLED_AT (the watchdog: from drive's own recording, and as
        the robot side saw it), then a new robot driver from RETURNED_AT, driven again by the
        same drive. WATCH holds "scan|cmd|estop TIME ..." lines (tools/ros2/peer.py watch,
        tools/ros/monitor.py commands)
"""
import re
import struct
import sys

def fail(why):
    print("FAILED:", why)
    sys.exit(1)


def record(published, log, info, mcap_path, lossy):
    published = int(published)
    text = open(log).read()
    m = re.search(r"scans: (\d+) scans kept \(period ([0-9.]+) s\): (\d+) gaps, longest ([0-9.]+) s, "
                  r"([0-9.]+) s missing \(about (\d+) scans\); dropped (\d+) duplicates and (\d+) older",
                  text)
    if not m:
        fail("no gap report in bfuse record's output:\n" + text[-2000:])
    kept, period, gaps, longest, missing_s, missing, dups, late = m.groups()
    kept, gaps, missing, dups, late = int(kept), int(gaps), int(missing), int(dups), int(late)
    steps = int(re.search(r"(\d+) steps", open(info).read()).group(1))
    # The scans in the trace, at their stamps.
    from mcap.reader import make_reader
    with open(mcap_path, "rb") as f:
        times = [message.log_time for _, channel, message in make_reader(f).iter_messages(log_time_order=False)
                 if channel.topic == "/scan"]
    span = round((times[-1] - times[0]) / 1e8) + 1 if times else 0
    print("record: %d scans published, %d kept (%d steps in the trace); %d gaps, longest %s s, "
          "%s s missing (about %d scans, %.1f%% of the %d stamped from the first kept to the last); "
          "%d duplicates and %d late dropped; %d published before the first kept scan or after the "
          "last" % (published, kept, steps, gaps, longest, missing_s, missing,
                    100 * missing / max(span, 1), span, dups, late, published - span))
    if kept > published or steps > published:
        fail("more steps than scans published: steps were invented")
    if len(times) != kept or steps > kept:
        fail("the trace holds %d scans and %d steps, the report %d kept" % (len(times), steps, kept))
    if any(b <= a for a, b in zip(times, times[1:])):
        fail("the trace's scans do not run forward in time, each once")
    if abs(float(period) - 0.1) > 0.01:
        fail("the usual period is %s s, the robot publishes at 10 Hz" % period)
    if abs(kept + missing - span) > 1:
        fail("%d kept and %d missing, but %d stamped from the first kept to the last" % (kept, missing, span))
    if span > published:
        fail("the trace spans %d scans, more than the %d published" % (span, published))
    if lossy == "1" and not (0.02 * span <= missing <= 0.25 * span):
        # 10% of the packets dropped, and a lost sample is not sent again (best effort).
        fail("%d scans missing of %d at 10%% loss" % (missing, span))


def twist(cdr):
    little = cdr[1] == 1
    v, = struct.unpack_from("<d" if little else ">d", cdr, 4)
    w, = struct.unpack_from("<d" if little else ">d", cdr, 4 + 40)
    return v, w


def watchdog_in_drives_trace(path):
    """From drive's own recording, where each command is written at the robot's time of
    sending (a scan's answer at the scan's stamp, or at its arrival when the scan itself was
    not written): seconds from drive's last act on a scan (a scan written, or a moving
    command, which only a scan gives) to its first zero command after, for the longest run of
    zero commands in the recording: the robot driver killed (3 s and more without scans)."""
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        messages = [(channel.topic, message.log_time / 1e9, message.data)
                    for _, channel, message in make_reader(f).iter_messages(log_time_order=False)
                    if channel.topic in ("/scan", "/cmd_vel")]
    best, act, run = None, None, None  # best: (run length, delay); run: (first zero, act before)
    for topic, t, data in messages:
        zero = topic == "/cmd_vel" and twist(data) == (0.0, 0.0)
        if zero:
            if run is None and act is not None and t > act:
                run = (t, act)
            if run is not None and (best is None or t - run[0] > best[0]):
                best = (t - run[0], run[0] - run[1])
        else:
            act, run = t, None
    if best is None:
        fail("drive's recording has no zero command after a scan")
    return best[1]


def drive(watch, mcap_path, killed_at, returned_at, log):
    killed_at, returned_at = float(killed_at), float(returned_at)
    rows = [line.split() for line in open(watch) if line.strip()]
    scans = [float(r[1]) for r in rows if r[0] == "scan"]
    cmds = [(float(r[1]), float(r[2]), float(r[3])) for r in rows if r[0] == "cmd"]
    estop = [(float(r[1]), int(r[2])) for r in rows if r[0] == "estop"]
    text = open(log).read()
    problems = []

    def check(ok, what):
        if not ok:
            problems.append(what)

    # The e-stop, under faults: it reaches the robot as a zero, and every command seen while it
    # is held is zero.
    on = next((t for t, s in estop if s == 1), None)
    off = next((t for t, s in estop if on is not None and s == 0 and t > on), None)
    if on is None or off is None:
        fail("the e-stop was not switched on and off")
    before = [c for c in cmds if c[0] < on and c[1] > 0.05]
    # By index: the watcher takes commands in batches, so several share an arrival time.
    at = next((i for i, (t, v, w) in enumerate(cmds) if t > on and v == 0 and w == 0), None)
    first_zero = cmds[at][0] if at is not None else None
    held = [c for c in cmds[at:] if c[0] < off] if at is not None else []
    after = [c for c in cmds if off + 1.5 < c[0] < killed_at and c[1] > 0.05]
    reach = first_zero - on if first_zero is not None else float("nan")
    print("e-stop: %d commands moving before; zero reached the robot %.3f s after the e-stop; "
          "%d commands while held, all zero: %s; %d moving after the release"
          % (len(before), reach, len(held), all(c[1] == 0 and c[2] == 0 for c in held), len(after)))
    check(before, "drive did not drive before the e-stop")
    # Within 2 s: a lost e-stop is repeated 0.2 s later, a lost zero command resent (DDS
    # reliable, TCP), each after a delay of up to 0.13 s.
    check(first_zero is not None and reach <= 2.0, "the e-stop did not reach the robot as a zero within 2 s")
    moving_held = [c for c in held if (c[1], c[2]) != (0.0, 0.0)]
    check(len(held) >= 5 and not moving_held,
          "commands while the e-stop was held were not all zero: %s (held from %.3f to %.3f)"
          % (moving_held[:5], first_zero or 0, off))
    check(after, "drive did not drive again after the e-stop's release")
    check("e-stop on: commanding zero" in text, "drive did not report the e-stop")

    # The watchdog: in drive's own terms, from its recording (the promise: zero within 0.5 s
    # of the last scan it received); and as the robot side saw it, where the faults' delays
    # and losses on both ways add to it.
    own = watchdog_in_drives_trace(mcap_path)
    first_run = [t for t in scans if t < killed_at + 1.0]
    last = first_run[-1]
    zero = next((t for t, v, w in cmds if t > last and v == 0 and w == 0), None)
    seen = zero - last if zero is not None else float("nan")
    print("watchdog: zero %.3f s after the last scan drive received (its recording); seen by the "
          "robot side %.3f s after the last scan it saw" % (own, seen))
    check(0.45 <= own <= 0.55, "drive commanded zero %.3f s after its last scan" % own)
    # The robot side adds the zero command's delay (up to 0.13 s, and a resend when it is
    # lost), the two scans' delays' difference, and a scan period when it lost the last scan
    # drive got: it must see the zero, within 2 s.
    check(zero is not None and seen <= 2.0, "the robot saw zero %.3f s after its last scan" % seen)
    check("no scan on /scan for 0.5 s: commanding zero" in text, "no watchdog warning")

    # The robot driver comes back: the same drive is matched to it and drives it again.
    scans_back = [t for t in scans if t > returned_at]
    moving_back = [c for c in cmds if c[0] > returned_at and c[1] > 0.05]
    if scans_back and moving_back:
        print("return: the new driver's first scan seen %.2f s after its start; drive moved it "
              "%.2f s after its start (%d moving commands, the same drive process)"
              % (scans_back[0] - returned_at, moving_back[0][0] - returned_at, len(moving_back)))
    check(scans_back, "no scan from the returned robot driver")
    check(moving_back, "drive did not drive the returned robot driver")
    check("scans on /scan again: driving" in text, "drive did not report the scans' return")
    if problems:
        fail("; ".join(problems))


if __name__ == "__main__":
    if sys.argv[1] == "record":
        record(*sys.argv[2:7])
    elif sys.argv[1] == "drive":
        drive(*sys.argv[2:7])
    else:
        sys.exit(__doc__)
