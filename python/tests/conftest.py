"""Shared fixtures: the `rail` CLI binary, whose output is the reference
for the Python package's numbers (same library, two front ends)."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _find_binary():
    env = os.environ.get("RAIL_BIN")
    if env:
        return pathlib.Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "rail"
        if p.exists():
            return p
    pytest.exit("no rail binary: run `cargo build --bin rail` (or --release) or set RAIL_BIN", returncode=3)


RAIL = _find_binary()


def run_cli(*args, check=True):
    """Runs the CLI; returns the CompletedProcess (text mode)."""
    r = subprocess.run([str(RAIL), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"rail {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def cli_json(*args):
    """The JSON that `rail ARGS --json` prints."""
    return json.loads(run_cli(*args, "--json").stdout)


@pytest.fixture(scope="session")
def emu17():
    import rail

    return rail.Model.load("emu17")


SEP = "__"


def _transpose(node):
    """A JSON value with lists of objects turned into objects of lists, the
    rule of rail_core::export::tree (struct of arrays)."""
    if isinstance(node, dict):
        return {k: _transpose(v) for k, v in node.items()}
    if isinstance(node, list):
        items = [_transpose(x) for x in node]
        if any(isinstance(x, dict) for x in items):
            keys = []
            for x in items:
                for k in x or {}:
                    if k not in keys:
                        keys.append(k)
            return {k: _transpose([(x or {}).get(k) for x in items]) for k in keys}
        return items
    return node


def _leaves_to_array(node):
    """A nested list of numbers/strings/None as a padded numpy array (NaN
    or "" where missing), as the arrays of rail_core::export::tree."""
    def shape_of(x, depth, shape):
        if isinstance(x, list):
            if len(shape) == depth:
                shape.append(0)
            shape[depth] = max(shape[depth], len(x))
            for y in x:
                shape_of(y, depth + 1, shape)
        return shape

    shape = shape_of(node, 0, [])
    flat = []

    def leaves(x):
        if isinstance(x, list):
            for y in x:
                leaves(y)
        elif x is not None:
            flat.append(x)

    leaves(node)
    text = any(isinstance(v, str) for v in flat)
    out = np.full(shape, "" if text else np.nan, dtype=object if text else float)

    def fill(x, idx):
        if isinstance(x, list):
            for i, y in enumerate(x):
                fill(y, idx + (i,))
        elif x is not None and len(idx) == len(shape):
            out[idx] = float(x) if isinstance(x, (bool, int, float)) else x

    fill(node, ())
    return out


def flat_json(j, prefix=""):
    """`rail ... --json` flattened to {array name: numpy array or scalar}."""
    out = {}
    for k, v in _transpose(j).items():
        name = prefix + k
        if isinstance(v, dict):
            out.update(flat_json(v, name + SEP))
        elif isinstance(v, list):
            out[name] = _leaves_to_array(v)
        else:
            out[name] = np.nan if v is None else v
    return out


def flat_dict(d, prefix=""):
    """A package dict flattened to {array name: value}."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat_dict(v, prefix + k + SEP))
        else:
            out[prefix + k] = v
    return out


def assert_same(name, a, b):
    """Equal values (bit for bit; NaN equals NaN); a complex array equals
    its JSON form, pairs [re, im] in a last dimension of 2."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "c" and b.dtype.kind != "c":
        a = np.stack([a.real, a.imag], axis=-1)
    if b.dtype.kind == "c" and a.dtype.kind != "c":
        b = np.stack([b.real, b.imag], axis=-1)
    if a.dtype.kind in "OUS" or b.dtype.kind in "OUS":
        assert a.shape == b.shape and [str(x) for x in a.ravel()] == [str(x) for x in b.ravel()], name
        return
    np.testing.assert_array_equal(a.astype(float) if a.dtype == bool else a, b.astype(float) if b.dtype == bool else b, err_msg=name)


def assert_views_agree(j, py, npz=None):
    """The CLI's JSON, the package's dict and (when given) the .npz arrays
    of one result hold the same keys and the same values."""
    fj, fp = flat_json(j), flat_dict(py)
    assert sorted(fj) == sorted(fp), (sorted(set(fj) ^ set(fp)))
    for k in fj:
        assert_same(k, fp[k], fj[k])
    if npz is not None:
        z = np.load(npz)
        assert sorted(z.files) == sorted(fp), sorted(set(z.files) ^ set(fp))
        for k in z.files:
            v = z[k]
            assert_same(k, v.tolist() if v.dtype.kind == "U" and v.ndim else (str(v) if v.dtype.kind == "U" else v), fp[k])
