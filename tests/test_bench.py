"""spinax.bench at tiny sizes: the files are written, tables well-formed, numbers finite.

Benchmarks measure; these tests only check that each benchmark runs end to end and reports
sane numbers (a smoke test, not a timing). One solver each keeps the compilations few.
"""

import math

import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax.bench import _exact_path, _report, _stability, _throughput, _work_precision, main
from spinax.bench._machine import cpu_model


def _table(text: str, title: str) -> list[list[str]]:
    """The rows (cells) of the first Markdown table after the heading ``title``."""
    rows = []
    for line in text.split(title, 1)[1].splitlines():
        if not line.startswith("|"):
            if rows:
                break
            continue
        if not line.startswith("| ---"):
            rows.append([cell.strip() for cell in line.strip("|").split(" | ")])
    return rows


@pytest.fixture
def one_solver(monkeypatch):
    """Every benchmark compares renormalised RK4 alone (fixed) and no adaptive method."""
    only = lambda quick: {"RK4 (renormalised)": spinax.Renormalise(spinax.solvers.RK4())}
    for module in (_work_precision, _stability):
        monkeypatch.setattr(module, "fixed_step", only)
    monkeypatch.setattr(_work_precision, "adaptive", lambda quick: {})


@pytest.mark.slow  # a benchmark's smoke run (~30 s of compilation); its ratio logic is tested below
def test_throughput_tiny(tmp_path, monkeypatch):
    solvers = {"Renormalise(RK4)", "NoSquish"}
    peers = {_throughput.RK4, _throughput.NO_SQUISH, _throughput.BASELINE, _throughput.NUMPY}
    everything = _throughput.fixed_step_solvers()
    chosen = {name: everything[name] for name in solvers}
    monkeypatch.setattr(_throughput, "fixed_step_solvers", lambda: chosen)
    measure = _throughput._stepper.measure
    one = {"NoSquish": spinax.solvers.NoSquish()}
    monkeypatch.setattr(
        _throughput._stepper, "measure", lambda n, steps: measure(n=4, steps=5, solvers=one)
    )
    path, brief = _throughput.run(
        tmp_path, quick=True, solver_sizes=(4,), peer_sizes=(4,), peers=peers, extras=False
    )
    assert brief.name == "speed_brief.md" and "!!! info" in brief.read_text()
    text = path.read_text()
    rows = _table(text, "## Solvers")
    assert rows[0] == ["solver", "how", "N", "particle-steps/s", "/ plain diffrax RK4"]
    measured = solvers | {_throughput.PER_BODY}  # RK4 also with I and torque per body
    assert {(r[0], r[1]) for r in rows[1:]} == {
        (name, how)
        for name in measured
        for how in ("spinax.integrate", "inside the caller's jit", _throughput.STEP_ALONE)
    }
    assert all(float(r[3]) > 0 and float(r[4]) > 0 for r in rows[1:])
    peer_rows = _table(text, "## Peers")[1:]
    assert {r[0] for r in peer_rows} == peers
    ratios = _table(text, "## Ratios to the peers")[1:]
    assert {r[3] for r in ratios} == {_throughput.BASELINE, _throughput.NUMPY}
    assert all(float(r[4]) > 0 for r in ratios)
    stepper = _table(text, "## Stepper loop against integrate")[1:]
    assert [r[0] for r in stepper] == ["Stepper loop, NoSquish", "integrate, NoSquish"]
    assert all(float(r[1]) > 0 for r in stepper)
    assert "## Machine" in text


def test_speed_brief_pivots_each_solver_into_one_row_fastest_first():
    ratios = [
        ("Slow", "spinax.integrate", 10, 1.0, 0.5),
        ("Fast", "spinax.integrate", 10, 4.0, 2.0),
        ("Fast", "inside the caller's jit", 10, 5.0, 2.5),
        ("Fast", _throughput.STEP_ALONE, 10, 6.0, 3.0),
        ("Fast", "spinax.integrate", 3, 9.0, 9.0),  # another N: not in the brief
    ]
    peers = [("rk4", 1000, 2.0, "numpy", 4.0), ("rk4", 100_000, 2.0, "numpy", 8.0)]
    brief = _throughput.speed_brief(ratios, peers)
    solvers = _table(brief, "### Solvers, N = 10,")
    assert solvers[1:] == [["Fast", "4", "5", "6", "2"], ["Slow", "1", "–", "–", "0.5"]]
    assert _table(brief, "### Peers, N = 1000,")[1:] == [["rk4", "2", "numpy", "4"]]


