#!/usr/bin/env python3
"""Write a SYNTHETIC identification record of any length, for the scaling benchmark.

Nothing here was measured. The record is data/ident.csv (200,000 samples of the truth plant
under white noise at 10 kHz, scripts/gen_sample_data.py) repeated, or cut, to the requested
length, with the time column continued (t = k / 10000 s): the input is periodic with period
200,000 samples, and the output is the shipped output repeated, so that at each join the
plant's state restarts from rest (a transient of about 100 samples every 200,000, far below
the 30 dB output noise). It is meant for timing and memory (bench/run.sh, "identify scaling"),
not for accuracy studies. Large records belong in /tmp: do not commit them.

Python 3 standard library only; about 1.5 s per million rows.

Usage
-----
    python3 scripts/gen_long_record.py --samples N --out FILE [--source CSV]

    --samples N   rows to write (N >= 1)
    --out FILE    the CSV to write (header t,u,y, as data/ident.csv)
    --source CSV  the record to repeat (default data/ident.csv of this repository)
"""

import argparse
import os
import sys


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--source", default=os.path.join(here, "..", "data", "ident.csv"))
    args = ap.parse_args()
    if args.samples < 1:
        ap.error("--samples must be at least 1")
    rows = []
    with open(args.source) as f:
        for line in f:
            if line.startswith("#") or line.startswith("t,"):
                continue
            rows.append(line[line.index(",") + 1:])  # "u,y\n"
    if not rows:
        ap.error("%s has no data rows" % args.source)
    fs = 10000.0
    with open(args.out, "w") as out:
        out.write("# SYNTHETIC record (never measured): %s repeated to %d samples by "
                  "scripts/gen_long_record.py\n" % (os.path.basename(args.source), args.samples))
        out.write("t,u,y\n")
        block = []
        period = len(rows)
        for k in range(args.samples):
            block.append("%.10g,%s" % (k / fs, rows[k % period]))
            if len(block) == 100000:
                out.write("".join(block))
                block = []
        out.write("".join(block))
    return 0


if __name__ == "__main__":
    sys.exit(main())
