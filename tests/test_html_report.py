"""The interactive report.html, the mode-shape figure and the phase of the frequency response.

Closed forms: the phase lag of a single damped oscillator. Cross-checks: the drawn steady motion
against the reported sieve metrics (two routes to the same first harmonic), the harmonic phase
against the simulated steady state. The page itself is opened in a real (headless) Chromium.
"""

from __future__ import annotations

import base64
import io
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import BASELINE, write_config

from vsopt.analysis.harmonic import build_harmonic_function, frequency_response, harmonic_response, phase_lag
from vsopt.analysis.pipeline import run_analysis
from vsopt.analysis.spectrum import harmonic_fit
from vsopt.cli import main
from vsopt.config import load_config
from vsopt.model.parameters import COORDINATES
from vsopt.report import write_analysis
from vsopt.report.figures import mode_shape_figure
from vsopt.report.scene import build_scene, first_harmonic

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--window-size=1300,1100",
)


def harmonic_config(tmp_path: Path, name: str, **parameters) -> Path:
    """The baseline machine without simulations (the harmonic steady state only): fast."""
    import yaml

    params = yaml.safe_load(BASELINE.read_text())["parameters"]
    return write_config(tmp_path, name, base=BASELINE, parameters={**params, **parameters}, free=None, forced=None)


@pytest.fixture(scope="module")
def beta45(tmp_path_factory, model):
    return run_analysis(
        load_config(harmonic_config(tmp_path_factory.mktemp("b45"), "beta45", beta="45 deg")), model=model
    )


def test_mode_shapes_tell_in_phase_from_anti_phase(beta45, model):
    """At beta = 45 deg two modes move x and y together: one with x = y, one with x = -y; the figure draws
    the frame moved along +(1, 1) in one and along (1, -1) in the other, and the signed bars differ in sign."""
    fig = mode_shape_figure(beta45, model)
    views, shapes = fig.axes  # every mode's views in one frame, its bars in the other, a row a mode
    tops = {g: [ln for ln in views.lines if ln.get_gid() == g] for g in ("top rest", "top displaced")}
    pairs = []
    for j, mode in enumerate(beta45.modal.modes):
        if {"x", "y"} <= set(mode.dominant):
            rest, moved = tops["top rest"][j], tops["top displaced"][j]
            dy, dx = (
                np.mean(moved.get_xdata()) - np.mean(rest.get_xdata()),
                np.mean(moved.get_ydata()) - np.mean(rest.get_ydata()),
            )
            bars = [p.get_height() for p in shapes.patches if p.get_gid() == f"shape {j}"]
            pairs.append((np.sign(dx * dy), np.sign(bars[0] * bars[1]), mode.shape))
    assert len(pairs) == 2, f"expected two modes dominated by x and y at beta = 45 deg, got {len(pairs)}"
    (drawn_a, bars_a, shape_a), (drawn_b, bars_b, shape_b) = pairs
    assert drawn_a == -drawn_b != 0, f"the two x-y modes are drawn alike (shapes {shape_a}, {shape_b})"
    assert bars_a == drawn_a and bars_b == drawn_b, "signed bars disagree with the drawn frame"
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_phase_lag_closed_form(single_mass_params):
    """A single damped mass on springs: lag = atan2(c w, k - M w^2), 0 below, 90 deg at and 180 deg above resonance."""
    p, k, wn, c, model = single_mass_params
    fr = frequency_response(build_harmonic_function(model), p, 0.2 * wn / (2 * np.pi), 3 * wn / (2 * np.pi), 301)
    w = 2 * np.pi * fr.frequency_hz
    expected = np.degrees(np.arctan2(c * w, k - p.M * w**2))
    i = COORDINATES.index("y")
    np.testing.assert_allclose(
        fr.phase_lag_deg[:, i], expected, atol=1e-7, err_msg="phase lag of the single mass vs atan2(c w, k - M w^2)"
    )


@pytest.fixture(scope="module")
def single_mass_params(params, model):
    from conftest import single_mass

    p, k, wn = single_mass(params, zeta=0.05)
    return p, k, wn, 2 * 0.05 * np.sqrt(k * p.M), model


