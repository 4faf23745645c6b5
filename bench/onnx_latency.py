"""Size of the exported actor and its onnxruntime latency per aircraft on one thread.

Usage: ``python bench/onnx_latency.py [--policy robust] [--sizes 1 20] [--repeats 2000]``

Exports ``--policy`` with :func:`torchrl_suas.models.export.export_actor` (checked against the torch
policy) into a temporary folder, then times ``InferenceSession.run`` with ``intra_op_num_threads=1``
(and one inter-op thread) on ``n`` aircraft rows of the shipped reference batch, for each ``n`` of
``--sizes``: the median over ``--repeats`` calls, divided by ``n``. Needs the ``[export]`` extra.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort

from torchrl_suas import pretrained
from torchrl_suas.models.export import INPUT_NAMES, OUTPUT_NAME, actor_parameters, export_actor
from torchrl_suas.pretrained import reference_rows


def latency(session: ort.InferenceSession, observation: np.ndarray, mask: np.ndarray, repeats: int) -> float:
    """Median seconds of one ``session.run`` on these rows."""
    feed = {INPUT_NAMES[0]: observation, INPUT_NAMES[1]: mask}
    for _ in range(50):  # warm-up
        session.run([OUTPUT_NAME], feed)
    times = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter()
        session.run([OUTPUT_NAME], feed)
        times[i] = time.perf_counter() - start
    return float(np.median(times))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="robust")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 20])
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args(argv)
    model = pretrained.load(args.policy)
    observation, mask = reference_rows()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{args.policy}.onnx"
        check = export_actor(model, path, "onnx", observation, mask)
        size = path.stat().st_size
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        print(f"onnxruntime {ort.__version__}; {args.policy}: {size:,} bytes ({size / 1024:.1f} KiB), "
              f"{actor_parameters(model):,} parameters; {check.summary('onnxruntime')}")
        for n in args.sizes:
            rows = np.resize(np.arange(observation.shape[0]), n)  # n real rows (repeated if n > the batch)
            obs, m = observation.numpy()[rows], mask.numpy()[rows]
            seconds = latency(session, obs, m, args.repeats)
            print(f"n={n}: {1e6 * seconds:.1f} us per call, {1e6 * seconds / n:.1f} us per aircraft")
    print(f"size_bytes={size}")


if __name__ == "__main__":
    main()
