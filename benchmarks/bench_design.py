"""Figures of issue #11 (docs/enveloping.md, docs/modes.md, docs/rider-and-tires.md).

Run:  python benchmarks/bench_design.py            (Markdown tables; ~10 s)

1. Deck Wk RMS against speed on paper-2.5bar-23kmh under the paper's road cut-off
   (λ_min 0.05 / 0.1 / 0.2 m) and under the tire-enveloping input (parabolic and uniform
   contact pressure, contact length ×0.5 / ×1 / ×1.5), with the numerical λ_min of the
   enveloping input moved from 0.05 to 0.02 m to show it no longer matters.
2. Mode labels through the pitch / upper-body veering: the issue's 70-80 kg example (the
   80 kg rider values fixed, as the cases were before #11) and the derived rider.
3. The paper cases' modes with the fixed and the derived rider.
4. What the design case's metrics become under the enveloping input.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

import freqscoot as fs  # noqa: E402
from freqscoot.metrics import evaluate  # noqa: E402
from freqscoot.model.modes import by_character  # noqa: E402

CASE = "paper-2.5bar-23kmh"
SPEEDS = np.array([10.0, 15.0, 17.0, 20.0, 23.0, 25.0])
#: The rider values the shipped cases fixed before #11 (80 kg): explicit values win.
FIXED_RIDER = {"rider.pitch_inertia_kgm2": 3.0, "rider.ankle_stiffness_Nm_rad": 2550.0}


def wk_against_speed() -> list[tuple[str, np.ndarray]]:
    cfg = fs.load_config(CASE)
    env = {"short_wavelength": "enveloping", "lambda_min_m": 0.02}
    rows = []
    for lm in (0.05, 0.1, 0.2):
        rows.append((f"cut-off, λ_min = {lm:g} m" + (" (the paper's)" if lm == 0.1 else ""),
                     cfg.replace(short_wavelength="cutoff", lambda_min_m=lm)))
    rows.append(("**enveloping, parabolic pressure, contact length (physical input)**", cfg.replace(**env)))
    rows.append(("enveloping, parabolic, numerical λ_min = 0.05 m instead of 0.02 m",
                 cfg.replace(**dict(env, lambda_min_m=0.05))))
    rows.append(("enveloping, parabolic, contact length ×0.5", cfg.replace(**env, enveloping_scale=0.5)))
    rows.append(("enveloping, parabolic, contact length ×1.5", cfg.replace(**env, enveloping_scale=1.5)))
    rows.append(("enveloping, uniform pressure (rectangular patch)", cfg.replace(**env, enveloping_pressure="uniform")))
    return [(name, evaluate(c, {"speed_kmh": SPEEDS})["deck.wk_rms"]) for name, c in rows]


def veering(fixed: bool, masses) -> list[str]:
    cfg = fs.load_config(CASE).replace(**(FIXED_RIDER if fixed else {}))
    out = []
    for M in masses:
        ms = sorted(fs.modes(cfg.replace(rider_mass_kg=float(M))), key=lambda m: m.frequency_hz)[:2]
        cells = [f"`{m.label}` {m.frequency_hz:.2f} Hz (pitch {m.shares['pitch']:.0%}, "
                 f"upper {m.shares['rider_upper']:.0%})" for m in ms]
        out.append(f"| {M:g} | " + " | ".join(cells) + " |")
    return out


def followed(masses) -> list[str]:
    """mode.pitch_hz of a sweep over the rider mass from the 80 kg base (fixed rider): by MAC."""
    base = fs.load_config(CASE).replace(**FIXED_RIDER)
    r = evaluate(base, {"rider_mass_kg": np.asarray(masses, dtype=float)})
    return [f"| {M:g} | {f:.3f} | {m:.3f} |" for M, f, m in zip(masses, r["mode.pitch_hz"], r["mode.pitch_mac"])]


def paper_modes() -> list[str]:
    out = []
    for case in fs.CASES:
        for name, over in (("fixed (before #11)", FIXED_RIDER), ("derived (segment data)", {})):
            c = fs.load_config(case).replace(**over)
            m = by_character(fs.modes(c))
            d = c.derived()
            inertia = d.get("rider.pitch_inertia_kgm2", c["rider.pitch_inertia_kgm2"])
            ankle = d.get("rider.ankle_stiffness_Nm_rad", c["rider.ankle_stiffness_Nm_rad"])
            out.append(f"| {case} | {name}: {inertia:.2f} kg·m², {ankle:.0f} N·m/rad | "
                       + " | ".join(f"{m[k].frequency_hz:.2f}" for k in ("pitch", "rider_upper", "front_wheel", "rear_wheel"))
                       + " |")
    return out


def design_case() -> list[str]:
    new = fs.load_config("design-suspension-isolation")
    old = new.replace(short_wavelength="cutoff", lambda_min_m=0.1)
    a, b = evaluate(old), evaluate(new)
    keys = ("deck.wk_rms", "handlebar.wh_rms", "front.dlc", "rear.dlc")
    return [f"| {k} | {a[k][0]:.4g} | {b[k][0]:.4g} | {100 * (b[k][0] / a[k][0] - 1):+.1f} % |" for k in keys]


def main():
    print("Deck Wk RMS [m/s²] on paper-2.5bar-23kmh (A road, 2.5 bar, 80 kg), by speed [km/h]:\n")
    print("| road input | " + " | ".join(f"{v:g}" for v in SPEEDS) + " | ×(25/10) |")
    print("|---|" + "---|" * (len(SPEEDS) + 1))
    for name, w in wk_against_speed():
        print(f"| {name} | " + " | ".join(f"{x:.2f}" for x in w) + f" | {w[-1] / w[0]:.2f} |")
    slope = {}
    for name, w in wk_against_speed()[:4]:
        slope[name] = np.polyfit(SPEEDS, w, 1)[0]
    print("\nLinear-fit slope [m/s² per km/h]: " + "; ".join(f"{k}: {v:.3f}" for k, v in slope.items()))
    print("\nThe two lowest modes through the pitch / upper-body veering, issue example (80 kg values fixed):\n")
    print("| rider mass [kg] | lower mode | upper mode |\n|---|---|---|")
    print("\n".join(veering(True, np.arange(70, 81, 1))))
    print("\nmode.pitch_hz of evaluate() over the rider mass, base design 80 kg (fixed rider), followed by MAC:\n")
    print("| rider mass [kg] | mode.pitch_hz [Hz] | mode.pitch_mac [-] |\n|---|---|---|")
    print("\n".join(followed(np.arange(70, 81, 2))))
    print("\nSame with the derived rider (pitch inertia and ankle stiffness follow the mass):\n")
    print("| rider mass [kg] | lower mode | upper mode |\n|---|---|---|")
    print("\n".join(veering(False, [50, 55, 57, 58, 60, 62, 63, 65, 70, 80, 100])))
    print("\nPaper cases' modes [Hz] with the fixed and the derived rider (paper: pitch ≈ 4.5, front ≈ 21, "
          "rear ≈ 50 Hz at 2.5 bar / ≈ 45 Hz at 1.5 bar):\n")
    print("| case | rider pitch inertia, ankle stiffness | pitch | rider_upper | front_wheel | rear_wheel |")
    print("|---|---|---|---|---|---|")
    print("\n".join(paper_modes()))
    print("\ndesign-suspension-isolation: cut-off at 0.1 m (before #11) vs enveloping (now):\n")
    print("| metric | cut-off 0.1 m | enveloping | change |\n|---|---|---|---|")
    print("\n".join(design_case()))


if __name__ == "__main__":
    main()
