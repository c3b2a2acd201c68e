"""How big and how slow to write a run's MCAP file is (SimulationResult.to_mcap).

    .venv/bin/python bench/mcap_write.py [config/scenarios/circular.yaml] [--controller adaptive-nn]

Simulates the scenario once, then writes its MCAP file --repeat times into a temporary
directory and prints the periods, the messages (from the file's statistics), the size
and the median time of to_mcap() alone. Wall time: hold the CPU lock
(flock /tmp/backstep-cpu.lock ...) on a quiet machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import backstep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default="config/scenarios/circular.yaml")
    ap.add_argument("--controller", default="adaptive-nn")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from mcap.reader import make_reader

    r = backstep.simulate(args.scenario, args.controller)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "run.mcap")
        times = []
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            r.to_mcap(path)
            times.append(time.perf_counter() - t0)
        with open(path, "rb") as f:
            messages = make_reader(f).get_summary().statistics.message_count
        size = os.path.getsize(path)
    print(f"{args.scenario} ({args.controller}): {r.config.duration:g} s, {r.log.rows} periods, {messages} messages, "
          f"{size / 1e6:.2f} MB, to_mcap() {statistics.median(times):.2f} s (median of {len(times)})")


if __name__ == "__main__":
    main()
