"""Benchmark `eegrasp send` against `eegrasp emulate`: achieved SETPOINT rate, interval jitter, host CPU.

Runs the emulator as a subprocess (its own CPU) and the send session in this process, streaming a 3 s
timed trajectory at each rate; figures come from the run logs' timestamps (host send times, device
receive times) and from time.process_time / resource.getrusage.

    PYTHONPATH=. python benchmarks/bench_send.py [--rates 100 500] [--seconds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eegrasp.driver.session import SendOptions, Session  # noqa: E402


def make_plan(folder: Path, seconds: float) -> Path:
    """The fixture plan with a `trajectory`: a slow ramp to motors.final over `seconds`."""
    doc = json.loads((REPO / "tests" / "data" / "plan_heri_ok.json").read_text())
    final = np.array(doc["motors"]["final"])
    t = np.linspace(0.0, seconds, 31)
    q = np.outer(t / seconds, final)
    doc["trajectory"] = {"t": t.tolist(), "q": q.tolist()}
    path = folder / "plan_bench.json"
    path.write_text(json.dumps(doc))
    return path


def pct(x: np.ndarray, p: float) -> float:
    """Percentile in ms."""
    return float(np.percentile(x, p) * 1000)


def run(rate: int, plan: Path, folder: Path) -> dict:
    """One send at `rate` Hz against a fresh emulator subprocess."""
    emu_log = folder / f"emu_{rate}.jsonl"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    emu = subprocess.Popen(
        [sys.executable, "-m", "eegrasp", "emulate", "--quiet", "--log", str(emu_log)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    port = emu.stdout.readline().split()[1]
    log = folder / f"send_{rate}.jsonl"
    opts = SendOptions(port=port, plan=str(plan), rate=rate, log=log, quiet=True, approach_vel=1.0)
    c0, w0 = time.process_time(), time.monotonic()
    ru0 = resource.getrusage(resource.RUSAGE_SELF)
    Session(opts).run()
    c1, w1 = time.process_time(), time.monotonic()
    ru1 = resource.getrusage(resource.RUSAGE_SELF)
    ch0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    emu.send_signal(signal.SIGTERM)
    emu.wait()
    child = resource.getrusage(resource.RUSAGE_CHILDREN)
    emu_cpu = (child.ru_utime + child.ru_stime) - (ch0.ru_utime + ch0.ru_stime)
    recs = [json.loads(x) for x in log.read_text().splitlines()]
    sp = [r for r in recs if r["ev"] == "tx" and r["msg"] == "SETPOINT"]
    ts = np.array([r["ts"] for r in sp])
    k = np.array([r["plan_t_ms"] for r in sp]) / 1000.0
    iv = np.diff(ts)
    lateness = (ts - ts[0]) - k  # against the absolute schedule t0 + k/R
    dev = [json.loads(x) for x in emu_log.read_text().splitlines()]
    rx = np.array([r["ts"] for r in dev if r["ev"] == "rx" and r["msg"] == "SETPOINT"])
    riv = np.diff(rx)
    end = recs[-1]
    return {
        "rate_hz": rate,
        "setpoints": len(sp),
        "achieved_hz": (len(sp) - 1) / (ts[-1] - ts[0]),
        "interval_p50_ms": pct(iv, 50),
        "interval_p99_ms": pct(iv, 99),
        "jitter_p50_ms": pct(np.abs(iv - 1 / rate), 50),
        "jitter_p99_ms": pct(np.abs(iv - 1 / rate), 99),
        "late_p99_ms": pct(lateness - lateness.min(), 99),
        "device_interval_p50_ms": pct(riv, 50),
        "device_interval_p99_ms": pct(riv, 99),
        "skips": end["counters"]["skips"],
        "host_cpu_pct": 100 * (c1 - c0) / (w1 - w0),
        "host_cpu_s": c1 - c0,
        "host_ctx_switches": (ru1.ru_nvcsw - ru0.ru_nvcsw) + (ru1.ru_nivcsw - ru0.ru_nivcsw),
        "emulator_cpu_pct": 100 * emu_cpu / (w1 - w0),
        "wall_s": w1 - w0,
    }


def main() -> None:
    """Run the benchmark and print one table plus JSON."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--rates", type=int, nargs="+", default=[100, 500])
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args()
    import scipy.interpolate  # noqa: F401  one-time import cost kept out of the per-rate CPU figures

    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        plan = make_plan(folder, a.seconds)
        rows = [run(r, plan, folder) for r in a.rates]
    print(
        f"{'rate':>5} {'sent':>5} {'achieved':>9} {'ivl p50':>8} {'ivl p99':>8} {'jit p50':>8} "
        f"{'jit p99':>8} {'dev p99':>8} {'skips':>5} {'host CPU':>8} {'emu CPU':>8}"
    )
    for r in rows:
        print(
            f"{r['rate_hz']:>5} {r['setpoints']:>5} {r['achieved_hz']:>8.1f}  {r['interval_p50_ms']:>7.3f} "
            f"{r['interval_p99_ms']:>8.3f} {r['jitter_p50_ms']:>8.3f} {r['jitter_p99_ms']:>8.3f} "
            f"{r['device_interval_p99_ms']:>8.3f} {r['skips']:>5} {r['host_cpu_pct']:>7.1f}% "
            f"{r['emulator_cpu_pct']:>7.1f}%"
        )
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
