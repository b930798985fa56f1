"""Fixtures of the Python binding tests: one small synthetic scene (fungraph-synth), its graph and
scores made by the C++ executables, so the bindings can be checked against the tools.

Environment (set by the ctest entry python_bindings in python/CMakeLists.txt):
  FUNGRAPH_BIN_DIR     build/bin with fungraph-synth, -build, -query, -eval
  FUNGRAPH_SOURCE_DIR  the repository (configs/)
  FUNGRAPH_SHARED_DIR  ../shared (data/ of third-party files); tests on it skip when absent
"""

import json
import os
import pathlib
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parent
SOURCE_DIR = pathlib.Path(os.environ.get("FUNGRAPH_SOURCE_DIR", HERE.parent.parent))
BIN_DIR = pathlib.Path(os.environ.get("FUNGRAPH_BIN_DIR", SOURCE_DIR / "build" / "bin"))
SHARED_DIR = pathlib.Path(os.environ.get("FUNGRAPH_SHARED_DIR", SOURCE_DIR.parent / "shared"))
VISIT = "900001"


def run_tool(name, *args):
    """Runs a fungraph executable; fails the test with its stderr when it fails."""
    exe = BIN_DIR / name
    if not exe.exists():
        pytest.fail(f"{exe} is missing: build the executables first (FUNGRAPH_BIN_DIR={BIN_DIR})")
    done = subprocess.run([str(exe), *map(str, args), "--log-level", "warn"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"{name} {' '.join(map(str, args))} exited {done.returncode}:\n{done.stderr}")
    return done.stdout


def shared_data(name):
    """Path of ../shared/data/<name>, or a skip naming what is missing."""
    path = SHARED_DIR / "data" / name
    if not path.exists():
        pytest.skip(f"{path} is absent (third-party data of ../shared/data; see its SOURCES.md)")
    return path


class Synthetic:
    """A kitchen scene, its oracle graph, answers and scores, all made by the C++ tools."""

    def __init__(self, root):
        self.root = root
        self.scenes = root / "scenes"
        self.visit_dir = self.scenes / VISIT
        self.graphs = root / "graphs"
        self.config = SOURCE_DIR / "configs" / "fungraph.json"
        run_tool("fungraph-synth", "--out", self.scenes, "--preset", "kitchen", "--seed", 7,
                 "--visit-id", VISIT, "--frames", 30, "--videos", 1, "--size", "320x240")
        run_tool("fungraph-build", "--scene", self.visit_dir, "--detector", "oracle",
                 "--config", self.config, "--out", self.graphs)
        self.graph_dir = self.graphs / VISIT
        self.descriptions = self.visit_dir / f"{VISIT}_descriptions.json"
        self.answers = root / "answers" / f"{VISIT}.json"
        run_tool("fungraph-query", "--graph", self.graph_dir / "graph.json",
                 "--descriptions", self.descriptions, "--out", self.answers)
        self.seg_json = root / "eval" / "seg.json"
        run_tool("fungraph-eval", "seg", "--scenes", self.scenes, "--graphs", self.graphs,
                 "--out", self.seg_json)
        self.submission = root / "submission"
        run_tool("fungraph-eval", "export", "--graphs", self.graphs, "--scenes", self.scenes,
                 "--grounding", self.answers, "--out", self.submission)
        self.queries_json = root / "eval" / "queries.json"
        run_tool("fungraph-eval", "queries", "--scenes", self.scenes, "--pred", self.submission,
                 "--out", self.queries_json)

    def load_json(self, path):
        with open(path) as f:
            return json.load(f)


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    return Synthetic(tmp_path_factory.mktemp("synthetic"))
