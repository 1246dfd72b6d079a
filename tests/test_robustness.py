"""The robustness analysis through the runner: validation, reproducibility from the seed
(serial, split into blocks, on a process pool and on Dask), and what its rows say."""

from __future__ import annotations


import numpy as np
import pandas as pd
import pytest

import hopmodel
from studies import run
from studies.robustness import draws, samples
from studies.spec import load_study
from studies.spec_checks import StudyFileError

STUDY = """
[study]
name = "rob"
[scenarios.s]
base = "seed-umax15"
[[group]]
id = "mc"
kind = "robustness"
scenario = "s"
methods = [{{ method = "lgl", nodes = 10, segments = 4 }}]
samples = 6
seed = 5
blocks = {blocks}
errors = {{ P0_rel = 0.05, mass_rel = 0.05, inertia_rel = 0.1, posture_deg = 1.0 }}
controllers = [{{ controller = "open-loop", steps = 200 }},
               {{ controller = "tvlqr", Q = 1.0, R = 1.0, Qf = 1e3, steps = 200 }}]
"""

COLUMNS = [
    "controller",
    "sample",
    "P0_sample",
    "m1",
    "I3",
    "x0_th12_deg",
    "landing_th1_deg",
    "landing_th23_deg",
    "cost",
    "peak_u_ratio",
    "toe_min_m",
    "toe_strike",
]


def write(tmp_path, blocks, name="study.toml"):
    p = tmp_path / name
    p.write_text(STUDY.format(blocks=blocks))
    return p


def _rows(res) -> pd.DataFrame:
    return samples(res)[COLUMNS].sort_values(["controller", "sample"], ignore_index=True)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    return run(write(d, 1), workers=1, quiet=True)


def test_one_row_per_sample_and_controller(serial):
    df = samples(serial)
    assert len(df) == 12 and set(df["controller"]) == {"open-loop[steps=200]", "tvlqr[Q=1.0,R=1.0,Qf=1000.0,steps=200]"}
    assert serial.robustness["samples"].sum() == 6 and serial.robustness["success"].all()
    sc = hopmodel.paper_scenario("seed-umax15")
    # The sampled robots are the seed's draws applied to the scenario.
    z = draws(5, 6)
    ol = df[df["controller"] == "open-loop[steps=200]"].sort_values("sample")
    assert np.allclose(ol["P0_sample"], sc.P0 * (1 + 0.05 * z[:, 0]))
    assert np.allclose(ol["I3"], sc.params.I3 * (1 + 0.1 * z[:, 6]))
    assert np.allclose(ol["x0_th12_deg"], sc.x0_deg[1] + 1.0 * z[:, 8])
    # Clipped controls never exceed the bound; the landing error is the largest angle's.
    assert (df["peak_u_ratio"] <= 1 + 1e-12).all()
    errs = df[["landing_th1_deg", "landing_th12_deg", "landing_th23_deg"]].abs().max(axis=1)
    assert np.allclose(df["landing_error_deg"], errs)
    assert np.allclose(df["extra_cost"], df["cost"] - df["plan_cost"])
    # Open loop replays the planned rates (inside the bound): its energy is the plan's on
    # the same grid, whatever the robot.
    assert np.allclose(ol["extra_cost"], 0.0, atol=1e-12)


def test_blocks_and_pool_draw_the_same_samples(serial, tmp_path):
    split = run(write(tmp_path, 3), workers=2, quiet=True)
    assert len(split.robustness) == 3
    pd.testing.assert_frame_equal(_rows(serial), _rows(split))


def test_dask_rows_equal_serial(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        res = run(write(tmp_path, 2), scheduler=cluster.scheduler_address, quiet=True)
    pd.testing.assert_frame_equal(_rows(serial), _rows(res))


@pytest.mark.parametrize(
    "change, message",
    [
        (("samples = 6", "samples = 0"), r"`group\[mc\]\.samples`: expected an integer >= 1"),
        (("P0_rel = 0.05", "P0_rel = -0.05"), r"`group\[mc\]\.errors\.P0_rel`"),
        (("P0_rel = 0.05", "P0_err = 0.05"), r"`group\[mc\]\.errors\.P0_err`"),
        (('controller = "open-loop"', 'controller = "mpc"'), r"`group\[mc\]\.controllers\[0\]\.controller`"),
        (("Q = 1.0, ", ""), r"`group\[mc\]\.controllers\[1\]\.Q`"),
    ],
)
def test_bad_settings_name_the_key(tmp_path, change, message):
    p = tmp_path / "bad.toml"
    p.write_text(STUDY.format(blocks=1).replace(*change))
    with pytest.raises(StudyFileError, match=message):
        load_study(p)


def test_shipped_study_loads():
    st = load_study("robustness")
    kinds = {g.id: g.kind for g in st.groups}
    assert kinds["p0-umax15"] == kinds["p0-T1"] == "robustness"
    assert sum(c.kind_args["blocks"] == 2 for c in st.cases if c.kind == "robustness") == 6


def test_report_states_the_samples_numbers(serial, tmp_path):
    """The report's summary is the samples' own statistics, and its figures are written."""
    from reports.robustness import LANDING_TOL_DEG, sections

    secs = sections(serial, tmp_path)
    mc = secs[0]
    assert all(f.path.is_file() for f in mc.figures)
    df = samples(serial)
    for ctrl, g in df.groupby("controller"):
        share = 100 * float((g["landing_error_deg"] <= LANDING_TOL_DEG).mean())
        median = g["landing_error_deg"].median()
        text = next(p for p in mc.paragraphs if p.startswith("mc: "))
        assert f"{ctrl.split('[')[0]}: median landing error {median:.3g} deg" in text
        assert f"{share:.3g} % within" in text
    # No solve group here: the slope section says so instead of drawing.
    assert "no verified energy solves" in secs[1].paragraphs[0]
