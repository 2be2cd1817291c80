#!/usr/bin/env python3
"""How far MuJoCo's own median of five saturated-action runs moves with round-off.

`sim/tests/native_stability.rs` compares the median, over its runs, of the lowest point any
floor-colliding geom reaches under 10 000 control steps of saturated actions (the reset state and
copies moved by 1e-15·N(0, 1)) with MuJoCo's median of its runs in `tests/golden/` (five, or 25
where the five spread). The tasks are chaotic, so each run is a sample of a spread. This script
runs MuJoCo `--runs` times the same way (`saturated` of `scripts/mujoco_reference.py`, exactly
`--runs` runs: run k is the golden's run k where the golden has one) and prints the lows, the
medians of the disjoint groups of five, and the median of all: the noise floor of the test's
statistic in MuJoCo itself.

Versions are pinned in `scripts/requirements.txt`. From the repository root:
    python scripts/saturated_spread.py [--tasks half_cheetah,walker2d] [--runs 25] [--pattern alternating]
"""
import argparse
import statistics

import mujoco_reference as ref


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="half_cheetah,walker2d")
    parser.add_argument("--runs", type=int, default=25)
    parser.add_argument("--pattern", default="alternating", choices=["plus", "minus", "alternating"])
    args = parser.parse_args()
    if args.runs < 5 or args.runs % 5:
        parser.error(f"--runs is {args.runs}, expected a positive multiple of 5")
    for task in args.tasks.split(","):
        if task not in ref.GYM_IDS:
            parser.error(f"unknown task {task!r}, expected one of {', '.join(ref.GYM_IDS)}")
        lows = ref.saturated(task, runs=args.runs, patterns=(args.pattern,), chaotic_runs=args.runs)[args.pattern]
        if lows is None:
            print(f"{task}: no floor-colliding geom")
            continue
        mm = [1e3 * x for x in lows]
        groups = [statistics.median(mm[i : i + 5]) for i in range(0, len(mm), 5)]
        print(f"{task} {args.pattern}, {args.runs} runs: lows (mm, sorted) {', '.join(f'{x:.1f}' for x in sorted(mm))}")
        print(
            f"  medians of the disjoint groups of five (the first is the golden's first five): {', '.join(f'{g:.1f}' for g in groups)};"
            f" range {max(groups) - min(groups):.1f} mm; median of all {statistics.median(mm):.1f} mm"
        )


if __name__ == "__main__":
    main()
