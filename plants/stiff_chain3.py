"""The external plant of stiff_chain.py as an FMI 3.0 Co-Simulation FMU, by pythonfmu3
(scripts/build-external-fmu.sh): the same model (stiff_chain_model.py) and signal names, its
signals scalars (u[1]..u[10], T[1]..T[10]) so that the FMU needs nothing beyond the standard
library of the Python that hosts it."""

from pythonfmu3 import Boolean, Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64, Int32
from stiff_chain_model import Chain, register


class stiff_chain3(Fmi3Slave):
    author = "esaa"
    description = "ESAA chain with stiffening springs (external FMI 3.0 test plant)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.chain = Chain()
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        self.time = 0.0
        register(self, self.chain, Float64, Int32, Boolean, Fmi3Causality, Fmi3Variability)

    def exit_initialization_mode(self):
        self.chain.start()

    def do_step(self, current_time, step_size):
        self.chain.step(step_size)
        self.time = current_time + step_size
        return True