def test_step_alone_runs_the_same_steps_as_integrate():
    body, _, state = _throughput._bodies(3)
    runs = _throughput._solver_runs("DirectEuler", spinax.solvers.DirectEuler(), body, state, 5)
    through_integrate = runs[("DirectEuler", "spinax.integrate")]()
    alone = runs[("DirectEuler", _throughput.STEP_ALONE)]().to_state()
    np.testing.assert_allclose(alone.q, through_integrate.q[-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(alone.omega, through_integrate.omega[-1], rtol=0, atol=1e-14)
    assert not np.allclose(alone.omega, state.omega)  # five steps under a torque moved it


def test_every_solver_is_in_the_throughput_run():
    names = set(_throughput.fixed_step_solvers())
    for name in ("NoSquish", "Spiral", "ExactFreeSplitting", "Renormalise(RK4)"):
        assert name in names
    assert not {"RK4", "Renormalise", "AbstractSplitting"} & names


def test_work_precision_tiny(tmp_path, one_solver):
    paths = _work_precision.run(tmp_path, quick=True, names=("gimbal_lock",))
    assert {p.name for p in paths} == {"work_precision.md", "wp_gimbal_lock.png"}
    assert (tmp_path / "wp_gimbal_lock.png").stat().st_size > 1000
    rows = _table((tmp_path / "work_precision.md").read_text(), "## gimbal_lock")
    assert rows[0][:5] == ["method", "dt or rtol", "steps", "angle error", "ω error"]
    (coarse, fine) = rows[1:]
    assert int(coarse[2]) == 32 and int(fine[2]) == 128
    # RK4 is fourth order: 4× the steps, ~256× smaller error (well above 50×)
    assert float(fine[3]) < float(coarse[3]) / 50 and float(coarse[3]) < 1e-4
    assert float(coarse[6]) == 4 * 32


def test_largest_stable_step_of_rk4_under_damping():
    # RK4's real-axis stability limit is γh = 2.785 (docs/derivations.md §2)
    body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.asarray([1.0, 2.0, 3.0])), spinax.ProportionalDamping(10.0)
    )
    state = spinax.State(jnp.asarray([1.0, 0.0, 0.0, 0.0]), jnp.asarray([1.0, -2.0, 3.0]))
    norm0 = float(jnp.linalg.norm(state.omega))
    stable = lambda y: jnp.all(jnp.isfinite(y.q)) & (jnp.linalg.norm(y.omega) <= norm0)
    solver = spinax.Renormalise(spinax.solvers.RK4())
    products = (1.0, 2.0, 2.7, 2.9, 4.0)
    assert _stability._largest_stable(solver, body, state, products, 10.0, stable) == 2.7


@pytest.mark.slow  # a benchmark's smoke run; the throughput one stays by default
def test_stability_tiny(tmp_path, one_solver, monkeypatch):
    monkeypatch.setattr(_stability, "STEPS", 50)
    paths = _stability.run(tmp_path, quick=True)
    names = {p.name for p in paths}
    assert names == {
        "stability.md", "stability_steps.png", "stability_long_run.png", "stability_gimbal_lock.png"
    }  # fmt: skip
    text = (tmp_path / "stability.md").read_text()
    limits = _table(text, "## Largest stable step")[1:]
    # RK4's real-axis limit is γh = 2.785: the grid's last stable point lies below it
    damped = [r for r in limits if r[1].startswith("γh")]
    assert damped and 1 <= float(damped[0][3]) < 2.785
    gimbal = {r[0]: float(r[1]) for r in _table(text, "## Gimbal lock")[1:]}
    assert gimbal["quaternion, RK4 dt 0.01"] < 1e-8
    assert gimbal["Euler XYZ, RK4 dt 0.01"] > 1e3 * gimbal["quaternion, RK4 dt 0.01"]


@pytest.mark.slow  # a benchmark's smoke run; the throughput one stays by default
def test_exact_path_tiny(tmp_path):
    (path,) = _exact_path.run(tmp_path, quick=True)
    text = path.read_text()
    (header, row) = _table(text, "# Exact path")
    assert header[-1] == "max angle gap (rad)" and row[0] == "100"
    # The closed form and Tsit5 at rtol 1e-10 describe the same motion.
    assert float(row[-1]) < 1e-8
    (_, fixed, adaptive) = _table(text, "Renormalise(Tsit5)")
    for r in (fixed, adaptive):
        assert all(math.isfinite(float(x)) and float(x) > 0 for x in r[2:])


