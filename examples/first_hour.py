"""The first hour in one script: solve one scenario, run a small study, read its
summary, and end in a plot of the energy against the take-off angular momentum.

1. Solve the paper's seed-umax15 scenario (the seed with u_max = 15 rad/s) with the default
   mesh of ``solve()`` and the command line alike (``mesh="auto"``: adaptive, free knots at
   the switches) and print the verdict.
2. Run examples/sweep.toml (P0 swept over three values, two methods; stored in OUT).
3. Print ``res.summary()`` (cases by group and outcome) and the solved costs.
4. Plot J against P0 for each method beside the joint angles (deg) of the cheapest
   verified case, and write OUT/first-hour.png.

    python examples/first_hour.py [OUT]
"""

from _output import STUDY, output_dir


def main() -> None:
    from matplotlib.figure import Figure

    from hopmodel import flight_ocp, paper_scenario
    from methods import solve
    from studies import run

    out = output_dir()
    sol = solve(flight_ocp(paper_scenario("seed-umax15")), method="lgl")
    print(f"seed-umax15 by lgl: verified={sol.verified}, J = {sol.cost:.6g} rad^2/s")

    res = run(STUDY, workers=1, quiet=True, store=out)
    print(res)
    print(res.summary().to_string())
    solves = res.solves
    print(solves[["case", "method", "P0", "verified", "cost"]].to_string(index=False))

    fig = Figure(figsize=(10, 3.6), layout="constrained")
    ax_j, ax_x = fig.subplots(1, 2)
    for method, rows in solves.groupby("method"):
        ok = rows[rows["verified"].fillna(False).astype(bool)]
        ax_j.plot(ok["P0"], ok["cost"], "o-", label=method)
    ax_j.set(xlabel="P0 (kg m$^2$/s)", ylabel="J (rad$^2$/s)", title="energy against P0 (verified cases)")
    ax_j.legend()
    best = solves[solves["verified"].fillna(False).astype(bool)].sort_values("cost").iloc[0]
    res.solution(best["case"]).plot(ax=ax_x, which="x")  # angles in deg, as the reports show them
    ax_x.set_title(f"joint angles of {best['case']}")
    fig.savefig(out / "first-hour.png")
    print("wrote", out / "first-hour.png")


if __name__ == "__main__":  # studies.run starts worker processes, which import this file
    main()
