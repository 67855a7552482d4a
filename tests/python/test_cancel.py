"""Ctrl-C during a long plan stops it promptly and raises KeyboardInterrupt."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import example

# A child that plans the tumbling example on a lattice about 20 times larger
# (minutes of work) and reports how it ends.
CHILD = textwrap.dedent(
    """
    import signal, sys, time
    import graspless

    # A child of a non-interactive shell may inherit SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    d = graspless.Scene.from_toml(sys.argv[1]).to_dict()
    d["fingers"]["spacing"] = 0.1
    d["state"][0]["theta"]["step"] = -1.0
    scene = graspless.Scene.from_dict(d)
    print("planning", flush=True)
    try:
        # The reference solver, to make the plan long enough to interrupt.
        graspless.plan(scene, solver="clarabel")
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(0)
    print("finished", flush=True)
    sys.exit(1)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
def test_sigint_stops_a_long_plan():
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(example("tumbling"))],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "planning"
        time.sleep(1.0)  # well into node sampling
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
        elapsed = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, err
    assert out.strip() == "interrupted"
    assert elapsed < 2.0, f"took {elapsed:.2f} s to stop"
