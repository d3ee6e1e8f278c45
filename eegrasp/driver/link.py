"""Host side of the serial link: exclusive open, framed writes, a reader thread, counters.

`Link` knows bytes and frames, not the session: it numbers host frames (seq from 1 after opening),
logs every frame, and hands each good device frame to a callback from its reader thread
(protocol-hsp1.md §1, §2, §5).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import serial

from eegrasp.driver import frames as hsp
from eegrasp.driver.runlog import RunLog
from eegrasp.errors import LinkError, PortError


class VanishedError(LinkError):
    """The serial device disappeared (SerialException or EIO)."""


class Link:
    """One open HSP/1 port."""

    def __init__(self, port: str, baud: int, log: RunLog) -> None:
        self.port = port
        self.baud = baud
        self.log = log
        self.ser: serial.Serial | None = None
        self.seq = 0
        self.decoder = hsp.Decoder()
        self.frames_tx = 0
        self.frames_rx = 0
        self.lost: LinkError | None = None
        self._wlock = threading.Lock()
        self._stop = threading.Event()
        self._reader: threading.Thread | None = None
        self.on_frame: Callable[[hsp.Frame, float], None] = lambda fr, t: None
        self.sent_times: list[float] = []

    def open(self, wait_s: float = 0.0) -> None:
        """Open the port exclusively; with wait_s > 0 retry with backoff; PortError (exit 3) otherwise."""
        deadline = time.monotonic() + wait_s
        delay = 0.05
        while True:
            try:
                self.ser = serial.Serial(
                    self.port, self.baud, timeout=0.01, write_timeout=0.05, exclusive=True
                )
                break
            except (serial.SerialException, OSError, ValueError) as exc:
                if time.monotonic() + delay > deadline:
                    reason = str(exc).split(":")[-1].strip() if str(exc) else type(exc).__name__
                    raise PortError(
                        f"{self.port}: cannot open the serial port ({reason}) (fix: check the "
                        "path, that no other program holds it, and your permissions; "
                        "--wait-for-device S waits for it)"
                    ) from None
                time.sleep(delay)
                delay = min(delay * 2, 1.0)
        self.log.write("port", port=self.port, baud=self.baud)

    def start_reader(self, on_frame: Callable[[hsp.Frame, float], None]) -> None:
        """Flush the line (0x00, input reset) and start the reader thread."""
        self.on_frame = on_frame
        self.write_raw(b"\x00")
        assert self.ser is not None
        try:
            self.ser.reset_input_buffer()
        except (serial.SerialException, OSError) as exc:
            raise VanishedError(
                f"{self.port}: the device vanished ({exc}); its own watchdog holds the safe state"
            ) from None
        self._reader = threading.Thread(target=self._read_loop, name="hsp1-reader", daemon=True)
        self._reader.start()

    def next_seq(self) -> int:
        """The seq of a new host frame (1 after opening, wrapping)."""
        self.seq = (self.seq + 1) & 0xFFFF
        return self.seq

    def write_raw(self, wire: bytes) -> None:
        """Write bytes; LinkError on write timeout, VanishedError on EIO."""
        if self.lost is not None and isinstance(self.lost, VanishedError):
            raise self.lost
        assert self.ser is not None
        try:
            with self._wlock:
                self.ser.write(wire)
        except serial.SerialTimeoutException:
            raise LinkError(f"{self.port}: write timed out (the device stopped reading)") from None
        except (serial.SerialException, OSError) as exc:
            err = VanishedError(
                f"{self.port}: the device vanished ({exc}); its own watchdog holds the safe state"
            )
            self.lost = err
            raise err from None

    def send(self, msg: int, payload: bytes = b"", seq: int | None = None, **fields: Any) -> int:
        """Frame and write one message (new seq unless given), and log it as `tx`."""
        if seq is None:
            seq = self.next_seq()
        self.write_raw(hsp.encode_frame(msg, seq, payload))
        self.frames_tx += 1
        self.sent_times.append(time.monotonic())
        self.log.write("tx", msg=hsp.msg_name(msg), seq=seq, **fields)
        return seq

    def _read_loop(self) -> None:
        """Reader thread: decode frames and pass them on until closed or the device vanishes."""
        ser = self.ser
        assert ser is not None
        while not self._stop.is_set():
            try:
                data = ser.read(max(1, ser.in_waiting))
            except (serial.SerialException, OSError, TypeError) as exc:
                if not self._stop.is_set():
                    self.lost = VanishedError(
                        f"{self.port}: the device vanished ({exc}); its own watchdog holds the safe state"
                    )
                    self.log.write("warn", text=f"reader: {exc}")
                return
            if not data:
                continue
            now = time.monotonic()
            for fr in self.decoder.feed(data):
                self.frames_rx += 1
                try:
                    self.on_frame(fr, now)
                except Exception as exc:  # a malformed payload must not kill the reader
                    self.log.write("warn", text=f"undecodable {hsp.msg_name(fr.msg)} payload: {exc}")

    def close(self) -> None:
        """Stop the reader and close the port."""
        self._stop.set()
        if self._reader is not None:
            self._reader.join(timeout=1)
        if self.ser is not None:
            try:
                self.ser.close()
            except (serial.SerialException, OSError):
                pass
            self.ser = None
