# SPDX-License-Identifier: Apache-2.0
"""anc.Config: the keys, defaults and errors of the TOML files (io's parser)."""

import numpy as np
import pytest

import anc
from conftest import small_tables


def test_defaults_are_the_documented_ones():
    c = anc.Config.from_dict({"network": {"nodes": 3}, "paths": {"secondary": [1.0, 0.5]}})
    # docs/configuration.md: the defaults of [audio], [rates], [filter].
    assert (c.nodes, c.kernel, c.block_size, c.sample_rate) == (3, "f32", 64, None)
    assert (c.fast_taps, c.slow_taps, c.mu_fast, c.mu_slow) == (16, 8, 0.005, 0.005)
    assert (c.decimation, c.phase, c.post_shift, c.input_channels) == (2, 0, 2, 6)
    assert c.primary is None and c.secondary_model is None
    assert c.edges == [(0, 1), (0, 2), (1, 2)]  # the default ring
    np.testing.assert_array_equal(c.secondary, [[1.0, 0.5]])
    # Metropolis on a ring of 3: every weight 1/3, columns sum to one.
    np.testing.assert_allclose(c.combination, np.full((3, 3), 1 / 3), rtol=1e-15)


def test_dict_and_file_give_the_same_configuration(tmp_path):
    text = (
        "[audio]\nblock_size = 32\n[network]\nnodes = 5\ntopology = \"geometric\"\nradius = 0.6\nseed = 3\n"
        "[filter]\nkernel = \"f64\"\nmu_fast = 0.02\n[paths]\nsecondary = [[0.5, 0.25]]\n"
    )
    path = tmp_path / "c.toml"
    path.write_text(text)
    f = anc.Config.from_toml(str(path))
    d = anc.Config.from_dict({
        "audio": {"block_size": 32},
        "network": {"nodes": 5, "topology": "geometric", "radius": 0.6, "seed": 3},
        "filter": {"kernel": "f64", "mu_fast": 0.02},
        "paths": {"secondary": np.array([[0.5, 0.25]])},
    })
    for c in (f, d):
        assert (c.nodes, c.kernel, c.block_size, c.mu_fast, c.mu_slow) == (5, "f64", 32, 0.02, 0.005)
    assert f.edges == d.edges
    np.testing.assert_array_equal(f.combination, d.combination)
    assert f.to_dict() == d.to_dict()
    assert f.source == str(path) and d.source == "dict"


def test_round_trips_are_exact():
    taps = [0.1, 1 / 3, np.pi / 10, -2.0 ** -30]
    c = anc.Config.from_dict({"network": {"nodes": 2}, "filter": {"mu_fast": 1e-3 / 7},
                              "paths": {"secondary": taps}})
    np.testing.assert_array_equal(c.secondary[0], taps)  # no decimal rounding on the way
    again = anc.Config.from_toml_text(c.to_toml())
    assert again.to_dict() == c.to_dict()
    assert again.mu_fast == 1e-3 / 7
    assert anc.Config.from_dict(c.to_dict()).to_toml() == c.to_toml()


def test_none_leaves_the_default():
    c = anc.Config.from_dict({"audio": {"sample_rate": None}, "network": {"nodes": 1},
                              "paths": {"secondary": [1.0]}})
    assert c.sample_rate is None


# (tables, the key the message must name): each is rejected by the TOML parser
# with the same message for a dict and for a file.
BAD = [
    ({"filter": {"mu_fst": 0.1}}, "unknown key filter.mu_fst"),
    ({"filters": {}}, "unknown key filters"),
    ({"filter": {"mu_fast": -0.1}}, "filter.mu_fast"),
    ({"filter": {"fast_taps": 0}}, "filter.fast_taps must be >= 1"),
    ({"filter": {"fast_taps": 2.5}}, "filter.fast_taps must be an integer"),
    ({"filter": {"kernel": "f16"}}, "filter.kernel must be one of f32, f64, q15"),
    ({"rates": {"decimation": 2, "phase": 2}}, "rates.phase"),
    ({"network": {"nodes": 0}}, "network.nodes must be >= 1"),
    ({"network": {"topology": "explicit", "edges": [[0, 1]]}}, "network.edges"),
    ({"audio": {"block_size": 0}}, "audio.block_size must be >= 1"),
    ({"audio": 3}, "audio must be a table"),
]


def merged(extra):
    t = small_tables()
    for table, keys in extra.items():
        if isinstance(keys, dict) and isinstance(t.get(table), dict):
            t[table] = {**t[table], **keys}
        else:
            t[table] = keys
    return t


@pytest.mark.parametrize("extra,key", BAD, ids=[k for _, k in BAD])
def test_bad_values_raise_value_error_naming_the_key(tmp_path, extra, key):
    tables = merged(extra)
    with pytest.raises(ValueError) as from_dict:
        anc.Config.from_dict(tables, name="c.toml")
    assert key in str(from_dict.value)
    assert str(from_dict.value).startswith("c.toml: ")
    # The same message for the file written from the same tables.
    path = tmp_path / "c.toml"
    path.write_text(_to_toml(tables))
    with pytest.raises(ValueError) as from_file:
        anc.Config.from_toml(str(path))
    assert str(from_file.value).replace(str(path), "c.toml") == str(from_dict.value)


def _to_toml(tables):
    """A minimal TOML writer for the test's tables (tables of scalars and lists)."""
    lines = []
    for name, body in tables.items():
        if not isinstance(body, dict):
            lines.append(f"{name} = {_value(body)}")
    for name, body in tables.items():
        if isinstance(body, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {_value(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)


def test_missing_required_keys():
    with pytest.raises(ValueError, match="network.nodes is required"):
        anc.Config.from_dict({"paths": {"secondary": [1.0]}})
    with pytest.raises(ValueError, match="paths.secondary"):
        anc.Config.from_dict({"network": {"nodes": 2}})


def test_values_that_are_not_toml_raise_type_error():
    with pytest.raises(TypeError, match="filter.mu_fast"):
        anc.Config.from_dict(merged({"filter": {"mu_fast": object()}}))
    with pytest.raises(TypeError, match="keys must be strings"):
        anc.Config.from_dict({1: {}})


def test_missing_file():
    with pytest.raises(ValueError, match="nope.toml: cannot open"):
        anc.Config.from_toml("nope.toml")
