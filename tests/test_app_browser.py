"""The web app in a real browser: headless Chromium (Debian's ``chromium`` and
``chromium-driver``) driven by Selenium, against the app served on a free local port.

Skipped, with the reason, when Selenium, Chromium or its driver is missing; ``.ci/run``
installs them, so on CI these run. Each page's screenshot goes to ``docs/images/app-*.png``
(the pictures of docs/app.md) when ``CVTLAB_SCREENSHOTS=docs/images``, else to a temporary
folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
from pathlib import Path

import pytest

pytest.importorskip("dash")
selenium = pytest.importorskip("selenium", reason="selenium is not installed (dev extra)")

from selenium import webdriver  # noqa: E402
from selenium.common.exceptions import TimeoutException, WebDriverException  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support import expected_conditions as seen  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

import cvtlab  # noqa: E402
from cvtlab.examples import example_logs  # noqa: E402

#: where the page screenshots go: ``CVTLAB_SCREENSHOTS=docs/images`` remakes the pictures of
#: docs/app.md; by default a temporary folder, so that a test run leaves the checkout as it was
IMAGES = Path(os.environ.get("CVTLAB_SCREENSHOTS") or tempfile.mkdtemp(prefix="cvtlab-app-"))
LOG = example_logs() / "8-6-24-tune1-2.log"
WAIT_S = 30


def _executable(variable: str, *names: str) -> str | None:
    given = os.environ.get(variable)
    if given:
        return given if Path(given).is_file() else None
    return next((found for found in map(shutil.which, names) if found), None)


CHROMIUM = _executable("CVTLAB_CHROMIUM", "chromium", "chromium-browser")
DRIVER = _executable("CVTLAB_CHROMEDRIVER", "chromedriver")

MISSING = (f"headless Chromium not found (chromium: {CHROMIUM or 'missing'}, chromedriver: "
           f"{DRIVER or 'missing'}); install Debian's chromium and chromium-driver, as .ci/run "
           "does (scripts/ci_chromium.sh)")
if (CHROMIUM is None or DRIVER is None) and os.environ.get("CVTLAB_REQUIRE_BROWSER"):
    raise RuntimeError(f"CVTLAB_REQUIRE_BROWSER is set but {MISSING}")
pytestmark = pytest.mark.skipif(CHROMIUM is None or DRIVER is None, reason=MISSING)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app on a free port of 127.0.0.1, in a thread; its base URL."""
    from werkzeug.serving import make_server

    from cvtlab.app import create_app

    db = tmp_path_factory.mktemp("logbook") / "book.db"
    app = create_app(cvtlab.example("baja-gx9-ch440"), label="baja-gx9-ch440", db=db)
    httpd = make_server("127.0.0.1", 0, app.server, threaded=True)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_port}"
    httpd.shutdown()
    thread.join(10)


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu",
                     "--disable-dev-shm-usage", "--window-size=1400,1000",
                     "--force-device-scale-factor=1"):
        options.add_argument(argument)
    try:
        driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    except WebDriverException as exc:
        if os.environ.get("CVTLAB_REQUIRE_BROWSER"):
            raise
        pytest.skip(f"Chromium would not start here: {exc.msg}")
    driver.set_page_load_timeout(WAIT_S)
    yield driver
    driver.quit()


def wait(browser, condition, timeout=WAIT_S):
    return WebDriverWait(browser, timeout).until(condition)


def visible(browser, selector):
    return wait(browser, seen.visibility_of_element_located((By.CSS_SELECTOR, selector)))


def open_page(browser, server, path):
    """Go to ``path`` as a tuner does: the menu link, once the app is loaded (a reload would
    start the app's browser-side state again)."""
    if not browser.current_url.startswith(server):
        browser.get(server + "/")
    name = path.strip("/") or "setup"
    visible(browser, f"#nav-{name}").click()
    wait(browser, lambda b: b.current_url == server + path)


def screenshot(browser, name):
    """The whole page as ``app-NAME.png`` in :data:`IMAGES`."""
    IMAGES.mkdir(parents=True, exist_ok=True)
    height = browser.execute_script(
        "return Math.max(document.body.scrollHeight, document.documentElement.scrollHeight)")
    # the window's height includes the browser's own frame: leave room for it
    browser.set_window_size(1400, min(max(int(height) + 150, 800), 2800))
    browser.save_screenshot(str(IMAGES / f"app-{name}.png"))
    browser.set_window_size(1400, 1000)


def plot_lines(browser, graph_id) -> int:
    """How many line traces the plotly graph ``graph_id`` has drawn (SVG paths)."""
    return len(browser.find_elements(By.CSS_SELECTOR, f"#{graph_id} .scatterlayer .trace"))


def upload(browser, upload_id, path):
    field = browser.find_element(By.CSS_SELECTOR, f"#{upload_id} input[type=file]")
    field.send_keys(str(path))


