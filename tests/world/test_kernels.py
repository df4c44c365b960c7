"""The compiled loops (the ``fast`` extra, numba: trajectories, pair scoring) give every payoff
bit for bit as the numpy formulation does, alone and in batches, whatever the batch mixes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from test_decide_batch import games

from qgdm_service.world import prediction
from qgdm_service.world.frame import Frame
from qgdm_service.world.models.idm import traffic_accels
from qgdm_service.world.params import IdmParams
from qgdm_service.world.payoffs import payoff_array, payoff_arrays

pytest.importorskip("numba")


def _payoffs(items, compiled: bool, size: int | None) -> list[bytes]:
    """The payoff arrays of ``items`` (alone, or in batches of ``size``) with the compiled or
    the numpy formulation, as bytes."""
    prediction.load_compiled()
    kernels = prediction._compiled
    assert kernels, "numba is installed: the compiled loops load"
    prediction._compiled = kernels if compiled else False
    try:
        if size is None:
            return [payoff_array(game, params).tobytes() for game, params in items]
        out = []
        for start in range(0, len(items), size):
            out += [u.tobytes() for u in payoff_arrays(items[start : start + size])]
        return out
    finally:
        prediction._compiled = kernels


@pytest.mark.parametrize("size", [None, 7, 50])
def test_the_compiled_loops_score_as_numpy_does_bit_for_bit(size):
    items = games()
    assert len(items) > 1000
    numpy_payoffs = _payoffs(items, compiled=False, size=size)
    compiled_payoffs = _payoffs(items, compiled=True, size=size)
    pairs = zip(numpy_payoffs, compiled_payoffs, strict=True)
    differ = [i for i, (a, b) in enumerate(pairs) if a != b]
    assert not differ, f"{len(differ)} of {len(items)} payoff arrays differ, first {differ[:5]}"


def test_a_process_uses_the_compiled_loops_once_numba_is_there():
    prediction.load_compiled()
    assert prediction.load_compiled() == 0.0  # loaded once
    assert prediction._compiled is not False


def test_numba_is_loaded_by_deciding_only():
    """The CLI and the clients import without numba (half a second, 130 MB); a decision
    loads it."""
    script = (
        "import sys, pathlib\n"
        "import qgdm_service.cli, qgdm_service.service.client\n"
        "from qgdm_service.world.handler import handle\n"
        "before = 'numba' in sys.modules\n"
        "reply, ok = handle(pathlib.Path(sys.argv[1]).read_bytes())\n"
        "print(before, ok, 'numba' in sys.modules)\n"
    )
    example = Path(__file__).resolve().parents[2] / "examples" / "world" / "merge-2p.json"
    done = subprocess.run(
        [sys.executable, "-c", script, str(example)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "True"]


@settings(max_examples=300, deadline=None)
@given(
    vehicles=st.lists(
        st.tuples(
            st.sampled_from([-20.0, -0.0, 0.0, 3.5, 4.0, 4.05, 50.0]) | st.floats(-80.0, 80.0),
            st.sampled_from([0.0, 1.0, 2.0, -1.0]),
            st.sampled_from([0.0, 0.02, 0.1]) | st.floats(0.0, 40.0),
            st.sampled_from([4.0, 5.0, 12.0]),
        ),
        min_size=1,
        max_size=40,
    ),
    first=st.integers(0, 40),
    delta=st.sampled_from([4.0, 2.0, 3.3]),
    s0=st.sampled_from([0.0, 2.0]),
)
# A crawling follower 5 cm behind its leader, no standstill gap: the gap's floor decides.
@example(vehicles=[(0.0, 1.0, 0.13, 4.0), (4.05, 1.0, 0.13, 4.0)], first=0, delta=4.0, s0=0.0)
def test_the_compiled_traffic_brakes_as_the_reference_does(vehicles, first, delta, s0):
    """Close, touching and overlapping followers (the gap's floor), ties along the road (frame
    order decides, also in frames too long for a sort to be stable by chance), crawling and
    fast followers: bit for bit the IDM reference's."""
    prediction.load_compiled()
    frame = Frame.of(
        tuple(f"v{k}" for k in range(len(vehicles))),
        [(x, lane * 4.0, v, length, 2.0, lane) for x, lane, v, length in vehicles],
        4.0,
    )
    idm = IdmParams(s0=s0, delta=delta, v0=30.0)
    first = min(first, len(vehicles))
    want = traffic_accels(frame, first, idm)
    got = prediction._compiled_traffic(frame, first, idm)
    assert np.array(got).tobytes() == np.array(want).tobytes()