def test_every_written_table_names_its_machine_and_keeps_its_columns(tmp_path):
    """``write_text`` opens each file with the machine box (CPU model, precision, date), and a
    ``|`` in a heading or a cell (``|q|``) is escaped, so each row keeps its columns."""
    table = _report.markdown_table(("method", "max | |q| − 1 |"), [("a|b", 1.0)])
    path = _report.write_text(tmp_path, "t.md", "## T\n\n" + table, "float32")
    text = path.read_text()
    assert text.startswith('!!! info "Machine"') and cpu_model() in text and "float32;" in text
    header, row = _table(text, "## T")
    assert header == ["method", "max \\| \\|q\\| − 1 \\|"] and row == ["a\\|b", "1"]
    assert _report.markdown_table(("\\|q\\|",), []).startswith("| \\|q\\| |")  # once only


def test_chart_series_have_distinct_colours():
    """Up to 15 series (the work-precision charts draw 13) each get their own colour."""
    colors = _report.series_colors(_report.pyplot(), 15)
    assert len({tuple(c) for c in colors}) == 15


def test_main_rejects_unknown_benchmark(capsys):
    with pytest.raises(SystemExit):
        main(["speed", "--out", "x"])
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.slow  # a benchmark's smoke run; the throughput one stays by default
def test_compile_and_backprop_memory_reports_tiny():
    from spinax.bench._compile_memory import backprop_report, compile_report

    (first, second) = _table(compile_report(bodies=8), "## Compile time")[1:]
    assert int(first[2]) >= 1 and int(second[2]) == 0  # new values, no new compilation
    rows = _table(backprop_report(steps=(100, 1000), checkpoints=10, bodies=2), "## Backprop")[1:]
    (small, large) = (float(r[2]) for r in rows)
    assert 0 < small and large <= 1.5 * small  # the bound: 10× the steps, ≤ 1.5× memory


def test_solver_ratios_use_the_faster_baseline_measurement():
    rows = [
        (_throughput.BASELINE, "jax.jit", 10, 2.0, 0.1),
        ("A", "spinax.integrate", 10, 8.0, 0.1),
        (_throughput.BASELINE, "jax.jit, again at the end", 10, 4.0, 0.0),
    ]
    assert _throughput.solver_ratios(rows) == [("A", "spinax.integrate", 10, 8.0, 2.0)]


def test_help_lists_every_benchmark_with_what_it_measures(capsys):
    """``spinax bench --help`` and ``python -m spinax.bench --help``: plain text (no RST
    markup), one line per benchmark saying what it measures and how long a full run takes."""
    import subprocess
    import sys

    from spinax.bench._cli import ABOUT, BENCHMARKS
    from spinax.cli import main as spinax_main

    assert spinax_main(["bench", "--help"]) == 0
    text = capsys.readouterr().out
    module = subprocess.run(
        [sys.executable, "-m", "spinax.bench", "--help"], capture_output=True, text=True
    )
    assert module.returncode == 0 and module.stdout.split("\n", 1)[1] == text.split("\n", 1)[1]
    assert "``" not in text and ":func:" not in text
    assert set(BENCHMARKS) <= set(ABOUT)
    listed = text.split("benchmarks (", 1)[1]
    for name, (what, how_long) in ABOUT.items():
        line = next(line for line in listed.splitlines() if line.startswith(f"  {name} "))
        assert line.split(name, 1)[1].split()[0] == what.split()[0]
        assert how_long == "" or name in BENCHMARKS
    words = " ".join(listed.split())
    assert "scipy's own on JAX" in words and "gradient battery" in words


def test_compile_time_page_gives_each_gradient_its_ratio_to_the_value(tmp_path, monkeypatch):
    """The compile benchmark's page, with the fresh-process measurement replaced by made-up
    numbers (the real one compiles for minutes): one row per mode of the quick run's case, the
    gradient's first call divided by the value's."""
    from spinax.bench import _compile_time

    seconds = {("free", "value"): 2.0, ("free", "grad"): 5.0}

    def fake(case, mode):
        s = seconds[(case, mode)]
        return dict(case=case, mode=mode, first_call_s=s, cpu_s=s / 4, fusions=7, instructions=70)

    monkeypatch.setattr(_compile_time, "_in_fresh_process", fake)
    (path,) = _compile_time.run(tmp_path, quick=True)
    text = path.read_text()
    rows = _table(text, "# First call")
    assert rows[0][4:6] == ["/ value's (wall)", "/ value's (CPU)"]
    assert [r[:2] for r in rows[1:]] == [["free", "value"], ["free", "grad"]]
    assert rows[1][4] == "" and float(rows[2][4]) == 2.5 and float(rows[2][5]) == 2.5
    assert "Machine" in text
