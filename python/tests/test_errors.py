"""Errors cross as fungraph.Error subclasses with the C++ message, kind, file and exit code."""

import json

import pytest

import fungraph


def test_missing_file_is_missing_input_error_with_exit_code_4(tmp_path):
    missing = tmp_path / "nowhere" / "graph.json"
    with pytest.raises(fungraph.MissingInputError) as info:
        fungraph.read_graph(missing)
    e = info.value
    assert isinstance(e, fungraph.Error) and isinstance(e, FileNotFoundError)
    assert e.kind == "missing_input" and e.exit_code == 4
    assert str(missing) in str(e) and str(missing) in e.file


def test_bad_content_is_bad_input_error_naming_file_and_value(tmp_path):
    path = tmp_path / "graph.json"
    path.write_text(json.dumps({"format": "not-a-graph", "version": 1}))
    with pytest.raises(fungraph.BadInputError) as info:
        fungraph.read_graph(path)
    e = info.value
    assert e.kind == "bad_input" and e.exit_code == 3
    assert e.file == str(path) and "not-a-graph" in str(e)


def test_usage_and_config_errors():
    with pytest.raises(fungraph.UsageError) as info:
        fungraph.score_segmentation([], task=3)
    assert info.value.exit_code == 2 and info.value.value == "3"
    with pytest.raises(fungraph.UsageError):
        fungraph.RuleGrounder(overrides=["query.no_such_key=1"])
    with pytest.raises(fungraph.ConfigError) as info:
        fungraph.RuleGrounder(config={"query": {"group_margin": -1}})
    assert info.value.exit_code == 6 and "group_margin" in str(info.value)


def test_numpy_inputs_are_checked():
    with pytest.raises(fungraph.BadInputError, match="vertex_indices"):
        fungraph.PredictionMask([0.5, 1.5], 0.9)
    with pytest.raises(fungraph.BadInputError, match="outside"):
        fungraph.PredictionMask([-1, 2], 0.9)
    with pytest.raises(fungraph.BadInputError, match="N x 3"):
        fungraph.PointCloud([[1.0, 2.0]])
    # The scorer's own checks come through with its message (unsorted indices).
    unit = fungraph.EvalUnit("u", [1001, 1001, 0], [fungraph.PredictionMask([1, 0], 0.5, 1)])
    with pytest.raises(fungraph.BadInputError):
        fungraph.score_segmentation([unit])
