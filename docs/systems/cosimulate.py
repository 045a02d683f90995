"""Plant FMU + controller FMU stepped by fmpy in a few lines: the plain-Python system.

    python docs/systems/cosimulate.py esaa_plant.fmu esaa_controller.fmu [endpoint]

Each step: the plant's y goes to the controller, the controller steps (its command answers that
y), the command goes to the plant, the plant steps. That is Gauss-Seidel order, controller
first, and gives esaa's own lockstep exactly (docs/controller-fmu.md, "Timing"). With
order="jacobi" both step on the values of the step before, as libcosim and ECOS do.

Either FMU may be FMI 2.0 or 3.0 (`esaa fmu --fmi 3`): in 3.0, u is one array variable.
"""

import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


def load(path, name):
    """An instantiated FMU (fmpy's slave of its version) and its value references by name."""
    md = read_model_description(path)
    cls = FMU3Slave if md.fmiVersion.startswith("3") else FMU2Slave
    fmu = cls(guid=md.guid, unzipDirectory=extract(path), instanceName=name,
              modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


class Fmu:
    """An instantiated FMU of either version, its values got and set by variable name (an
    FMI 3.0 array by its name, an FMI 2.0 one element by element)."""

    def __init__(self, path, name):
        md = read_model_description(path)
        self.v3 = md.fmiVersion.startswith("3")
        self.fmu, self.vr = load(path, name)
        self.size = {v.name: int(v.dimensions[0].start) if v.dimensions else 1
                     for v in md.modelVariables}
        d = md.defaultExperiment
        self.dt = float(d.stepSize) if d and d.stepSize else None
        self.stop = float(d.stopTime) if d and d.stopTime else None

    def names(self, array):
        """The names to get or set all of `array`."""
        return [array] if self.v3 else [f"{array}[{i}]" for i in range(1, self.count(array) + 1)]

    def count(self, array):
        return self.size[array] if self.v3 else sum(1 for n in self.vr if n.startswith(array + "["))

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        if self.v3:
            return list(self.fmu.getFloat64(vrs, nValues=sum(self.size[n] for n in names)))
        return list(self.fmu.getReal(vrs))

    def set(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, list(values))

    def set_start(self, name, value):
        if isinstance(value, str):
            self.fmu.setString([self.vr[name]], [value])
        elif isinstance(value, bool):
            self.fmu.setBoolean([self.vr[name]], [value])
        else:
            self.set([name], [value])

    def initialize(self):
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t, dt):
        self.fmu.doStep(t, dt)


def run(plant_path, controller_path, steps=None, controller_strings=None, plant_starts=None,
        order="gauss-seidel"):
    """Steps the system; returns the rows (t, y, y_true, u[1..n]) of every step: the plant's
    outputs at t and the force it was given over [t, t + dt)."""
    plant = Fmu(plant_path, "plant")
    controller = Fmu(controller_path, "controller")
    dt = controller.dt
    steps = steps or round(controller.stop / dt)
    try:
        for name, value in (controller_strings or {}).items():
            controller.set_start(name, value)
        for name, value in (plant_starts or {}).items():
            plant.set_start(name, value)
        for fmu in (plant, controller):
            fmu.initialize()  # the controller plans here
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
        for fmu in (plant, controller):
            fmu.fmu.terminate()
        return rows
    finally:
        for fmu in (plant, controller):
            fmu.fmu.freeInstance()


if __name__ == "__main__":
    strings = {"endpoint": sys.argv[3]} if len(sys.argv) > 3 else {}
    rows = run(sys.argv[1], sys.argv[2], controller_strings=strings)
    print("t,y,y_true," + ",".join(f"u[{i}]" for i in range(1, len(rows[0]) - 2)))
    for row in rows:
        print(",".join(repr(v) for v in row))
