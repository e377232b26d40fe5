//! Which HCU actuators a vehicle has (for EMS007 and the VM binding).

use super::spec::VehicleSpec;
use crate::hcu::signals::Actuator;

impl VehicleSpec {
    /// Actuators present on this vehicle, from its components: the engine
    /// brings its on/off and torque requests and the clutch (K0 or main
    /// clutch); each e-machine its torque request. `mode` is always there.
    pub fn actuators(&self) -> Vec<Actuator> {
        let mut a = vec![Actuator::Mode];
        if self.engine.is_some() {
            a.extend([Actuator::EngineOn, Actuator::EngineTorque]);
            // Series and power-split powertrains have no engine clutch.
            if self.topology().engine_clutch() {
                a.push(Actuator::ClutchClosed);
            }
            // A crank-side machine can hold a decoupled engine's speed.
            if self.p0.is_some() {
                a.push(Actuator::EngineSpeed);
            }
        }
        if self.p0.is_some() {
            a.push(Actuator::P0Torque);
        }
        if self.p2.is_some() {
            a.push(Actuator::P2Torque);
        }
        if self.p3.is_some() {
            a.push(Actuator::P3Torque);
        }
        if self.p4.is_some() {
            a.push(Actuator::P4Torque);
        }
        a
    }
}