def test_phase_lag_matches_simulation(baseline_result, harmonic_fn):
    """The harmonic phase of y at the drive against the first harmonic fitted to the simulated steady state."""
    r = baseline_result
    cfg = r.loaded.config
    steady = r.forced.last(cfg.forced.duration - cfg.forced.settle)
    fit = harmonic_fit(steady.t, steady.q, r.params.omega)
    i = COORDINATES.index("y")
    a, b = fit["a"][0][i], fit["b"][0][i]  # y = a cos + b sin = A sin(w t - lag)
    simulated = np.degrees(np.arctan2(-a, b))
    harmonic = phase_lag(harmonic_response(harmonic_fn, r.params).X[None, :])[0, i]
    assert abs(simulated - harmonic) < 1e-4, f"phase lag of y: simulated {simulated:.6f} vs harmonic {harmonic:.6f} deg"


def test_drawn_motion_is_the_reported_motion(baseline_result, model):
    """The scene's sieve points (model displacement at the resampled last period) have the first harmonic that the
    report's sieve metrics fitted over the whole steady window: two routes, one motion."""
    scene = build_scene(baseline_result, model)
    steady = scene.motion("steady")
    a, b = first_harmonic(steady.displacement[:, scene.sieve], steady.phase)
    m = baseline_result.sieve
    # phase 0 of the scene is the start of the last period, t0; the metrics' harmonics are referred to t = 0
    t0 = baseline_result.forced.t[-1] - 2 * np.pi / baseline_result.params.omega
    c, s = np.cos(baseline_result.params.omega * t0), np.sin(baseline_result.params.omega * t0)
    a_ref, b_ref = m.a * c + m.b * s, -m.a * s + m.b * c
    scale = np.abs(m.a).max() + np.abs(m.b).max()
    assert np.abs(a - a_ref).max() < 1e-5 * scale and np.abs(b - b_ref).max() < 1e-5 * scale


def test_report_html_is_self_contained(baseline_result, model, tmp_path):
    out = write_analysis(baseline_result, tmp_path / "run", figures=("html",), model=model)
    page = (out / "report.html").read_text(encoding="utf-8")
    assert not list(out.glob("*.png")), "html only: no static figures"
    head, _, rest = page.partition("</head>")
    assert "<script src" not in page and "<link" not in page, "the page loads nothing from outside"
    data = json.loads(rest.split('<script type="application/json" id="machine-data">')[1].split("</script>")[0])
    assert [m["key"] for m in data["motions"]] == ["steady"] + [f"mode{j}" for j in range(1, 7)]
    assert "mode_shapes.png" not in (out / "report.md").read_text() and "report.html" in (out / "report.md").read_text()


def test_cli_figures_choice(tmp_path):
    from vsopt import cli, report

    assert cli.FIGURE_KINDS == report.FIGURE_KINDS, "one vocabulary of figure kinds"
    cfg = harmonic_config(tmp_path, "quick")
    assert main(["run", str(cfg), "--out", str(tmp_path / "none"), "--no-figures", "--quiet"]) == 0
    assert not list((tmp_path / "none").glob("*.png")) and not (tmp_path / "none" / "report.html").exists()
    assert (tmp_path / "none" / "report.md").exists()
    assert main(["run", str(cfg), "--out", str(tmp_path / "png"), "--figures", "png", "--quiet"]) == 0
    assert (tmp_path / "png" / "mode_shapes.png").exists() and not (tmp_path / "png" / "report.html").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--figures", "pdf"], "--figures: unknown kind 'pdf'; expected png, html or both (png,html)"),
        (["--figures", "png", "--no-figures"], "not allowed with argument"),
    ],
    ids=["unknown-kind", "both-flags"],
)
def test_cli_bad_figures(tmp_path, capsys, argv, message):
    cfg = harmonic_config(tmp_path, "bad")
    assert main(["run", str(cfg), "--out", str(tmp_path / "out"), *argv]) == 2  # argparse's exit, returned
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


# --- in a real browser -------------------------------------------------------------------------------------


