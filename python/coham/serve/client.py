"""A small UDP client of ``coham serve``: send samples, receive commands."""

from __future__ import annotations

import socket

from coham.serve.wire import (
    CONTROL_RELEASE,
    CONTROL_START_STATE,
    CONTROL_STOP,
    OUTPUT_LEN,
    OutputPacket,
    pack_control,
    pack_input,
    unpack_output,
)


class Client:
    """Sends input samples to ``server`` and receives output packets on ``listen``.

    Parameters
    ----------
    server : (host, port)
        Where the server listens (its ``--listen``).
    listen : (host, port)
        Where this client receives (the server's ``--send``); port 0 picks a free one.
    """

    def __init__(self, server: tuple[str, int], listen: tuple[str, int] = ("127.0.0.1", 0)) -> None:
        self.server = server
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(listen)
        self.seq = 0

    @property
    def address(self) -> tuple[str, int]:
        """Where this client receives."""
        return self.sock.getsockname()

    def send(
        self, t_s: float, nz_g: float, stick_pitch_lbf: float, seq: int | None = None, stop: bool = False
    ) -> int:
        """Send one sample (the next ``seq`` unless given; ``stop`` sets its soft-stop flag);
        returns its ``seq``."""
        if seq is None:
            self.seq += 1
            seq = self.seq
        self.sock.sendto(pack_input(seq, t_s, nz_g, stick_pitch_lbf, 1 if stop else 0), self.server)
        return seq

    def stop(self) -> None:
        """Ask for a soft stop (a control packet; latched until :meth:`release`)."""
        self.sock.sendto(pack_control(CONTROL_STOP), self.server)

    def release(self) -> None:
        """Release a soft stop asked for by :meth:`stop` (or SIGUSR1)."""
        self.sock.sendto(pack_control(CONTROL_RELEASE), self.server)

    def start_state(self, omega_centrifuge_rad_s: float, theta_cabin_rad: float) -> None:
        """Report the drive's state before the first sample: the server starts from it."""
        self.sock.sendto(
            pack_control(CONTROL_START_STATE, omega_centrifuge_rad_s, theta_cabin_rad), self.server
        )

    def send_raw(self, data: bytes) -> None:
        """Send any bytes (for tests of the server's checks)."""
        self.sock.sendto(data, self.server)

    def receive(self, timeout_s: float = 1.0) -> OutputPacket | None:
        """The next output packet, or None after ``timeout_s``."""
        self.sock.settimeout(timeout_s)
        try:
            data, _ = self.sock.recvfrom(OUTPUT_LEN + 64)
        except TimeoutError:
            return None
        return unpack_output(data)

    def step(
        self, t_s: float, nz_g: float, stick_pitch_lbf: float, timeout_s: float = 1.0, stop: bool = False
    ) -> OutputPacket:
        """Lockstep: send one sample and wait for its command."""
        seq = self.send(t_s, nz_g, stick_pitch_lbf, stop=stop)
        while True:
            out = self.receive(timeout_s)
            if out is None:
                raise TimeoutError(f"no answer to sample {seq} within {timeout_s} s")
            if out.in_seq == seq:
                return out

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
