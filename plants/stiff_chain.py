"""An external plant for esaa, not made by esaa's Rust code: the ESAA chain with stiffening
springs (stiff_chain_model.py) packaged as an FMI 2.0 Co-Simulation FMU by pythonfmu
(scripts/build-external-fmu.sh). Same signal names as the esaa plant FMU: inputs u[1..10] (cN),
outputs y (measured, noisy), y_true (cm), T[1..10]."""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from stiff_chain_model import N, PARAMETERS, Chain


class stiff_chain(Fmi2Slave):
    author = "esaa"
    description = "ESAA chain with stiffening springs (external test plant)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.chain = c = Chain()
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for name in PARAMETERS:
            self.register_variable(Real(name, getter=lambda n=name: getattr(c, n),
                                        setter=lambda v, n=name: setattr(c, n, v), **fixed))
        self.register_variable(Integer("seed", getter=lambda: c.seed,
                                       setter=lambda v: setattr(c, "seed", v), **fixed))
        self.register_variable(Boolean("noise", getter=lambda: c.noise,
                                       setter=lambda v: setattr(c, "noise", v), **fixed))
        for i in range(1, N + 1):
            self.register_variable(Real(f"u[{i}]", causality=Fmi2Causality.input, start=0.0,
                                        getter=lambda i=i: c.u[i - 1],
                                        setter=lambda v, i=i: c.u.__setitem__(i - 1, v)))
        self.register_variable(Real("y", causality=Fmi2Causality.output, getter=lambda: c.y))
        self.register_variable(Real("y_true", causality=Fmi2Causality.output,
                                    getter=lambda: c.y_true))
        for i in range(1, N + 1):
            self.register_variable(Real(f"T[{i}]", causality=Fmi2Causality.output,
                                        getter=lambda i=i: c.temps[i - 1]))

    def exit_initialization_mode(self):
        self.chain.start()

    def do_step(self, current_time, step_size):
        self.chain.step(step_size)
        return True
