"""The machine line every mesh_bench result file records: CPU model, hardware threads, load."""
import os


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            return next((l.split(":", 1)[1].strip() for l in f if l.startswith("model name")), "?")
    except OSError:
        return "?"


def machine_line():
    """'Intel(R) Xeon(R) Processor, 2 hardware threads, load average 1.30'."""
    return f"{cpu_model()}, {os.cpu_count()} hardware threads, load average {os.getloadavg()[0]:.2f}"
