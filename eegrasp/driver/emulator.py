"""The emulated HERI II on a pseudo-terminal: 1 kHz tick, byte-level fault injection, JSONL log.

`Emulator` owns the pty and the clock and drives a `device.Device`; it runs in a thread (tests,
benchmarks) or as `eegrasp emulate` (protocol-hsp1.md §11, including its pty pitfalls).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import select
import signal
import sys
import threading
import time
import tty
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import IO

import numpy as np

from eegrasp.driver import frames as hsp
from eegrasp.driver.device import Device, DeviceConfig
from eegrasp.driver.frames import Mode, Msg
from eegrasp.errors import InputError


@dataclass
class EmulatorConfig:
    """Link behaviour and fault-injection knobs of the emulator (§11)."""

    device: DeviceConfig = field(default_factory=DeviceConfig)
    drop_rx: float = 0.0
    drop_tx: float = 0.0
    corrupt_rx: float = 0.0
    corrupt_tx: float = 0.0
    delay_ms: float = 0.0
    throughput_bps: int | None = None
    stall_after: float | None = None
    vanish_after: float | None = None
    silent: bool = False
    log_path: Path | None = None
    link: Path | None = None
    quiet: bool = True

    @classmethod
    def from_cli(
        cls,
        *,
        link: Path | None,
        log: Path | None,
        seed: int,
        contact: list[str],
        contact_plan: Path | None,
        initial: list[str],
        sensors: int,
        watchdog_ms: int,
        drop_rx: float,
        drop_tx: float,
        corrupt_rx: float,
        corrupt_tx: float,
        delay_ms: float,
        throughput: int | None,
        stall_after: float | None,
        reset_after: int | None,
        vanish_after: float | None,
        fault_at: tuple[float | None, str] | None,
        fault_persist: bool,
        proto: int,
        motors: int,
        model: str,
        silent: bool,
        quiet: bool,
    ) -> EmulatorConfig:
        """Build and check the configuration from `eegrasp emulate` options (InputError, exit 2)."""
        from eegrasp.driver.plan_input import contact_angles_from_file

        angles = contact_angles_from_file(str(contact_plan)) if contact_plan is not None else {}
        angles.update(_motor_angles(contact, "--contact"))
        _check_link_faults(drop_rx=drop_rx, drop_tx=drop_tx, corrupt_rx=corrupt_rx, corrupt_tx=corrupt_tx)
        _check_emulator_numbers(seed=seed, motors=motors, proto=proto, delay_ms=delay_ms, throughput=throughput,
                                stall_after=stall_after, vanish_after=vanish_after, reset_after=reset_after,
                                fault_s=None if fault_at is None else fault_at[0], model=model)
        if not 0 <= sensors <= 11:
            raise InputError.at("--sensors", str(sensors), "the HERI II has at most 11 sensors", "use 0-11")
        if not 50 <= watchdog_ms <= 2000:
            raise InputError.at("--watchdog-ms", str(watchdog_ms), "outside 50-2000 ms", "use e.g. 250")
        fault = _fault(fault_at)
        dev = DeviceConfig(
            seed=seed,
            proto=proto,
            motors=motors,
            model=model,
            n_sensors=sensors,
            watchdog_ms=watchdog_ms,
            contact=angles,
            initial=_motor_angles(initial, "--initial"),
            reset_after=reset_after,
            fault_at=fault,
            fault_persist=fault_persist,
        )
        return cls(
            device=dev,
            drop_rx=drop_rx,
            drop_tx=drop_tx,
            corrupt_rx=corrupt_rx,
            corrupt_tx=corrupt_tx,
            delay_ms=delay_ms,
            throughput_bps=throughput,
            stall_after=stall_after,
            vanish_after=vanish_after,
            silent=silent,
            log_path=log,
            link=link,
            quiet=quiet,
        )


def _check_link_faults(*, drop_rx: float, drop_tx: float, corrupt_rx: float, corrupt_tx: float) -> None:
    """The byte drop and corruption rates are probabilities."""
    for name, p in (
        ("--drop-rx", drop_rx),
        ("--drop-tx", drop_tx),
        ("--corrupt-rx", corrupt_rx),
        ("--corrupt-tx", corrupt_tx),
    ):
        if not 0.0 <= p <= 1.0:
            raise InputError.at(name, str(p), "not a probability", "give a value in [0, 1]")


def _fault(fault_at: tuple[float | None, str] | None) -> tuple[float, str] | None:
    """`--fault-at S CODE` as (seconds, known fault code), or None when not given."""
    if fault_at is None or fault_at[0] is None:
        return None
    code = str(fault_at[1]).upper()
    if code not in FAULT_CODES:
        raise InputError.at("--fault-at", code, "unknown fault", "use one of " + ", ".join(FAULT_CODES))
    return (float(fault_at[0]), code)


MAX_EMULATED_MOTORS = 16  # a STATE frame of more motors would not fit HSP/1's 512-byte payload


def _check_emulator_numbers(*, seed: int, motors: int, proto: int, delay_ms: float, throughput: int | None,
                            stall_after: float | None, vanish_after: float | None, reset_after: int | None,
                            fault_s: float | None, model: str) -> None:
    """Every numeric `eegrasp emulate` option inside its domain (one line, exit 2) before the pty opens."""
    import math

    if not 0 <= seed < 2**63:
        raise InputError.at("--seed", str(seed), "seed out of range", "use an integer from 0 to 2**63 - 1")
    if not 1 <= motors <= MAX_EMULATED_MOTORS:
        raise InputError.at("--motors", str(motors), f"outside 1-{MAX_EMULATED_MOTORS}", "use e.g. 4 (HERI II)")
    if not 0 <= proto <= 255:
        raise InputError.at("--proto", str(proto), "not a protocol byte", "use 0-255 (HSP/1 is 1)")
    if not (math.isfinite(delay_ms) and 0 <= delay_ms <= 10_000):
        raise InputError.at("--delay-ms", str(delay_ms), "outside 0-10000 ms", "give a finite delay")
    if throughput is not None and not 100 <= throughput <= 100_000_000:
        raise InputError.at("--throughput", str(throughput), "outside 100-100000000 bit/s", "give a line rate")
    for name, v in (("--stall-after", stall_after), ("--vanish-after", vanish_after), ("--fault-at", fault_s)):
        if v is not None and not (math.isfinite(v) and 0 <= v <= 86_400):
            raise InputError.at(name, str(v), "not a time from 0 to 86400 s", "give seconds")
    if reset_after is not None and not 1 <= reset_after <= 10**9:
        raise InputError.at("--reset-after", str(reset_after), "not a frame count from 1", "give e.g. 50")
    if not (0 < len(model) <= 32 and model.isascii() and model.isprintable()):
        raise InputError.at("--model", repr(model)[:40], "not 1-32 printable ASCII characters", "use e.g. HERI-II-SIM")


def _describe(rec: dict) -> str:
    """One human line for a device log record."""
    ev = rec["ev"]
    if ev == "mode":
        return f"mode {rec['old']} -> {rec['new']}"
    if ev == "event":
        return f"EVENT {rec['code']} (detail {rec['detail']})"
    return ev + " " + " ".join(f"{k}={v}" for k, v in rec.items() if k not in ("ev", "tick_ms"))


FAULT_CODES = ("OVERCURRENT", "TRACKING", "OVERTEMP", "ENCODER", "UNDERVOLTAGE", "ESTOP")


def _motor_angles(values: list[str], option: str) -> dict[int, float]:
    """Parse repeated i:ANGLE options."""
    out: dict[int, float] = {}
    for v in values:
        i, sep, a = v.partition(":")
        try:
            idx, ang = int(i), float(a)
        except ValueError:
            idx, ang = -1, float("nan")
        if not sep or not 0 <= idx < 4 or not math.isfinite(ang):
            raise InputError.at(
                option, v, "expected MOTOR_INDEX:ANGLE_RAD with index 0-3", f"write e.g. {option} 0:0.45"
            )
        out[idx] = ang
    return out


def run_emulator(cfg: EmulatorConfig) -> None:
    """`eegrasp emulate`: serve on a pty in this thread until SIGTERM/SIGINT (or --vanish-after)."""
    emu = Emulator(cfg)
    try:
        port = emu.open()
    except FileExistsError:
        raise InputError.at(cfg.log_path, None, "the log already exists", "give another --log path") from None
    sys.stdout.write(f"PORT {port}\n")
    sys.stdout.flush()
    emu._human(f"HERI II emulator ({cfg.device.model}) on {port}; stop with Ctrl-C")

    def _term(signum: int, frame: FrameType | None) -> None:
        emu._stop.set()

    signal.signal(signal.SIGTERM, _term)
    signal.signal(signal.SIGINT, _term)
    emu.serve()


class Emulator:
    """A HERI II emulated behind a pty master; `port` is the slave path a host opens."""

    def __init__(self, cfg: EmulatorConfig) -> None:
        self.cfg = cfg
        self.rng = np.random.default_rng(cfg.device.seed)
        self.noise = np.random.default_rng([cfg.device.seed, 1])
        self.device = Device(cfg.device, self.rng)
        self.decoder = hsp.Decoder()
        self.master = -1
        self.slave = -1
        self.port = ""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._out: deque[tuple[float, bytes]] = deque()
        self._pending = bytearray()
        self._credit = 0.0
        self._log: IO[str] | None = None
        self._t0 = time.monotonic()
        self._first_host: float | None = None
        self.stalled = False
        self.vanished = False

    # ---------------------------------------------------------------------------- lifecycle
    def open(self) -> str:
        """Create the pty (raw, slave kept open), the optional symlink and the log; return the port."""
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        self.port = os.ttyname(self.slave)
        if self.cfg.link is not None:
            link = Path(self.cfg.link)
            if link.is_symlink():
                link.unlink()
            link.symlink_to(self.port)
        if self.cfg.log_path is not None:
            self._log = open(self.cfg.log_path, "x", encoding="utf-8", buffering=1)
        self._t0 = time.monotonic()
        self._write_log(
            {
                "ev": "start",
                "port": self.port,
                "boot_id": self.device.boot_id,
                "seed": self.cfg.device.seed,
                "model": self.cfg.device.model,
            }
        )
        return self.port

    def start(self) -> str:
        """Open and serve from a daemon thread (in-process use)."""
        port = self.open()
        self._thread = threading.Thread(target=self.serve, name="hsp1-emulator", daemon=True)
        self._thread.start()
        return port

    def stop(self) -> None:
        """Stop serving, write the final record and close everything."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)

    def serve(self) -> None:
        """The main loop: read host bytes, tick the model at 1 kHz, write device frames."""
        try:
            self._loop()
        finally:
            self._close()

    def _close(self) -> None:
        """Final log record, then close the pty and the log."""
        self._write_log(
            {
                "ev": "exit",
                "vanished": self.vanished,
                "stalled": self.stalled,
                "rx_good": self.decoder.good,
                "rx_bad": self.decoder.bad,
                "valid_frames": self.device.valid_frames,
                "boots": self.device.boots,
                **self.device.snapshot(),
            }
        )
        for fd in (self.master, self.slave):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self.master = self.slave = -1
        if self.cfg.link is not None:
            with contextlib.suppress(OSError):
                Path(self.cfg.link).unlink()
        if self._log is not None:
            self._log.close()
            self._log = None

    # --------------------------------------------------------------------------------- loop
    def _loop(self) -> None:
        """Serve until stopped (or vanished)."""
        model_ms = 0
        while not self._stop.is_set():
            now = time.monotonic()
            since = None if self._first_host is None else now - self._first_host
            if self.cfg.vanish_after is not None and since is not None and since >= self.cfg.vanish_after:
                self.vanished = True
                self._write_log({"ev": "vanish"})
                self._human("vanishing (closing the port)")
                return
            if (
                self.cfg.stall_after is not None
                and since is not None
                and since >= self.cfg.stall_after
                and not self.stalled
            ):
                self.stalled = True
                self._write_log({"ev": "stall"})
                self._human("stalled (no more reading or writing)")
            target = int((now - self._t0) * 1000)
            if target - model_ms > 100:  # the process was descheduled: do not replay a long backlog
                model_ms = target - 100
            while model_ms < target:
                self.device.tick()
                model_ms += 1
            self._flush_device(now)
            if not self.stalled:
                self._write_out(now)
            timeout = max(0.0, self._t0 + (model_ms + 1) / 1000 - time.monotonic())
            if self.stalled:
                time.sleep(timeout)
                continue
            try:
                r, _, _ = select.select([self.master], [], [], timeout)
            except (OSError, ValueError):
                return
            if r:
                self._read()

    def _read(self) -> None:
        """Read available host bytes, inject rx faults, decode and hand frames to the device."""
        try:
            data = os.read(self.master, 4096)
        except BlockingIOError:
            return
        except OSError:
            time.sleep(0.001)  # EIO when no host holds the port: keep serving
            return
        if not data:
            return
        data = self._mangle(data, self.cfg.drop_rx, self.cfg.corrupt_rx)
        bad0 = self.decoder.bad
        frames = self.decoder.feed(data)
        for _ in range(self.decoder.bad - bad0):
            self.device.bad_frame()
        for fr in frames:
            if self._first_host is None:
                self._first_host = time.monotonic()
            self.device.handle(fr)
            self._flush_device(time.monotonic())

    def _mangle(self, data: bytes, p_drop: float, p_flip: float) -> bytes:
        """Drop bytes and flip one bit per byte with the configured probabilities (seeded)."""
        if not p_drop and not p_flip:
            return data
        arr = np.frombuffer(data, dtype=np.uint8).copy()
        if p_flip:
            hit = self.noise.random(arr.size) < p_flip
            bits = self.noise.integers(0, 8, arr.size).astype(np.uint8)
            arr[hit] ^= np.uint8(1) << bits[hit]
        if p_drop:
            arr = arr[self.noise.random(arr.size) >= p_drop]
        return arr.tobytes()

    def _flush_device(self, now: float) -> None:
        """Encode the device's queued frames (device seq) and schedule them; drain its log."""
        dev = self.device
        for msg, payload in dev.outbox:
            seq = dev.seq
            dev.seq = (dev.seq + 1) & 0xFFFF
            wire = hsp.encode_frame(msg, seq, payload)
            self._write_log(self._tx_record(msg, seq, payload))
            if self.cfg.silent:
                continue
            self._out.append((now + self.cfg.delay_ms / 1000.0, wire))
        dev.outbox.clear()
        for rec in dev.log:
            self._write_log(rec)
            if rec["ev"] in ("mode", "event", "fault", "reset", "nak"):
                self._human(_describe(rec))
        dev.log.clear()

    def _write_out(self, now: float) -> None:
        """Write due frames to the master, paced by --throughput, with tx fault injection."""
        while self._out and self._out[0][0] <= now:
            self._pending += self._mangle(self._out.popleft()[1], self.cfg.drop_tx, self.cfg.corrupt_tx)
        if len(self._pending) > 65536:  # nobody reads: a real UART would lose these bytes
            del self._pending[: len(self._pending) - 65536]
        if not self._pending:
            self._credit = 0.0
            return
        n = len(self._pending)
        if self.cfg.throughput_bps:
            self._credit = min(self._credit + 0.001 * self.cfg.throughput_bps / 10.0, 4096.0)
            n = min(n, int(self._credit))
            if n <= 0:
                return
        try:
            written = os.write(self.master, bytes(self._pending[:n]))
        except (BlockingIOError, OSError):
            return
        del self._pending[:written]
        if self.cfg.throughput_bps:
            self._credit -= written

    # ---------------------------------------------------------------------------------- logs
    def _tx_record(self, msg: int, seq: int, payload: bytes) -> dict:
        """The log record of one device frame."""
        rec: dict = {"ev": "tx", "msg": hsp.msg_name(msg), "seq": seq}
        if msg == Msg.STATE:
            st = hsp.DeviceState.unpack(payload)
            rec.update(
                mode=Mode(st.mode).name,
                ack_seq=st.ack_seq,
                faults=st.faults,
                pos_urad=list(st.pos),
                ref_urad=list(st.ref),
            )
        return rec

    def _write_log(self, rec: dict) -> None:
        """Append one JSONL record (ts = monotonic s since start)."""
        if self._log is not None:
            self._log.write(json.dumps({"ts": round(time.monotonic() - self._t0, 6), **rec}) + "\n")

    def _human(self, text: str) -> None:
        """One human-readable line on stderr (unless quiet)."""
        if not self.cfg.quiet:
            sys.stderr.write(f"eegrasp emulate: {text}\n")
            sys.stderr.flush()
