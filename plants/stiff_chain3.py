"""The external plant of stiff_chain.py as an FMI 3.0 Co-Simulation FMU, by pythonfmu3
(scripts/build-external-fmu.sh): the same model (stiff_chain_model.py) and signal names, its
signals scalars (u[1]..u[10], T[1]..T[10]) so that the FMU needs nothing beyond the standard
library of the Python that hosts it."""

from pythonfmu3 import Boolean, Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64, Int32
from stiff_chain_model import N, PARAMETERS, Chain


class stiff_chain3(Fmi3Slave):
    author = "esaa"
    description = "ESAA chain with stiffening springs (external FMI 3.0 test plant)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.chain = c = Chain()
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        self.time = 0.0
        fixed = dict(causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed)
        for name in PARAMETERS:
            self.register_variable(Float64(name, getter=lambda n=name: getattr(c, n),
                                           setter=lambda v, n=name: setattr(c, n, v), **fixed))
        self.register_variable(Int32("seed", getter=lambda: c.seed,
                                     setter=lambda v: setattr(c, "seed", v), **fixed))
        self.register_variable(Boolean("noise", getter=lambda: c.noise,
                                       setter=lambda v: setattr(c, "noise", v), **fixed))
        for i in range(1, N + 1):
            self.register_variable(Float64(f"u[{i}]", causality=Fmi3Causality.input, start=0.0,
                                           getter=lambda i=i: c.u[i - 1],
                                           setter=lambda v, i=i: c.u.__setitem__(i - 1, v)))
        self.register_variable(Float64("y", causality=Fmi3Causality.output, getter=lambda: c.y))
        self.register_variable(Float64("y_true", causality=Fmi3Causality.output,
                                       getter=lambda: c.y_true))
        for i in range(1, N + 1):
            self.register_variable(Float64(f"T[{i}]", causality=Fmi3Causality.output,
                                           getter=lambda i=i: c.temps[i - 1]))

    def exit_initialization_mode(self):
        self.chain.start()

    def do_step(self, current_time, step_size):
        self.chain.step(step_size)
        self.time = current_time + step_size
        return True
