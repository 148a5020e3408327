"""What every benchmark prints first: the CPU its figures belong to.

Figures differ by CPU more than by anything else here (the kernels vectorise over 512 bits
with AVX-512, 256 with AVX2), so no figure is printed without the CPU model, its vector
width, and the cores and load it ran with.
"""

from __future__ import annotations

import os
from pathlib import Path


def cpu_description() -> str:
    """``AMD EPYC; vectors 256 bits (avx2, no avx512f); 2 cores; load 0.4``, from /proc/cpuinfo."""
    model, flags = "unknown CPU", set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and model == "unknown CPU":
                model = line.split(":", 1)[1].strip()
            elif line.startswith("flags") and not flags:
                flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    if "avx512f" in flags:
        width = "512 bits (avx512f)"
    elif "avx2" in flags:
        width = "256 bits (avx2, no avx512f)"
    else:
        width = "128 bits (no avx2)" if flags else "unknown"
    load = f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "unknown"
    return f"{model}; vectors {width}; {os.cpu_count()} cores; load average {load} at the start"


def print_machine() -> None:
    print(f"machine: {cpu_description()}", flush=True)
