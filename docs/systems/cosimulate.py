"""Plant FMU + controller FMU stepped by fmpy in a few lines: the plain-Python system.

    python docs/systems/cosimulate.py esaa_plant.fmu esaa_controller.fmu [endpoint]

Each step: the plant's y goes to the controller, the controller steps (its command answers that
y), the command goes to the plant, the plant steps. That is Gauss-Seidel order, controller
first, and gives esaa's own lockstep exactly (docs/controller-fmu.md, "Timing"). With
order="jacobi" both step on the values of the step before, as libcosim and ECOS do.

Either FMU may be FMI 2.0 or 3.0 (`esaa fmu --fmi 3`): in 3.0, u is one array variable.
esaa.slave (the esaa package, `pip install ./python[cosim]`) tells the versions apart.
"""

import sys

from esaa.slave import Slave


def run(plant_path, controller_path, steps=None, controller_strings=None, plant_starts=None,
        order="gauss-seidel"):
    """Steps the system; returns the rows (t, y, y_true, u[1..n]) of every step: the plant's
    outputs at t and the force it was given over [t, t + dt)."""
    fmus = []
    try:
        for path, name in ((plant_path, "plant"), (controller_path, "controller")):
            fmus.append(Slave(path, name))  # each freed below, whatever fails
        plant, controller = fmus
        dt = controller.dt
        steps = steps or round(controller.stop / dt)
        plant.initialize(starts=plant_starts)
        controller.initialize(starts=controller_strings)  # the controller plans here
        inputs, commands = plant.names("u"), controller.names("u")
        rows = []
        for k in range(steps):
            t = k * dt
            y, y_true = plant.get(["y", "y_true"])
            controller.set(["y"], [y])
            if order == "jacobi":
                u = controller.get(commands)  # the command of the step before
                controller.step(t, dt)
            else:
                controller.step(t, dt)
                u = controller.get(commands)  # the command answering this y
            plant.set(inputs, u)
            plant.step(t, dt)
            rows.append([t, y, y_true, *u])
        for fmu in fmus:
            fmu.terminate()
        return rows
    finally:
        for fmu in fmus:
            fmu.free()


if __name__ == "__main__":
    strings = {"endpoint": sys.argv[3]} if len(sys.argv) > 3 else {}
    rows = run(sys.argv[1], sys.argv[2], controller_strings=strings)
    print("t,y,y_true," + ",".join(f"u[{i}]" for i in range(1, len(rows[0]) - 2)))
    for row in rows:
        print(",".join(repr(v) for v in row))
