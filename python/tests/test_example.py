"""The notebook-style example of docs/python.md runs and draws boxes (keeps the docs true)."""

import os
import pathlib
import subprocess
import sys

from conftest import BIN_DIR, SOURCE_DIR


def test_tour_runs_and_draws_a_frame_with_boxes(tmp_path):
    env = dict(os.environ, FUNGRAPH_BIN_DIR=str(BIN_DIR), TOUR_FRAMES="20", TOUR_SIZE="320x240",
               MPLBACKEND="Agg")
    tour = pathlib.Path(SOURCE_DIR) / "python" / "examples" / "tour.py"
    done = subprocess.run([sys.executable, str(tour), str(tmp_path)], env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "Task 1: ap" in done.stdout and "grounding:" in done.stdout
    png = tmp_path / "frame_boxes.png"
    assert png.stat().st_size > 10000
    drawn = int(done.stdout.rsplit("(", 1)[1].split()[0])
    assert drawn > 0
