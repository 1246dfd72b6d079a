"""Plot a hopper solution: joint angles, joint rates with their bounds, costates.

Writes OUT/seed-T1.png and OUT/seed-T1-controls-costates.png.

    python examples/plot_solution.py [OUT]
"""

from _output import output_dir

from hopmodel import flight_ocp, paper_scenario
from methods import solve

out = output_dir()
sol = solve(flight_ocp(paper_scenario("seed-T1")), method="lgl", nodes=10, segments=4, mesh="adaptive")
print(sol)
fig = sol.plot()  # a matplotlib Figure: states, controls (bounds dashed), costates
fig.savefig(out / "seed-T1.png")
print("wrote", out / "seed-T1.png")

# Two kinds side by side on Axes of your own:
from matplotlib.figure import Figure  # noqa: E402

fig = Figure(figsize=(10, 3), layout="constrained")
sol.plot(ax=fig.subplots(1, 2), which=("u", "costate"))
fig.savefig(out / "seed-T1-controls-costates.png")
print("wrote", out / "seed-T1-controls-costates.png")
