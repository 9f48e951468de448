"""Memory checks made before a large allocation, so that a job that cannot fit is refused with
its numbers instead of being killed by the operating system part-way."""

from __future__ import annotations

import os

from coham.errors import InputError


def available_memory_bytes() -> int | None:
    """Memory the system can give this process now (Linux ``MemAvailable``), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


#: Bytes one sample costs through a cueing run: the input, every output column (float64) and
#: the copies pandas and the writers make on the way. Measured: ~200 B (2 M samples to Parquet,
#: 0.5 M to CSV, peak resident memory); twice that, for margin.
BYTES_PER_SAMPLE = 512


def check_memory(samples: float, what: str, bytes_per_sample: int = BYTES_PER_SAMPLE) -> None:
    """Refuse, before allocating, a job of ``samples`` samples that would need more than half
    the memory available now (the number is in the message), instead of being killed by the
    operating system part-way."""
    need = float(samples) * bytes_per_sample
    avail = available_memory_bytes()
    if avail is not None and need > avail / 2:
        raise InputError(
            f"{what}: {samples:,.0f} samples would need about {need / 2**30:,.1f} GiB, more than "
            f"half of the {avail / 2**30:,.1f} GiB available; use a shorter run or a lower rate"
        )
