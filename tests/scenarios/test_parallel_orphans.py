"""Worker processes of scenarios.parallel end when their parent is killed (SIGKILL leaves no orphans)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

SCRIPT = textwrap.dedent('''
    import multiprocessing.resource_tracker as rt
    import os
    import sys
    import time
    from pathlib import Path

    from scenarios.parallel import parallel_imap, parallel_map

    OUT = Path(sys.argv[1])


    def hang(i):
        (OUT / f"worker-{i}.pid").write_text(str(os.getpid()))
        time.sleep(120)
        return i


    if __name__ == "__main__":
        mapper = parallel_map if sys.argv[2] == "map" else (lambda *a, **k: list(parallel_imap(*a, **k)))
        import threading

        def report_tracker():
            while not list(OUT.glob("worker-*.pid")):
                time.sleep(0.05)
            pid = getattr(rt._resource_tracker, "_pid", None)
            (OUT / "tracker.pid").write_text(str(pid or ""))

        threading.Thread(target=report_tracker, daemon=True).start()
        mapper(hang, [0, 1], workers=2)
''')


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")  # a zombie has ended; only its parent's reaping is left


def _wait_for(predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.1)
    return predicate()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("mapper", ["map", "imap"])
def test_workers_end_when_the_parent_is_killed(tmp_path, mapper):
    script = tmp_path / "pool.py"
    script.write_text(SCRIPT)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    parent = subprocess.Popen([sys.executable, str(script), str(tmp_path), mapper], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert _wait_for(lambda: len(list(tmp_path.glob("worker-*.pid"))) == 2 and (tmp_path / "tracker.pid").exists(),
                         60), parent.stderr.read1().decode() if parent.poll() is not None else "workers did not start"
        workers = [int(p.read_text()) for p in tmp_path.glob("worker-*.pid")]
        tracker_text = (tmp_path / "tracker.pid").read_text()
        assert all(_alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        assert _wait_for(lambda: not any(_alive(pid) for pid in workers), 5), \
            f"workers {[p for p in workers if _alive(p)]} outlived their parent"
        if tracker_text:
            tracker = int(tracker_text)
            assert _wait_for(lambda: not _alive(tracker), 5), f"resource tracker {tracker} outlived the pool"
    finally:
        if parent.poll() is None:
            parent.kill()
        for p in tmp_path.glob("worker-*.pid"):
            try:
                os.kill(int(p.read_text()), signal.SIGKILL)
            except ProcessLookupError:
                pass
