"""Read a study's results: the table, one case's Solution, its trajectory as a table,
and the solution saved to a file and read back.

    python examples/read_results.py [OUT]
"""

from _output import STUDY, output_dir

from methods import Solution
from studies import run


def main() -> None:
    out = output_dir()
    res = run(STUDY, workers=1, quiet=True, store=out)  # from the store if it ran there before
    table = res.solves  # the solve cases, with their results (res.table: every case, common columns)
    print(f"{len(table)} cases, {len(res.failed)} not verified")
    # Both methods agree on each optimum: the spread of J over the methods, per P0.
    print(table.groupby("P0")["cost"].agg(["min", "max"]))

    case = table.loc[table["cost"].idxmin(), "case"]
    sol = res.solution(case)  # a methods.Solution, rebuilt from the store
    print(case, "->", sol)
    print(sol.to_dataframe(dense=5).round(4))

    path = sol.save(out / "best.npz")
    back = Solution.load(path)
    print(
        f"saved to {path} and read back: same cost {back.cost == sol.cost}, "
        f"same verification {back.verification == sol.verification}"
    )


if __name__ == "__main__":  # studies.run starts worker processes, which import this file
    main()
