"""Plant FMU + controller FMU stepped by fmpy in a few lines: the plain-Python system.

    python docs/systems/cosimulate.py esaa_plant.fmu esaa_controller.fmu [endpoint]

Each step: the plant's y goes to the controller, the controller steps (its command answers that
y), the command goes to the plant, the plant steps. That is Gauss-Seidel order, controller
first, and gives esaa's own lockstep exactly (docs/controller-fmu.md, "Timing"). With
order="jacobi" both step on the values of the step before, as libcosim and ECOS do.
"""

import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def load(path, name):
    """An instantiated FMU and its value references by name."""
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=name,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def run(plant_path, controller_path, steps=None, controller_strings=None, plant_starts=None,
        order="gauss-seidel"):
    """Steps the system; returns the rows (t, y, y_true, u[1..n]) of every step: the plant's
    outputs at t and the force it was given over [t, t + dt)."""
    plant, pv = load(plant_path, "plant")
    controller, cv = load(controller_path, "controller")
    n = sum(1 for name in cv if name.startswith("u["))
    md = read_model_description(controller_path)
    dt = float(md.defaultExperiment.stepSize)
    steps = steps or round(float(md.defaultExperiment.stopTime) / dt)
    try:
        for fmu in (plant, controller):
            fmu.setupExperiment(startTime=0.0)
        for name, value in (controller_strings or {}).items():
            controller.setString([cv[name]], [value])
        for name, value in (plant_starts or {}).items():
            if isinstance(value, bool):
                plant.setBoolean([pv[name]], [value])
            else:
                plant.setReal([pv[name]], [value])
        for fmu in (plant, controller):
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()  # the controller plans here
        inputs = [pv[f"u[{i}]"] for i in range(1, n + 1)]
        commands = [cv[f"u[{i}]"] for i in range(1, n + 1)]
        rows = []
        for k in range(steps):
            t = k * dt
            y, y_true = plant.getReal([pv["y"], pv["y_true"]])
            controller.setReal([cv["y"]], [y])
            if order == "jacobi":
                u = controller.getReal(commands)  # the command of the step before
                controller.doStep(t, dt)
            else:
                controller.doStep(t, dt)
                u = controller.getReal(commands)  # the command answering this y
            plant.setReal(inputs, u)
            plant.doStep(t, dt)
            rows.append([t, y, y_true, *u])
        for fmu in (plant, controller):
            fmu.terminate()
        return rows
    finally:
        for fmu in (plant, controller):
            fmu.freeInstance()


if __name__ == "__main__":
    strings = {"endpoint": sys.argv[3]} if len(sys.argv) > 3 else {}
    rows = run(sys.argv[1], sys.argv[2], controller_strings=strings)
    print("t,y,y_true," + ",".join(f"u[{i}]" for i in range(1, len(rows[0]) - 2)))
    for row in rows:
        print(",".join(repr(v) for v in row))
