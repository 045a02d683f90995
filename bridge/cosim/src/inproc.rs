//! The in-process ends of the loop: the esaa-model plant and the esaa-controller tick.

use crate::contract::{ControllerLink, Failure, PlantLink, Reply, Sample};
use esaa_controller::Controller;

/// The model's plant stepper as the loop's [`PlantLink`].
pub struct ModelPlant(pub esaa_model::Plant);

impl PlantLink for ModelPlant {
    fn actuators(&self) -> usize {
        self.0.params().actuators
    }

    fn sample(&mut self, out: &mut Sample) -> Result<(), Failure> {
        out.y = self.0.y();
        out.y_true = self.0.y_true();
        out.temperatures.copy_from_slice(self.0.temperatures());
        Ok(())
    }

    fn step(&mut self, _t: f64, h: f64, u: &[f64]) -> Result<(), Failure> {
        self.0.step(u, h).map_err(|e| Failure::Plant(e.to_string()))
    }
}

/// A plant that receives each command `steps` steps late: the force applied over
/// [t_k, t_k+1) is command(k - steps), zero before the first arrives. With one step it is what
/// the plant of a Jacobi master gets (each FMU steps on the others' outputs of the step before),
/// so that a controller FMU under libcosim has an exact reference (docs/controller-fmu.md).
pub struct Delayed<P> {
    pub plant: P,
    /// The commands on their way, oldest first.
    queue: std::collections::VecDeque<Vec<f64>>,
}

impl<P: PlantLink> Delayed<P> {
    pub fn new(plant: P, steps: usize) -> Self {
        let n = plant.actuators();
        Self {
            plant,
            queue: std::iter::repeat_n(vec![0.0; n], steps).collect(),
        }
    }
}

impl<P: PlantLink> PlantLink for Delayed<P> {
    fn actuators(&self) -> usize {
        self.plant.actuators()
    }

    fn sample(&mut self, out: &mut Sample) -> Result<(), Failure> {
        self.plant.sample(out)
    }

    fn step(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Failure> {
        let Some(mut due) = self.queue.pop_front() else {
            return self.plant.step(t, h, u);
        };
        let stepped = self.plant.step(t, h, &due);
        due.copy_from_slice(u);
        self.queue.push_back(due);
        stepped
    }
}

/// The controller called directly, in this process: it ticks when the answer is asked for.
pub struct InProcess {
    controller: Controller,
    asked: (u64, f64),
}

impl InProcess {
    pub fn new(controller: Controller) -> Self {
        Self {
            controller,
            asked: (0, f64::NAN),
        }
    }
}

impl ControllerLink for InProcess {
    fn ask(&mut self, k: u64, _t: f64, y: f64) -> Result<(), Failure> {
        self.asked = (k, y);
        Ok(())
    }

    fn answer(&mut self, reply: &mut Reply) -> Result<(), Failure> {
        let (k, y) = self.asked;
        let c = self
            .controller
            .tick(k, y)
            .map_err(|e| Failure::Failed(e.to_string()))?;
        reply.u.copy_from_slice(c.u);
        reply.active.copy_from_slice(c.active);
        reply.y_hat = c.y_hat;
        reply.y_ref = c.y_ref;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keeps the forces it is stepped with.
    struct Recorder(Vec<Vec<f64>>);

    impl PlantLink for Recorder {
        fn actuators(&self) -> usize {
            2
        }
        fn sample(&mut self, _: &mut Sample) -> Result<(), Failure> {
            Ok(())
        }
        fn step(&mut self, _: f64, _: f64, u: &[f64]) -> Result<(), Failure> {
            self.0.push(u.to_vec());
            Ok(())
        }
    }

    #[test]
    fn a_delayed_plant_gets_each_command_that_many_steps_late() {
        for delay in [0, 1, 3] {
            let mut p = Delayed::new(Recorder(Vec::new()), delay);
            for k in 0..6 {
                p.step(k as f64, 1.0, &[k as f64, -(k as f64)]).unwrap();
            }
            let got = &p.plant.0;
            for (k, u) in got.iter().enumerate() {
                let sent = k.checked_sub(delay).map_or(0.0, |j| j as f64);
                assert_eq!(u, &vec![sent, -sent], "delay {delay}, step {k}");
            }
        }
    }
}
