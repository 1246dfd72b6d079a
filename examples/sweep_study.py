"""Run a small sweep study (examples/sweep.toml) and look at its table.

Results are stored in OUT/p0-sweep/; a second run finds them there and solves
nothing (``res.skipped``).

    python examples/sweep_study.py [OUT]
"""

from _output import STUDY, output_dir

from studies import run


def main() -> None:
    out = output_dir()
    res = run(STUDY, workers=1, quiet=True, store=out)
    print(f"{res.ran} cases solved, {res.skipped} found in {out}")
    print(res.solves[["case", "method", "P0", "verified", "cost", "iterations"]].to_string(index=False))
    again = run(STUDY, workers=1, quiet=True, store=out)
    print(f"run again: {again.ran} solved, {again.skipped} from the store")


if __name__ == "__main__":  # studies.run starts worker processes, which import this file
    main()