def browser():
    """A headless Chromium driven by selenium, or pytest.skip saying what is missing."""
    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        pytest.skip(
            f"no browser to test the page in: {CHROMIUM} or {CHROMEDRIVER} missing "
            "(apt-get install chromium chromium-driver; .ci/run installs them where apt-get exists)"
        )
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (pip install -e '.[test]')")
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    profile = tempfile.mkdtemp(prefix="vsopt-chromium-")
    for flag in FLAGS + (f"--user-data-dir={profile}",):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    return driver, profile


def ink(png: bytes) -> float:
    """Fraction of the pixels that are not (near) white."""
    import matplotlib.image as mpimg

    img = mpimg.imread(io.BytesIO(png), format="png")[..., :3]
    return float(np.mean(np.any(img < 0.92, axis=-1)))


def changed(a: bytes, b: bytes) -> float:
    import matplotlib.image as mpimg

    x, y = (mpimg.imread(io.BytesIO(p), format="png")[..., :3] for p in (a, b))
    return float(np.mean(np.any(np.abs(x - y) > 0.05, axis=-1))) if x.shape == y.shape else 1.0


def shot(driver, element_id: str) -> bytes:
    el = driver.find_element("id", element_id)
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", el)
    return base64.b64decode(el.screenshot_as_base64)


