"""Screenshots of replay pages in a real headless browser (Debian's chromium).

Used by the browser test and by ``make docs``. Chromium renders WebGL in
software (SwiftShader) with the flags below; the background-networking flags
keep it from reaching for the network, which this kind of machine refuses.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

__all__ = ["CHROMIUM_FLAGS", "find_chromium", "screenshot"]

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def find_chromium() -> str | None:
    """Path of a chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(page, png, at_ms: int = 2000, size=(900, 700), browser: str | None = None) -> Path:
    """Render ``page`` (an HTML file) and save a PNG after ``at_ms`` of (virtual) time.

    Each call uses a fresh, throw-away profile directory.

    Raises:
        FileNotFoundError: no chromium on this machine.
        RuntimeError: chromium failed or wrote no image.
    """
    browser = browser or find_chromium()
    if browser is None:
        raise FileNotFoundError("chromium is not installed (Debian: apt-get install chromium)")
    png = Path(png).resolve()
    with tempfile.TemporaryDirectory(prefix="uvms-chromium-") as profile:
        command = [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(at_ms)}",
            f"--screenshot={png}",
            Path(page).resolve().as_uri(),
        ]
        completed = subprocess.run(command, check=False, capture_output=True, text=True, timeout=180)
    if completed.returncode != 0 or not png.is_file():
        raise RuntimeError(f"chromium failed ({completed.returncode}): {completed.stderr[-2000:]}")
    return png
