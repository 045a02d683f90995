"""A Co-Simulation FMU of either FMI version, stepped by fmpy, its values got and set by variable
name: the one place where the Python side tells FMI 2.0 from 3.0. An FMI 3.0 array is got and
set whole by its name (`u`, `T`); in FMI 2.0 the same array is its elements `u[1]`..`u[n]`.
Needs fmpy (the `cosim` extra)."""

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

# fmpy's setter of each variable type, by version.
_SETTERS = {
    False: {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger",
            "Boolean": "setBoolean", "String": "setString"},
    True: {"Float64": "setFloat64", "Float32": "setFloat32", "Int8": "setInt8",
           "UInt8": "setUInt8", "Int16": "setInt16", "UInt16": "setUInt16", "Int32": "setInt32",
           "UInt32": "setUInt32", "Int64": "setInt64", "UInt64": "setUInt64",
           "Enumeration": "setInt64", "Boolean": "setBoolean", "String": "setString"},
}


class Slave:
    """An instantiated FMU (`path`, instance `name`), from instantiation to `free`."""

    def __init__(self, path, name):
        md = read_model_description(path)
        if md.coSimulation is None:
            raise ValueError(f"{path}: not a Co-Simulation FMU")
        self.v3 = md.fmiVersion.startswith("3")
        self.model = md.modelName
        self.variables = {v.name: v for v in md.modelVariables}
        self.size = {v.name: _size(v, {}) for v in md.modelVariables}
        d = md.defaultExperiment
        self.dt = float(d.stepSize) if d and d.stepSize else None
        self.stop = float(d.stopTime) if d and d.stopTime else None
        cls = FMU3Slave if self.v3 else FMU2Slave
        self.fmu = cls(guid=md.guid, unzipDirectory=extract(path), instanceName=name,
                       modelIdentifier=md.coSimulation.modelIdentifier)
        self.fmu.instantiate()

    def names(self, array):
        """The names that get or set all of `array`."""
        if self.v3:
            return [array]
        return [f"{array}[{i}]" for i in range(1, self.count(array) + 1)]

    def count(self, array):
        """The number of elements of `array`."""
        if self.v3:
            return self.size[array]
        return sum(1 for n in self.variables if n.startswith(array + "["))

    def _refs(self, names):
        try:
            return [self.variables[n].valueReference for n in names]
        except KeyError as e:
            raise ValueError(f"the FMU has no variable {e.args[0]!r}") from None

    def get(self, names):
        """The Real (2.0) or Float64 (3.0) values of `names`, arrays flattened."""
        refs = self._refs(names)
        if self.v3:
            return list(self.fmu.getFloat64(refs, nValues=sum(self.size[n] for n in names)))
        return list(self.fmu.getReal(refs))

    def set(self, names, values):
        """Sets Real (2.0) or Float64 (3.0) `names`, arrays flattened, to `values`."""
        refs = self._refs(names)
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(refs, [float(v) for v in values])

    def set_start(self, name, value):
        """Sets the scalar `name` by its declared type (before or during initialisation)."""
        v = self.variables.get(name)
        if v is None:
            raise ValueError(f"the FMU has no variable {name!r}")
        setter = _SETTERS[self.v3].get(v.type)
        if setter is None:
            raise ValueError(f"{name}: a {v.type} cannot be set")
        cast = {"setBoolean": bool, "setString": str}.get(setter)
        cast = cast or (float if setter.startswith("setFloat") or setter == "setReal" else int)
        getattr(self.fmu, setter)([v.valueReference], [cast(value)])

    def configure(self, sizes):
        """FMI 3.0's configuration mode, from the instantiated state: the structural parameters
        of `sizes` {name: value} set, and the arrays they size re-counted."""
        if not sizes:
            return
        if not self.v3:
            raise ValueError("an FMI 2.0 FMU has no structural parameters")
        refs = self._refs(list(sizes))
        self.fmu.enterConfigurationMode()
        self.fmu.setUInt64(refs, [int(v) for v in sizes.values()])
        self.fmu.exitConfigurationMode()
        by_ref = dict(zip(refs, (int(v) for v in sizes.values())))
        self.size = {v.name: _size(v, by_ref) for v in self.variables.values()}

    def initialize(self, start=0.0, stop=None, starts=None):
        """Enters initialisation mode at `start` (and `stop`), sets `starts` {name: value}, and
        exits it."""
        if self.v3:
            self.fmu.enterInitializationMode(startTime=start, stopTime=stop)
        else:
            self.fmu.setupExperiment(startTime=start, stopTime=stop)
            self.fmu.enterInitializationMode()
        for name, value in (starts or {}).items():
            self.set_start(name, value)
        self.fmu.exitInitializationMode()

    def step(self, t, dt):
        self.fmu.doStep(t, dt)

    def terminate(self):
        self.fmu.terminate()

    def free(self):
        self.fmu.freeInstance()


def _size(v, set_sizes):
    """The number of elements of an FMI 3.0 variable (1 for a scalar): the product of its
    dimensions, each a start or its structural parameter's value (`set_sizes` by value
    reference, else its start)."""
    size = 1
    for d in getattr(v, "dimensions", None) or []:
        if d.start is not None:
            size *= int(d.start)
        else:
            size *= set_sizes.get(d.valueReference, int(d.variable.start))
    return size
