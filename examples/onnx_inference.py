"""Onboard inference of an exported actor with onnxruntime only (numpy + onnxruntime, no torch).

Export a policy first (needs ``pip install -e ".[export]"``)::

    torchrl-suas export policy=robust format=onnx out=robust.onnx

then::

    python examples/onnx_inference.py robust.onnx                      # a closed-loop encounter
    python examples/onnx_inference.py robust.onnx --observation examples/aircraft_observation.npz

The model maps ``observation`` float32 ``[n, 1+m, 6]`` and ``intruder_mask`` bool ``[n, 1+m]`` to
``logits`` float32 ``[n, 3]``, for ``n`` aircraft at once (here ``n = 1``: the ownship). One aircraft's
observation, in physical units (the normalisation is inside the model):

- row 0, the ownship: ``[x, y, psi, v, d_g, u_prev]``: position east and north (m), heading (rad,
  counter-clockwise from east: ``x += v cos psi dt``, ``y += v sin psi dt``), airspeed (m/s), distance
  to go along the route (m), the previous speed command (m/s);
- rows 1..m, the nearest intruders within the 500 m detection radius, nearest first:
  ``[x_j - x, y_j - y, psi_j, v_j, d_g_j, u_prev_j]`` (position relative to the ownship);
- ``intruder_mask``: True for the ownship row and for each real intruder row; padded rows are ignored.

The speed command is ``SPEED_COMMANDS[argmax(logits)]``: -2.57, 0 or +2.57 m/s, added to the
airspeed at each 1 s decision step (clipped to [7.5, 36] m/s). ``aircraft_observation.npz`` is one
aircraft with two intruders from the package's ``reference_batch.pt``.

Replace ``encounter_observation`` by your own source of ownship and intruder states (navigation
solution, ADS-B / Remote ID) and ``speed`` updates by the autopilot's speed target.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import onnxruntime as ort

SPEED_COMMANDS = np.array([-2.57, 0.0, 2.57])  # m/s, action indices 0, 1, 2
DETECTION_RADIUS = 500.0  # m
SPEED_MIN, SPEED_MAX = 7.5, 36.0  # m/s


def load_session(path: str) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1  # one core is plenty: a call takes well under a millisecond
    return ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])


def speed_command(session: ort.InferenceSession, observation: np.ndarray, intruder_mask: np.ndarray) -> float:
    """The speed command (m/s) for one aircraft: ``observation`` ``[1+m, 6]``, ``intruder_mask`` ``[1+m]``."""
    logits = session.run(["logits"], {"observation": observation[None].astype(np.float32),
                                      "intruder_mask": intruder_mask[None].astype(bool)})[0]
    return float(SPEED_COMMANDS[int(logits[0].argmax())])


def encounter_observation(own: dict, intruders: list[dict], rows: int) -> tuple[np.ndarray, np.ndarray]:
    """One aircraft's ``(observation [rows, 6], intruder_mask [rows])`` from states in physical units."""
    observation = np.zeros((rows, 6), dtype=np.float32)
    mask = np.zeros(rows, dtype=bool)
    observation[0] = [own["x"], own["y"], own["psi"], own["v"], own["d_g"], own["u_prev"]]
    mask[0] = True
    near = sorted((np.hypot(a["x"] - own["x"], a["y"] - own["y"]), i) for i, a in enumerate(intruders))
    for row, (dist, i) in enumerate([d for d in near if d[0] <= DETECTION_RADIUS][: rows - 1], start=1):
        a = intruders[i]
        observation[row] = [a["x"] - own["x"], a["y"] - own["y"], a["psi"], a["v"], a["d_g"], a["u_prev"]]
        mask[row] = True
    return observation, mask


def fly(state: dict, dt: float = 1.0) -> None:
    state["x"] += state["v"] * np.cos(state["psi"]) * dt
    state["y"] += state["v"] * np.sin(state["psi"]) * dt
    state["d_g"] = max(state["d_g"] - state["v"] * dt, 0.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="an ONNX file written by `torchrl-suas export format=onnx`")
    parser.add_argument("--observation", help=".npz with `observation` [1+m, 6] and `intruder_mask` [1+m]")
    parser.add_argument("--steps", type=int, default=140, help="seconds of the closed-loop encounter")
    args = parser.parse_args()
    session = load_session(args.model)
    rows = session.get_inputs()[0].shape[1]  # 1 + m

    if args.observation:
        data = np.load(args.observation)
        command = speed_command(session, data["observation"], data["intruder_mask"])
        print(f"speed command: {command:+.2f} m/s")
        return

    # A crossing encounter: the ownship flies east, an intruder flies north; on their initial speeds they
    # would meet at (2000, 0) m after 100 s. The ownship follows the policy's command, the intruder holds.
    own = {"x": 0.0, "y": 0.0, "psi": 0.0, "v": 20.0, "d_g": 4000.0, "u_prev": 0.0}
    intruder = {"x": 2000.0, "y": -2000.0, "psi": np.pi / 2, "v": 20.0, "d_g": 4000.0, "u_prev": 0.0}
    closest, latency = np.inf, []
    for t in range(args.steps):
        observation, mask = encounter_observation(own, [intruder], rows)  # read the aircraft's observation
        start = time.perf_counter()
        command = speed_command(session, observation, mask)
        latency.append(time.perf_counter() - start)
        separation = float(np.hypot(intruder["x"] - own["x"], intruder["y"] - own["y"]))
        closest = min(closest, separation)
        if mask[1:].any() or t % 20 == 0:
            print(f"t = {t:3d} s  separation {separation:6.0f} m  intruders in range {int(mask[1:].sum())}  "
                  f"airspeed {own['v']:5.2f} m/s  speed command: {command:+.2f} m/s")
        own["v"] = float(np.clip(own["v"] + command, SPEED_MIN, SPEED_MAX))
        own["u_prev"] = command
        fly(own)
        fly(intruder)
    print(f"closest approach {closest:.0f} m (NMAC below 100 m); "
          f"median inference {1e6 * float(np.median(latency)):.0f} us per call")


if __name__ == "__main__":
    main()
