"""Make the README's figure and replay screenshot (``make docs``); never drawn by hand.

Runs the paper's obstacle scenario, saves its x-z paths figure, exports the
replay page and photographs it in headless chromium.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from uvms_pin.plotting import plot_paths
from uvms_pin.scenario import load_scenario
from uvms_pin.viz import export_html
from uvms_pin.viz.browser import screenshot

IMAGES = Path(__file__).resolve().parent / "images"


def main():
    IMAGES.mkdir(exist_ok=True)
    scenario = load_scenario("paper_repulsive")
    result = scenario.run(progress=False)
    plot_paths(result, IMAGES / "paths_repulsive.png")
    with tempfile.TemporaryDirectory() as directory:
        # at 10x real time, 0.5 s into the replay: the vehicle skirting the keep-out zone
        page = export_html(result, Path(directory) / "replay.html", speed=10.0)
        screenshot(page, IMAGES / "replay_repulsive.png", at_ms=500, size=(900, 620))
    print(f"wrote {IMAGES / 'paths_repulsive.png'} and {IMAGES / 'replay_repulsive.png'}")


if __name__ == "__main__":
    main()
