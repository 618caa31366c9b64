"""Is a front suspension worth it? The numbers of docs/compare.md.

Compares the paper scooter (``paper-2.5bar-23kmh``) with the same scooter and the front
suspension of ``design-suspension-isolation`` only (``docs/examples/front-suspension.toml``)
and with the full design case (front and rear suspension, deck and grip isolation), at the
paper's operating point (23 km/h, class A, λ_min = 0.1 m) and over 10-30 km/h, and writes
the memo (``freqscoot compare`` does the same from the command line); then the same designs on the
cut-off-free road (tire enveloping, numerical λ_min = 0.02 m).

    python benchmarks/compare_front_suspension.py [--out reports/compare-front-suspension.pdf]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import freqscoot as fs

ROOT = Path(__file__).resolve().parents[1]
FRONT = ROOT / "docs" / "examples" / "front-suspension.toml"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports/compare-front-suspension.pdf", help="memo (.pdf or .html)")
    args = ap.parse_args(argv)
    cmp = fs.compare("paper-2.5bar-23kmh", FRONT, "design-suspension-isolation",
                     speed_range_kmh=np.linspace(10.0, 30.0, 5))
    for line in cmp.summary_lines():
        print(line)
    for i in (1, 2):
        print(f"\n{cmp.names[i]} vs {cmp.names[0]}: all metrics at {cmp.operating_point_text()}")
        print("| metric | base | variant | change | ISO label |\n|---|---|---|---|---|")
        for m, unit, b, v, ch, iso in cmp.metric_rows(i):
            print(f"| {m} [{unit}] | {b} | {v} | {ch} | {iso} |")
        print("\n| base mode | [Hz] | variant mode | [Hz] | change | MAC |\n|---|---|---|---|---|---|")
        for row in cmp.mode_rows(i):
            print("| " + " | ".join(row) + " |")
        print("\n| v [km/h] | Wk base | Wk variant | Δ | Wh base | Wh variant | Δ | DLC front base | variant | Δ "
              "| DLC rear base | variant | Δ |\n|" + "---|" * 13)
        for row in cmp.speed_rows(i):
            print("| " + " | ".join(row) + " |")
    # The same three designs on the cut-off-free road (tire enveloping, numerical λ_min = 0.02 m,
    # docs/enveloping.md): the paper's λ_min = 0.1 m is a numerical limit that sets comfort numbers.
    env = fs.compare(fs.load_config("paper-2.5bar-23kmh").replace(short_wavelength="enveloping", lambda_min_m=0.02),
                     FRONT, "design-suspension-isolation", speed_range_kmh=np.linspace(10.0, 30.0, 5))
    for i in (1, 2):
        print(f"\n{env.names[i]} vs {env.names[0]} on the cut-off-free road: all metrics at {env.operating_point_text()}")
        print("| metric | base | variant | change | ISO label |\n|---|---|---|---|---|")
        for m, unit, b, v, ch, iso in env.metric_rows(i):
            print(f"| {m} [{unit}] | {b} | {v} | {ch} | {iso} |")
    print(f"\nwrote {cmp.write(args.out)}")


if __name__ == "__main__":
    main()
