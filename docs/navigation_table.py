"""Print the "Measured behaviour" table of docs/navigation.md: python docs/navigation_table.py.

warg-2006 (rigid6) in a steady right turn with a 3 m/s wind from the west, default sensors with a
GPS dropout from 20 to 30 s, EKF at 50 ms started without wind knowledge.
"""

from __future__ import annotations

import numpy as np

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.simulation.simulate import Simulator
from mpc_parafoil.world.navigation import ExtendedKalmanFilter, NavConfig
from mpc_parafoil.world.sensors import AHRSConfig, BaroConfig, GPSConfig, SensorSuite


def main() -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    wind = np.array([0.0, 3.0, 0.0])
    tp = trim(model, 0.0, 0.3)
    x = tp.x + np.r_[0.0, 0.0, 400.0, np.zeros(9)]
    plant = Simulator(model, dt=0.01)
    suite = SensorSuite.from_configs(GPSConfig(dropouts=((20.0, 30.0),)), AHRSConfig(),
                                     BaroConfig(), seed=4)
    ekf = ExtendedKalmanFilter(model, x, NavConfig())
    inbox: list = []
    rows = []
    for k in range(1, 4001):
        x = plant.step(x, tp.u, wind)
        t = k * 0.01
        inbox += suite.sample(t, x)
        if k % 5 == 0:
            est = ekf.step(t, tp.u, inbox)
            inbox = []
            rows.append((t, *(est.wind[:2] - wind[:2]), np.linalg.norm(est.x[:2] - x[:2]),
                         est.std[0]))
    table = np.array(rows)
    print("| t (s) | wind error north, east (m/s) | horizontal position error (m) | "
          "sigma north (m) |")
    print("|---|---|---|---|")
    for t_show in (1.0, 5.0, 19.95, 29.95, 35.0):
        r = table[np.argmin(np.abs(table[:, 0] - t_show))]
        print(f"| {r[0]:g} | {r[1]:.2f}, {r[2]:.2f} | {r[3]:.2f} | {r[4]:.2f} |")


if __name__ == "__main__":
    main()
