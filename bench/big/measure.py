"""What the big-input benchmarks share: a command's time and peak RSS."""
import os
import subprocess
import sys
import time


def run(cmd):
    """Runs cmd; returns (seconds, peak RSS in MiB: the process's, or its largest descendant's,
    as os.wait4 reports it). Exits with the command's stderr when it fails."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    err = p.stderr.read().decode()
    if status != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), err))
    return dt, ru.ru_maxrss / 1024.0
