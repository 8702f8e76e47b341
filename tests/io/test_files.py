import json
import math

import numpy as np

from creature_puppet.io.files import plain_json, write_text_atomic


def test_plain_json_makes_numpy_and_non_finite_values_strict_json():
    value = {
        1: np.float32(0.5),
        "arr": np.array([[1, 2], [3, 4]], dtype=np.int64),
        "nan": float("nan"),
        "inf_in_array": np.array([1.0, np.inf]),
        "flag": np.bool_(True),
        "nested": ({"x": np.int16(7)}, [math.nan]),
    }
    out = plain_json(value)
    assert out == {
        "1": 0.5,
        "arr": [[1, 2], [3, 4]],
        "nan": None,
        "inf_in_array": [1.0, None],
        "flag": True,
        "nested": [{"x": 7}, [None]],
    }
    assert type(out["nested"][0]["x"]) is int and type(out["flag"]) is bool
    assert list(out) == ["1", "arr", "nan", "inf_in_array", "flag", "nested"]  # order kept
    json.dumps(out, allow_nan=False)  # strict JSON: raises on NaN or numpy values


def test_plain_json_returns_plain_values_unchanged(tmp_path):
    value = {"a": [1, 2.5, "s", None, True]}
    assert plain_json(value) == value
    path = tmp_path / "out" / "v.json"
    write_text_atomic(path, json.dumps(plain_json(value)))
    assert json.loads(path.read_text(encoding="utf-8")) == value