def test_setup_page_shows_every_field_and_an_error_beside_a_bad_one(browser, server):
    open_page(browser, server, "/")
    mass = visible(browser, "input[id*='primary.flyweight_mass']")
    assert mass.get_attribute("value") == "134 g"
    screenshot(browser, "setup")
    mass.send_keys(Keys.CONTROL, "a")  # clear() does not reach React's state
    mass.send_keys("134 lbf")
    browser.find_element(By.ID, "apply-fields").click()
    error = visible(browser, ".field-error")
    assert "expected mass" in error.text
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", error)
    browser.save_screenshot(str(IMAGES / "app-setup-error.png"))
    assert "nothing was changed" in visible(browser, "#setup-message .message.error").text


def test_shift_curve_renders_and_the_helix_slider_moves_the_held_rpm(browser, server):
    open_page(browser, server, "/curve")
    visible(browser, "#curve-graph .main-svg")
    wait(browser, lambda b: plot_lines(b, "curve-graph") >= 5)
    before = visible(browser, "#held-rpm").text
    assert before.endswith(" rpm")
    screenshot(browser, "curve")
    thumb = browser.find_element(By.CSS_SELECTOR, "#slider-helix_angle [role=slider]")
    thumb.click()
    thumb.send_keys(Keys.HOME)  # the shallowest helix of the slider: the shift holds higher
    wait(browser, lambda b: b.find_element(By.ID, "held-rpm").text != before)
    after = browser.find_element(By.ID, "held-rpm").text
    assert float(after.split()[0]) > float(before.split()[0])
    assert "secondary.helix_angle=24 deg" in browser.find_element(By.ID, "curve-message").text


def test_a_launch_runs_with_progress_and_plays_back(browser, server):
    open_page(browser, server, "/runs")
    visible(browser, "#run-start").click()
    visible(browser, "#run-summary")
    assert "done" in browser.find_element(By.ID, "run-status").text
    wait(browser, lambda b: plot_lines(b, "run-graph") >= 8)
    play = browser.find_elements(By.CSS_SELECTOR, "#run-graph .updatemenu-button")
    assert play, "the playback has a play button"
    assert browser.find_elements(By.CSS_SELECTOR, "#pulley-graph .slider-container")
    screenshot(browser, "runs")


def test_a_log_upload_draws_its_overlay_and_a_bad_one_says_why(browser, server, tmp_path):
    open_page(browser, server, "/logs")
    visible(browser, "#log-upload")
    upload(browser, "log-upload", LOG)
    table = visible(browser, "#log-metrics-table")
    assert LOG.name in table.text and "held shift" in table.text
    wait(browser, lambda b: plot_lines(b, "log-overlay-graph") == 5)  # curve, 2 x (line, bins)
    screenshot(browser, "logs")
    bad = tmp_path / "bad.log"
    bad.write_text("this is not a logger file\n1,2,3\n", encoding="utf-8")
    upload(browser, "log-upload", bad)
    error = visible(browser, "#log-message .message.error")
    assert "bad.log" in error.text and "no log was added" in error.text
    assert LOG.name in browser.find_element(By.ID, "log-metrics-table").text  # still there


def test_compare_shows_the_deltas(browser, server):
    open_page(browser, server, "/compare")
    visible(browser, "#compare-run").click()
    deltas = visible(browser, "#compare-deltas")
    assert "held shift speed" in deltas.text
    assert "secondary.helix_angle" in browser.find_element(By.ID, "compare-fields").text
    wait(browser, lambda b: plot_lines(b, "compare-curves") >= 5)
    screenshot(browser, "compare")


def test_the_logbook_page_adds_and_lists_an_entry(browser, server):
    open_page(browser, server, "/logbook")
    visible(browser, "#logbook-location .message")
    visible(browser, "#logbook-note").send_keys("from the browser test")
    browser.find_element(By.ID, "logbook-when").send_keys("2024-08-06")
    browser.find_element(By.ID, "logbook-add").click()
    added = visible(browser, "#logbook-message .message.ok").text
    assert "added entry 1" in added and "2 run(s)" in added  # the log and the launch
    try:
        wait(browser, lambda b: "from the browser test" in b.find_element(
            By.ID, "logbook-entries").text)
    except TimeoutException:
        pytest.fail("the new entry is not listed")
    screenshot(browser, "logbook")


def test_the_tune_page_runs_a_sensitivity_table(browser, server):
    from cvtlab.app.pages import tune

    if not tune.available():
        pytest.skip("cvtlab.api has no tune and sensitivity: the app has no tune page")
    open_page(browser, server, "/tune")
    visible(browser, "#tune-sensitivity").click()
    table = visible(browser, "#tune-table")
    assert "primary.flyweight_mass" in table.text and "per g on each arm" in table.text
    wait(browser, lambda b: b.execute_script(
        "return document.documentElement.scrollHeight") > 800)  # the table laid out
    screenshot(browser, "tune")
