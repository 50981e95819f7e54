"""The figure line every peer prints, in the format of `bfuse bench`:
`LABEL: min A, median B, max C UNIT over N passes`, so one parser reads both."""

import statistics


def figure(label, unit, values, decimals):
    d = decimals
    n = len(values)
    return (
        f"{label}: min {min(values):.{d}f}, median {statistics.median(values):.{d}f}, "
        f"max {max(values):.{d}f} {unit} over {n} {'pass' if n == 1 else 'passes'}"
    )
