#!/usr/bin/env bash
# The Python package's test job (called by .ci/run): a virtual environment
# with maturin, numpy, scipy, dask (with dask.distributed, for the cluster
# test) and pytest from PyPI, the `rail` binary
# (the tests compare with its output; the one `cargo test` built, else a
# fresh build in the same test profile), `pip install` of the package from
# this folder (maturin builds the extension in the `ci` profile of
# python/Cargo.toml: test-profile optimisation, minutes less on CI than
# `release`; RAIL_PY_PROFILE=release for the users' build), then pytest.
#
#   python/run_tests.sh             reuse python/.venv if it exists
#   RAIL_PY_FRESH=1 python/run_tests.sh   start from a new virtual environment
#
# Exits non-zero when a build step or a test fails, and when pytest
# collects no test at all (its exit code 5): an empty run is a failure.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
venv="${RAIL_PY_VENV:-$here/.venv}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
start=$SECONDS

if [ "${RAIL_PY_FRESH:-0}" = 1 ]; then
    rm -rf "$venv"
fi
if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.7,<2" "numpy>=1.21" pytest scipy "dask[distributed]"

# The binary `cargo test --workspace` builds (target/debug/rail, test
# profile): the same command, so a no-op after .ci/run's test step. (`cargo
# build --profile test` would rebuild rail-core: without the dev-dependencies
# the features, and so the hashes, differ.)
cargo test --workspace --no-run --quiet --manifest-path "$root/Cargo.toml"
# --no-build-isolation: the build backend (maturin) is already in the venv.
PATH="$venv/bin:$PATH" MATURIN_PEP517_ARGS="--profile ${RAIL_PY_PROFILE:-ci}" \
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --no-build-isolation --force-reinstall --no-deps "$here"
echo "python/run_tests.sh: built in $((SECONDS - start)) s" >&2

export RAIL_BIN="$CARGO_TARGET_DIR/debug/rail"
set +e
(cd "$here/tests" && "$venv/bin/python" -m pytest -q -p no:cacheprovider .)
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "python/run_tests.sh: pytest collected no test (exit 5): failing" >&2
    exit 1
fi
echo "python/run_tests.sh: pytest exit $rc after $((SECONDS - start)) s" >&2
exit "$rc"
