"""Sweeps from Python: Ctrl-C keeps the checkpoint, the resumed table is byte-identical to the
CLI's uninterrupted sweep of the same configuration."""

import os
import signal
import threading
import time

import pytest

import railmodal

# 13 angles x 12 loads = 156 cases on one thread: under a second on a quiet machine, long
# enough to interrupt after the first few.
ANGLES = "-3:0.5:3"
LOADS = [10e3, 20e3, 30e3, 45e3, 60e3, 80e3, 100e3, 125e3, 150e3, 185e3, 220e3, 260e3]


def config():
    c = railmodal.default_sweep_config()
    c["geometry"]["flat_length_m"] = 0.06
    c["sweep"] = {"angles_deg": ANGLES, "loads_n": LOADS}
    return c


def _interrupt_once_checkpointed(checkpoint, finished, records):
    """Send SIGINT to this process once the checkpoint has grown by a few case records (about
    130 bytes each) beyond the size it was first seen with, its header (unless the sweep has
    finished already)."""
    deadline = time.monotonic() + 60
    first_seen = None
    while time.monotonic() < deadline and not finished.is_set():
        size = checkpoint.stat().st_size if checkpoint.exists() else None
        if first_seen is None:
            first_seen = size
        elif size is not None and size >= first_seen + 100 * records:
            os.kill(os.getpid(), signal.SIGINT)
            return
        time.sleep(0.001)


def test_interrupting_a_sweep_keeps_its_checkpoint_and_resuming_matches_the_cli(
        tmp_path, run_tool):
    out = tmp_path / "py.rmct"
    checkpoint = tmp_path / "py.rmct.partial"
    finished = threading.Event()
    watcher = threading.Thread(target=_interrupt_once_checkpointed,
                               args=(checkpoint, finished, 3), daemon=True)
    # Python's own Ctrl-C handler, even where the test runner was started with SIGINT ignored
    # (a shell's background job, nohup): there Python leaves SIGINT ignored.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    watcher.start()
    try:
        with pytest.raises(KeyboardInterrupt, match="resume=True") as info:
            try:
                railmodal.sweep(config(), out=out, threads=1, progress=False)
            finally:
                finished.set()
    finally:
        signal.signal(signal.SIGINT, previous)
    watcher.join()
    assert "kept in" in str(info.value)
    assert checkpoint.exists() and not out.exists()

    # Without resume the checkpoint is refused, naming the way out.
    with pytest.raises(ValueError, match="resume"):
        railmodal.sweep(config(), out=out, threads=1, progress=False)

    table = railmodal.sweep(config(), out=out, resume=True, threads=2, progress=False)
    assert table.sweep_summary["resumed"] > 0
    assert sum(table.sweep_summary.values()) == 13 * len(LOADS)
    assert not checkpoint.exists()

    # The CLI, uninterrupted, from the same configuration as a TOML file.
    toml = tmp_path / "sweep.toml"
    toml.write_text(railmodal.sweep_config_toml(config()))
    cli = tmp_path / "cli.rmct"
    run_tool("contact-precompute", "sweep", "--config", toml, "--out", cli, "--quiet")
    assert out.read_bytes() == cli.read_bytes()
    assert railmodal.read_table(cli).header == table.header


def test_sweep_flags_override_the_configuration(tmp_path):
    table = railmodal.sweep(config(), out=tmp_path / "t.rmct", angles_deg="-1:1:1",
                            loads_n=[20e3, 80e3], progress=False)
    assert table.shape == (3, 2)
    assert table.sweep_summary == {"solved": 6, "resumed": 0}
    assert table.path == str(tmp_path / "t.rmct")


def test_a_sweep_releases_the_gil(tmp_path):
    """Another Python thread keeps running while the sweep computes."""
    ticks = []
    running = threading.Event()
    stop = threading.Event()

    def count():
        running.set()
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    counter = threading.Thread(target=count, daemon=True)
    counter.start()
    running.wait()
    start = time.monotonic()
    try:
        railmodal.sweep(config(), out=tmp_path / "gil.rmct", angles_deg="-3:1:3",
                        loads_n=[20e3, 60e3, 120e3], threads=1, progress=False)
    finally:
        end = time.monotonic()
        stop.set()
        counter.join()
    during = [t for t in ticks if start < t < end]
    assert end - start > 0.05, "the sweep is long enough to tell"
    # With the GIL held the counter would not tick at all during the call.
    assert len(during) > 10, f"{len(during)} ticks in {end - start:.3f} s"