def wait_for(driver, script: str, timeout: float = 20.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if driver.execute_script(script):
            return
        time.sleep(0.05)
    raise AssertionError(f"the page did not reach `{script}` within {timeout} s")


def redrawn(driver, element_id: str, before: bytes, timeout: float = 10.0) -> float:
    """Wait until the element's picture changes; the fraction of pixels that changed (0 if it never did)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        frac = changed(before, shot(driver, element_id))
        if frac > 0.002:
            return frac
        time.sleep(0.1)
    return 0.0


def open_page(driver, page: Path) -> list[str]:
    """Load ``page`` (animation paused); assert no console error and no request beyond the file itself.

    Returns the ids of the page's plots.
    """
    driver.get("about:blank")
    driver.get_log("performance")  # the browser's own start-up pages are not the report's
    driver.get(page.as_uri() + "#paused")  # still: software WebGL redraws slowly
    wait_for(driver, "return document.body.dataset.plots === 'drawn' && document.body.dataset.machine === 'drawn'")
    errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, f"console errors: {errors}"
    events = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
    urls = [m["params"]["request"]["url"] for m in events if m["method"] == "Network.requestWillBeSent"]
    outside = [u for u in urls if not u.startswith(("file:", "data:", "about:"))]
    assert not outside, f"network requests: {outside}"
    return driver.execute_script("return Array.from(document.querySelectorAll('div.plot')).map(d => d.id)")


def check_view(driver, sid: str, mode_index: int = 3) -> None:
    """The 3D view ``sid`` draws, stands still when paused, moves when playing, and its mode selector and
    scale slider change the picture."""
    from selenium.webdriver.support.ui import Select

    data = f"document.getElementById('{sid}').data[1].x.slice()"
    assert driver.execute_script(f"return document.getElementById('{sid}').querySelector('canvas') !== null")
    still = shot(driver, sid)
    assert ink(still) > 0.01, f"{sid}: nothing drawn"
    time.sleep(0.3)
    assert changed(still, shot(driver, sid)) < 0.002, f"{sid}: paused, yet the picture moves"
    play = driver.find_element("id", f"{sid}-play")
    assert play.text == "Play"
    x_rest = driver.execute_script(f"return {data}")
    play.click()  # the drawn frame moves (read from the plot's data: a screenshot of a playing WebGL view is slow)
    wait_for(driver, f"return window.vsoptScenes['{sid}'].state.frame >= 1")
    assert driver.execute_script(f"return {data}") != x_rest, f"{sid}: playing, yet the frame does not move"
    # pause again (a DOM click: a native click waits for the busy software renderer)
    driver.execute_script(f"document.getElementById('{sid}-play').click()")
    wait_for(driver, f"return !window.vsoptScenes['{sid}'].state.playing")
    time.sleep(0.3)
    still = shot(driver, sid)
    x0 = driver.execute_script(f"return {data}")
    Select(driver.find_element("id", f"{sid}-motion")).select_by_index(mode_index)
    assert redrawn(driver, sid, still) > 0.002, f"{sid}: choosing mode {mode_index} did not change the picture"
    assert f"mode {mode_index}" in driver.find_element("id", f"{sid}-facts").text
    assert driver.execute_script(f"return {data}") != x0
    before = shot(driver, sid)
    driver.execute_script(
        f"const s = document.getElementById('{sid}-scale'); s.value = 3.5;s.dispatchEvent(new Event('input'));"
    )
    assert redrawn(driver, sid, before) > 0.002, f"{sid}: moving the scale slider did not change the picture"


def check_page(page: Path, plots: set[str], views: list[str], extra=None) -> None:
    """Every check of a page in one browser session; ``extra(driver)`` adds the page's own."""
    driver, profile = browser()
    try:
        found = open_page(driver, page)
        assert plots <= set(found), f"missing plots: {plots - set(found)}"
        for pid in found:
            assert ink(shot(driver, pid)) > 0.01, f"{pid}: nothing drawn"
        for sid in views:
            check_view(driver, sid)
        if extra is not None:
            extra(driver)
        assert not [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def test_report_in_a_browser(baseline_result, model, tmp_path):
    """Loads offline with no console error and no network request; the 3D view and every plot draw; play/pause,
    the mode selector and the scale slider change the picture."""
    out = write_analysis(baseline_result, tmp_path / "run", figures=("html",), model=model)
    check_page(
        out / "report.html", {"frf", "free_time", "free_spectrum", "forced_time", "forced_spectrum"}, ["machine"]
    )


def test_optimization_report_in_a_browser(tmp_path):
    """The optimization's page: both machines side by side, design within bounds, convergence, the same checks."""
    from conftest import OPTIMIZE

    from vsopt.optimize.run import run_optimization
    from vsopt.report.optimization import write_optimization

    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        browser()  # skips, saying why, before the optimization is run for nothing
    out = write_optimization(run_optimization(load_config(OPTIMIZE)), tmp_path / "opt", figures=("html",))
    assert not list(out.glob("*.png"))
    check_page(
        out / "report.html", {"design", "convergence", "frequencies", "optimized_frf"}, ["baseline", "optimized"]
    )


def test_frf_legend_lists_only_drawn_lines(baseline_result):
    """At beta = 0 the drive moves no x, z or theta: those are named in the title, not listed in a legend."""
    from vsopt.report.figures import frequency_response_figure

    fig = frequency_response_figure(baseline_result)
    for ax in fig.axes:
        bottom, top = ax.get_ylim()
        for line in ax.get_legend().get_lines():
            label = line.get_label()
            drawn = [ln for ln in ax.get_lines() if ln.get_label() == label]
            assert drawn, f"legend entry {label!r} has no line"
            y = np.asarray(drawn[0].get_ydata(), dtype=float)
            assert np.any((y >= bottom) & (y <= top)), f"legend entry {label!r} is drawn outside the axes"
    labels = {t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()}
    assert {"y", "ψ"} <= labels and not {"x", "z", "θ"} & labels
    assert "no response in x, z, θ" in fig._suptitle.get_text()
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_sensitivity_report_in_a_browser(tmp_path):
    """The sensitivity page on the same templates: loads offline, the elasticity map draws, the table sorts."""
    from conftest import OPTIMIZE

    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        browser()  # skips, saying why
    out = tmp_path / "sens"
    assert main(["sensitivity", str(OPTIMIZE), "--samples", "64", "--out", str(out), "--quiet"]) == 0

    def sorts(driver):
        driver.find_elements("css selector", "table.sortable th")[2].click()
        column = driver.execute_script(
            "return Array.from(document.querySelectorAll('table.sortable tbody tr'))"
            ".map(r => parseFloat(r.cells[2].textContent))"
        )
        assert column == sorted(column, reverse=True), "clicking a heading sorts by that column"
        driver.find_elements("css selector", "table.sortable th")[2].click()
        column = driver.execute_script(
            "return Array.from(document.querySelectorAll('table.sortable tbody tr'))"
            ".map(r => parseFloat(r.cells[2].textContent))"
        )
        assert column == sorted(column), "clicking it again reverses the order"

    check_page(out / "report.html", {"elasticities"}, [], sorts)


def test_no_browser_skips_saying_why(monkeypatch):
    """Without Chromium the browser tests skip with the reason, never pass silently."""
    import test_html_report as me

    monkeypatch.setattr(me, "CHROMIUM", Path("/nonexistent/chromium"))
    with pytest.raises(pytest.skip.Exception, match="no browser to test the page in"):
        me.browser()


def test_running_envelope_closed_form():
    """A sinusoid of constant amplitude A: the largest |y| within one period lies in [A cos(w dt / 2), A]; an
    amplitude step shows within half a window of where it happens."""
    from vsopt.report.plots import running_envelope

    t = np.arange(0, 2, 1e-3)
    f = 5.0
    A = np.where(t < 1, 2.0, 0.5)
    y = A * np.sin(2 * np.pi * f * t)
    at = np.linspace(0.1, 1.9, 181)
    env = running_envelope(t, y, np.full(at.shape, 1 / f), at)
    far = np.abs(at - 1) > 0.5 / f + 1e-3
    expected = np.where(at < 1, 2.0, 0.5)[far]
    assert np.all(env[far] <= expected + 1e-12)
    assert np.all(env[far] >= expected * np.cos(np.pi * f * 1e-3) - 1e-12)


def test_transient_page_in_a_browser(tmp_path, model):
    """A run with a transient: its envelope plot draws beside the frequency response, offline, no console error."""
    from conftest import ROOT

    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        browser()  # skips, saying why
    r = run_analysis(load_config(ROOT / "configs" / "rundown.yaml"), model=model)
    out = write_analysis(r, tmp_path / "rundown", figures=("html",), model=model)
    check_page(out / "report.html", {"frf", "transient"}, [])


def test_side_by_side_views_share_colours_and_enlargement():
    from vsopt.report.optimization_html import share_view

    a = {"motions": [{"along": [1.0, 2.0], "scale": 30.0, "unit": 1e-3}]}
    b = {"motions": [{"along": [1.5, 3.0], "scale": 20.0, "unit": 2e-3}]}
    share_view(a, b)
    assert a["motions"][0]["crange"] == b["motions"][0]["crange"] == [1.0, 3.0]
    assert a["motions"][0]["scale"] == b["motions"][0]["scale"] == 20.0


def test_study_report_in_a_browser(tmp_path):
    """A beta sweep's page: the swept metrics draw, the cases table sorts; offline, no console error."""
    from test_study import study_file

    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        browser()  # skips, saying why
    path = study_file(tmp_path, "sweep", grid={"parameters.beta": ["0 deg", "20 deg", "40 deg"]})
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    page = out / "report.html"
    data = json.loads(
        page.read_text().split('<script type="application/json" id="sweep-data">')[1].split("</script>")[0]
    )
    assert data["data"][0]["x"] == [0.0, 20.0, 40.0], "beta shown in degrees, in order"

    def sorts(driver):
        heads = driver.find_elements("css selector", "table.sortable th")
        col = [h.text for h in heads].index("parameters.beta")
        heads[col].click()
        values = driver.execute_script(
            "return Array.from(document.querySelectorAll('table.sortable tbody tr'))"
            f".map(r => r.cells[{col}].textContent)"
        )
        assert [float(v) for v in values] == sorted((float(v) for v in values), reverse=True)

    check_page(page, {"sweep"}, [], sorts)


def test_plotly_and_jinja2_load_only_for_a_page():
    """The CLI, the reports and the static figures import neither plotly nor vsopt's page modules (which import
    jinja2) in a fresh interpreter. (jinja2 itself may arrive with dask, which the study executors import.)"""
    import subprocess
    import sys

    code = (
        "import sys, vsopt.cli, vsopt.report, vsopt.report.figures, vsopt.report.optimization; "
        "print(sorted(m for m in sys.modules if m == 'plotly' or m.startswith('plotly.') or m.endswith('_html') "
        "or m == 'vsopt.report.html'))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", f"imported at start: {out}"
