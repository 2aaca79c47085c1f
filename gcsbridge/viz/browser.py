"""Load an HTML page in headless Chromium and report console errors and what was rendered (used by the tests
and by ``gcsbridge demo --check-html``).

A probe is injected into a temporary copy of the page (the page itself is not changed): at the start of
``<head>`` it records ``console.error`` calls, uncaught exceptions and unhandled promise rejections; at the
end of ``<body>`` it renders the first plotly figure to a PNG with ``Plotly.toImage`` and counts its
non-background pixels. Chromium runs with ``--headless --no-sandbox --disable-gpu`` (software WebGL), no
network, a fresh profile folder, and ``--dump-dom``; the probe's findings are read back from ``data-*``
attributes of the dumped DOM.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")

_HEAD_PROBE = """<script>
(function() {
  var errs = [];
  function keep(kind, msg) { errs.push(kind + ': ' + String(msg).slice(0, 300));
    try { document.documentElement.setAttribute('data-probe-errors', JSON.stringify(errs)); } catch (e) {} }
  var orig = console.error;
  console.error = function() { keep('console.error', Array.prototype.join.call(arguments, ' '));
    return orig.apply(console, arguments); };
  window.addEventListener('error', function(ev) {
    keep('error', ev.message || (ev.target && (ev.target.src || ev.target.href))
         || 'resource error'); }, true);
  window.addEventListener('unhandledrejection', function(ev) { keep('unhandledrejection', ev.reason); });
  document.documentElement.setAttribute('data-probe-errors', '[]');
})();
</script>"""

_BODY_PROBE = """<script>
(function() {
  function done(info) { document.documentElement.setAttribute('data-probe-render', JSON.stringify(info)); }
  var gd = document.querySelector('.plotly-graph-div');
  if (!gd || !window.Plotly) { done({ok: false, why: 'no plotly figure'}); return; }
  Plotly.toImage(gd, {format: 'png', width: 320, height: 320}).then(function(url) {
    var img = new Image();
    img.onload = function() {
      var c = document.createElement('canvas'); c.width = img.width; c.height = img.height;
      var ctx = c.getContext('2d', {willReadFrequently: true}); ctx.drawImage(img, 0, 0);
      var d = ctx.getImageData(0, 0, c.width, c.height).data, n = 0;
      for (var i = 0; i < d.length; i += 4) { if (d[i] < 235 || d[i + 1] < 235 || d[i + 2] < 235) n++; }
      done({ok: true, nonwhite_pixels: n, pixels: c.width * c.height, traces: gd.data.length});
    };
    img.src = url;
  }).catch(function(e) { done({ok: false, why: String(e)}); });
})();
</script>"""


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable, or None."""
    env = os.environ.get("GCSBRIDGE_CHROMIUM")
    if env:
        return env
    for name in CHROMIUM_NAMES:
        p = shutil.which(name)
        if p:
            return p
    return None


def _attr(dom: str, name: str):
    m = re.search(rf'{name}="([^"]*)"', dom)
    return json.loads(html.unescape(m.group(1))) if m else None


def load_in_chromium(path: str | os.PathLike, *, timeout: float = 90.0, budget_ms: int = 15000,
                     chromium: str | None = None) -> dict:
    """Open ``path`` in headless Chromium: ``{"errors", "render", "summary", "console", "returncode"}``.

    ``errors``: page errors recorded by the probe plus any ``Uncaught`` console line; ``render``: the PNG
    pixel count of the figure; ``summary``: the page's own ``data-gcsbridge`` summary (see :mod:`.animate`).
    Raises FileNotFoundError when no Chromium is installed.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise FileNotFoundError("no chromium executable found (apt-get install chromium)")
    text = Path(path).read_text(encoding="utf-8")
    head = text.find("<head>")
    text = (text[: head + 6] + _HEAD_PROBE + text[head + 6:]) if head >= 0 else _HEAD_PROBE + text
    end = text.rfind("</body>")
    text = (text[:end] + _BODY_PROBE + text[end:]) if end >= 0 else text + _BODY_PROBE
    with tempfile.TemporaryDirectory(prefix="gcsbridge-chromium-") as tmp:
        page = Path(tmp) / "page.html"
        page.write_text(text, encoding="utf-8")
        cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--no-first-run", "--disable-dev-shm-usage", f"--user-data-dir={Path(tmp) / 'profile'}",
               "--enable-logging=stderr", "--v=0", f"--virtual-time-budget={int(budget_ms)}", "--dump-dom",
               page.as_uri()]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    dom = proc.stdout
    console = [ln for ln in proc.stderr.splitlines() if ":CONSOLE" in ln]
    errors = list(_attr(dom, "data-probe-errors") or [])
    errors += [ln for ln in console if "Uncaught" in ln]
    if "data-probe-errors" not in dom:
        errors.append(f"the page did not load (chromium exit code {proc.returncode}): {proc.stderr[-500:]}")
    return {"errors": errors, "render": _attr(dom, "data-probe-render"),
            "summary": _attr(dom, "data-gcsbridge"), "console": console, "returncode": proc.returncode}
